"""Training-free planners: a rule on the belief (reference planners, Infotaxis, Entrotaxis)."""
