"""Learned planners (the DRL methods of the CIG-RL paper) and their shared machinery.

``agents/common/`` holds what every DRL agent reuses: the gymnasium training environment over the
shared simulator and particle filter, belief encoders, reward pieces, the curiosity module, SB3 glue,
training profiles and checkpoints.  This package (with its ``common`` part that touches torch) is the only
place torch is imported; ``import ste_bench`` never imports it.  Install with ``pip install -e .[drl]``.
"""
