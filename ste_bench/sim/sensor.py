"""Sensor model, Eq. 2 of the CIG-RL paper, and its Gaussian likelihood (Eq. 3, with the square that
the paper's typesetting dropped).

    z = C + nu_env + nu_sensor,  nu_env ~ N(0, sigma_env^2),  nu_sensor ~ N(0, (beta C)^2)
    p(z | theta) = N(z; C(theta), sigma_T^2),  sigma_T^2 = sigma_env^2 + (beta C)^2

``clip_at_zero`` (default False, as in the paper's model) clips *simulated* readings at 0, as a real
sensor would; the likelihood stays the plain Gaussian either way, so leave it False unless you study
that model mismatch on purpose.

Absurd hypotheses: the predicted concentration is clamped at ``C_MAX`` (1e60) inside the likelihood,
so sigma_T^2 = sigma_env^2 + beta^2 C^2 cannot overflow (q ~ 1e120 would otherwise overflow and give
the same wrong log-likelihood to every particle).  1e60, not 1e300: the particle filter's fused
kernels form products such as N^2 / (N r^2) that fastmath may reassociate, so every intermediate must
stay finite in any order (with C <= 1e60 they stay below ~1e250 for r up to 1e3 m).  No physical
release comes near it.

Absurd readings: the residual |z - C| is clamped at ``RESIDUAL_CLAMP`` (1e100) and ``sigma_env`` must
be >= ``MIN_SIGMA_ENV`` (1e-12), so every log-likelihood is finite (>= -5e223) for ANY finite reading,
e.g. z = 1e300; the particle filter's weights then stay finite and normalised.  A clamped residual is
already 1e88 standard deviations out, so the clamp never changes a realistic posterior.  Non-finite
readings are rejected by the public functions (ValueError).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ._fastmath import fast_log

HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)
#: |z - C| is clamped here so (z - C)^2 / sigma_T^2 <= 1e200 / MIN_SIGMA_ENV^2 stays finite.
RESIDUAL_CLAMP = 1e100
#: Predicted concentrations are clamped here inside the likelihood (module docstring).
C_MAX = 1e60
#: Smallest accepted sigma_env (concentration units); see the module docstring.
MIN_SIGMA_ENV = 1e-12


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
        if not (math.isfinite(self.sigma_env) and self.sigma_env >= MIN_SIGMA_ENV):
            raise ValueError(
                f"sigma_env={self.sigma_env!r} must be a finite number >= {MIN_SIGMA_ENV} "
                "(for noise-free tests use a small value such as 1e-6)"
            )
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


@njit(inline="always")
def _loglik(z, c, sigma_env2, beta2):
    """log N(z; c, sigma_env^2 + beta^2 c^2) (Eq. 3), branch-free and finite for any finite z."""
    c = min(c, C_MAX)
    s2 = sigma_env2 + beta2 * c * c
    d = min(max(z - c, -RESIDUAL_CLAMP), RESIDUAL_CLAMP)
    return -0.5 * (d * d / s2 + fast_log(s2)) - HALF_LOG_2PI


@njit
def log_likelihood_at(z, c, sigma_env2, beta2):
    """log N(z; c, sigma_env^2 + beta^2 c^2) for one hypothesis (scalar, Eq. 3)."""
    return _loglik(z, c, sigma_env2, beta2)


@njit
def log_likelihood_kernel(z, c, sigma_env2, beta2, out):
    """Eq. 3 for N predicted concentrations ``c`` (N,) and one reading ``z``, written into ``out`` (N,)."""
    for i in range(c.shape[0]):
        out[i] = _loglik(z, c[i], sigma_env2, beta2)


def log_likelihood(z: float, c, sensor: SensorModel) -> np.ndarray:
    """log p(z | theta_i) (Eq. 3) for each predicted mean concentration ``c`` (N,) -> (N,) float64.

    Raises:
        ValueError: if ``z`` is not finite (NaN/inf readings must be dropped or repaired upstream).
    """
    z = float(z)
    if not math.isfinite(z):
        raise ValueError(f"reading z={z!r} is not finite: drop it or replace it before the update")
    c = np.ascontiguousarray(np.atleast_1d(c), dtype=np.float64)
    if c.ndim != 1:
        raise ValueError(f"c must be 1-D, got shape {c.shape}")
    out = np.empty_like(c)
    log_likelihood_kernel(z, c, sensor.sigma_env**2, sensor.beta**2, out)
    return out
