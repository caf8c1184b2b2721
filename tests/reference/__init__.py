"""Slow, obviously-correct NumPy twins of the Numba kernels (DESIGN.md section 6.5)."""
