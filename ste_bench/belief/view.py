"""A read-only view of the particle belief, the only belief object a planner ever sees.

The particle filter hands out a fresh ``BeliefView`` per step; its arrays are read-only views of the
filter's own arrays (no copy), so a planner cannot corrupt the filter, and summaries are computed on
first use only.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from .._arrays import readonly_view
from .._jit import njit


@njit(inline="always")
def _weighted_moments(x, y, q, w, mean, cov):
    """Weighted mean (3,) and covariance (3, 3) of (x, y, q) under normalised ``w`` (two passes).

    One pass over the particles per moment order instead of NumPy's stack + matmul (~10x faster at
    N = 2000, which matters because the runner asks for the convergence statistic every step).
    """
    mx = 0.0
    my = 0.0
    mq = 0.0
    for i in range(x.shape[0]):
        mx += w[i] * x[i]
        my += w[i] * y[i]
        mq += w[i] * q[i]
    cxx = cxy = cxq = cyy = cyq = cqq = 0.0
    for i in range(x.shape[0]):
        dx = x[i] - mx
        dy = y[i] - my
        dq = q[i] - mq
        wi = w[i]
        cxx += wi * dx * dx
        cxy += wi * dx * dy
        cxq += wi * dx * dq
        cyy += wi * dy * dy
        cyq += wi * dy * dq
        cqq += wi * dq * dq
    mean[0], mean[1], mean[2] = mx, my, mq
    cov[0, 0], cov[0, 1], cov[0, 2] = cxx, cxy, cxq
    cov[1, 0], cov[1, 1], cov[1, 2] = cxy, cyy, cyq
    cov[2, 0], cov[2, 1], cov[2, 2] = cxq, cyq, cqq


class BeliefView:
    """Weighted particles over theta = (x, y, q) with their summaries.

    Attributes:
        x, y, q: (N,) float64 particle source positions (m) and release rates.
        weights: (N,) float64 normalised weights (sum to 1).
        scales: (3,) normalisation scales (area width, area height, q prior width) used by
            ``normalised_std`` and by the reward's normalised covariance (paper Eq. 19).
    """

    def __init__(self, x, y, q, weights, scales):
        self.x = readonly_view(x)
        self.y = readonly_view(y)
        self.q = readonly_view(q)
        self.weights = readonly_view(weights)
        self.scales = readonly_view(scales, dtype=np.float64)

    @property
    def n_particles(self) -> int:
        return self.x.shape[0]

    @cached_property
    def _moments(self) -> tuple[np.ndarray, np.ndarray]:
        mean, cov = np.empty(3), np.empty((3, 3))
        _weighted_moments(self.x, self.y, self.q, self.weights, mean, cov)
        mean.flags.writeable = False
        cov.flags.writeable = False
        return mean, cov

    @property
    def mean(self) -> np.ndarray:
        """(3,) weighted mean m_t of (x, y, q) (read-only)."""
        return self._moments[0]

    @property
    def cov(self) -> np.ndarray:
        """(3, 3) weighted covariance Cov(theta_t) (paper Eq. 18), not normalised (read-only)."""
        return self._moments[1]

    @property
    def estimate(self) -> np.ndarray:
        """(2,) source position estimate: the weighted particle mean of (x, y), m."""
        return self.mean[:2].copy()

    @property
    def position_std(self) -> float:
        """sqrt(tr Cov(x, y)) in metres: one of the two convergence metrics (docs/conventions.md, section 1)."""
        c = self.cov
        return math.sqrt(max(c[0, 0] + c[1, 1], 0.0))

    @property
    def normalised_trace(self) -> float:
        """tr Cov(x/Lx, y/Ly, q/Q), dimensionless: each dimension of theta divided by its scale, the
        trace of paper Eq. 18-19 (the CIG-RL reward's variance weight)."""
        c, s = self.cov, self.scales
        return float(c[0, 0] / s[0] ** 2 + c[1, 1] / s[1] ** 2 + c[2, 2] / s[2] ** 2)

    @property
    def normalised_std(self) -> float:
        """sqrt(tr Cov(x/Lx, y/Ly, q/Q)), dimensionless: the other convergence metric."""
        return math.sqrt(max(self.normalised_trace, 0.0))

    def convergence_stat(self, metric: str) -> float:
        """The convergence statistic under ``metric`` ("position_std_m" or "normalised_std")."""
        if metric == "position_std_m":
            return self.position_std
        if metric == "normalised_std":
            return self.normalised_std
        raise ValueError(f"unknown convergence metric {metric!r}: use 'position_std_m' or 'normalised_std'")
