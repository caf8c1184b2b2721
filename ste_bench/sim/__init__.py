"""Simulator: the isotropic plume (Eq. 1), the sensor model (Eq. 2) and scenario sampling."""
