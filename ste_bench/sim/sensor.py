"""Sensor model, Eq. 2 of the CIG-RL paper, and its Gaussian likelihood (Eq. 3, with the square that
the paper's typesetting dropped).

    z = C + nu_env + nu_sensor,  nu_env ~ N(0, sigma_env^2),  nu_sensor ~ N(0, (beta C)^2)
    p(z | theta) = N(z; C(theta), sigma_T^2),  sigma_T^2 = sigma_env^2 + (beta C)^2

``clip_at_zero`` (default False, as in the paper's model) clips *simulated* readings at 0, as a real
sensor would; the likelihood stays the plain Gaussian either way, so leave it False unless you study
that model mismatch on purpose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit

HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class SensorModel:
    """Noise levels of Eq. 2.

    Attributes:
        sigma_env: std of the environmental (turbulence) noise, concentration units (> 0).
        beta: relative sensor noise level, dimensionless (>= 0).
        clip_at_zero: clip simulated readings at 0.
    """

    sigma_env: float
    beta: float
    clip_at_zero: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sigma_env) and self.sigma_env > 0):
            raise ValueError(f"sigma_env={self.sigma_env!r} must be a finite number > 0")
        if not (math.isfinite(self.beta) and self.beta >= 0):
            raise ValueError(f"beta={self.beta!r} must be a finite number >= 0")

    def sigma_total(self, c):
        """sigma_T = sqrt(sigma_env^2 + (beta C)^2) for concentration(s) ``c``."""
        c = np.asarray(c, dtype=np.float64)
        return np.sqrt(self.sigma_env**2 + (self.beta * c) ** 2)

    def sample(self, c: float, rng: np.random.Generator) -> float:
        """One simulated reading at true mean concentration ``c`` (two independent normal draws)."""
        z = c + self.sigma_env * rng.standard_normal() + self.beta * c * rng.standard_normal()
        if self.clip_at_zero and z < 0.0:
            z = 0.0
        return float(z)


@njit
def log_likelihood_at(z, c, sigma_env2, beta2):
    """log N(z; c, sigma_env^2 + beta^2 c^2) for one hypothesis (scalar)."""
    s2 = sigma_env2 + beta2 * c * c
    d = z - c
    return -0.5 * d * d / s2 - 0.5 * math.log(s2) - HALF_LOG_2PI
