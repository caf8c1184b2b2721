"""Belief over the source term theta = (x, y, q): particle filter, information measures, features."""
