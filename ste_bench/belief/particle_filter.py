"""PROVISIONAL plain-NumPy particle filter with the final public API.

The fast Numba version replaces this module's internals; the public API below is the contract that
the runner and the planners use:

    pf = ParticleFilter(n_particles, area, q_prior, plume, sensor, rng, ess_fraction=0.5)
    pf.update(position, z) -> bool        # True when it resampled (+ one MH move)
    pf.x, pf.y, pf.q, pf.log_weights      # (N,) arrays
    pf.weights                            # (N,) normalised
    pf.positions, pf.readings             # (T, 2), (T,) history views
    pf.view() -> BeliefView               # read-only belief for planners
    pf.estimate() -> (2,)                 # weighted mean of (x, y)
    pf.convergence_stat(metric) -> float
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.plume import PlumeParams, concentration
from ..sim.sensor import SensorModel
from .view import BeliefView


class ParticleFilter:
    def __init__(self, n_particles: int, area, q_prior, plume: PlumeParams, sensor: SensorModel,
                 rng: np.random.Generator, ess_fraction: float = 0.5):
        if n_particles < 2:
            raise ValueError("n_particles must be >= 2")
        self.n = int(n_particles)
        self.area = tuple(float(v) for v in area)
        self.q_prior = tuple(float(v) for v in q_prior)
        self.plume, self.sensor, self.rng = plume, sensor, rng
        self.ess_fraction = ess_fraction
        x0, x1, y0, y1 = self.area
        self.x = rng.uniform(x0, x1, self.n)
        self.y = rng.uniform(y0, y1, self.n)
        self.q = rng.uniform(*self.q_prior, self.n)
        self.log_weights = np.full(self.n, -math.log(self.n))
        self.hist_ll = np.zeros(self.n)
        self._pos: list[tuple[float, float]] = []
        self._z: list[float] = []
        self.scales = np.array([x1 - x0, y1 - y0, self.q_prior[1] - self.q_prior[0]])

    @property
    def weights(self) -> np.ndarray:
        return np.exp(self.log_weights)

    @property
    def positions(self) -> np.ndarray:
        return np.array(self._pos, dtype=np.float64).reshape(-1, 2)

    @property
    def readings(self) -> np.ndarray:
        return np.array(self._z, dtype=np.float64)

    def _loglik(self, px, py, z, xs, ys, qs):
        c = concentration((px, py), xs, ys, qs, self.plume)
        s2 = self.sensor.sigma_env**2 + (self.sensor.beta * c) ** 2
        return -0.5 * (z - c) ** 2 / s2 - 0.5 * np.log(s2)

    def update(self, position, z: float) -> bool:
        px, py = float(position[0]), float(position[1])
        self._pos.append((px, py))
        self._z.append(float(z))
        ll = self._loglik(px, py, z, self.x, self.y, self.q)
        self.hist_ll += ll
        lw = self.log_weights + ll
        lw -= lw.max()
        lw -= math.log(np.exp(lw).sum())
        self.log_weights = lw
        w = np.exp(lw)
        if 1.0 / (w @ w) < self.ess_fraction * self.n:
            self._resample_move(w)
            return True
        return False

    def _resample_move(self, w):
        n = self.n
        std = np.sqrt(np.maximum(np.cov(np.stack([self.x, self.y, self.q]), aweights=w).diagonal(), 0))
        u = (self.rng.uniform() + np.arange(n)) / n
        idx = np.minimum(np.searchsorted(np.cumsum(w), u), n - 1)
        self.x, self.y, self.q, self.hist_ll = self.x[idx], self.y[idx], self.q[idx], self.hist_ll[idx]
        self.log_weights = np.full(n, -math.log(n))
        h = (4.0 / 5.0) ** (1.0 / 7.0) * n ** (-1.0 / 7.0)
        eps = self.rng.standard_normal((3, n))
        xp = self.x + h * std[0] * eps[0]
        yp = self.y + h * std[1] * eps[1]
        qp = self.q + h * std[2] * eps[2]
        ll = np.zeros(n)
        for (px, py), z in zip(self._pos, self._z, strict=True):
            ll += self._loglik(px, py, z, xp, yp, qp)
        x0, x1, y0, y1 = self.area
        inside = (xp >= x0) & (xp <= x1) & (yp >= y0) & (yp <= y1) & (qp >= self.q_prior[0]) & (qp <= self.q_prior[1])
        u = self.rng.uniform(size=n)
        acc = inside & (np.log(u) < ll - self.hist_ll)
        self.x = np.where(acc, xp, self.x)
        self.y = np.where(acc, yp, self.y)
        self.q = np.where(acc, qp, self.q)
        self.hist_ll = np.where(acc, ll, self.hist_ll)

    def view(self) -> BeliefView:
        return BeliefView(self.x, self.y, self.q, self.weights, self.scales)

    def estimate(self) -> np.ndarray:
        return self.view().estimate

    def convergence_stat(self, metric: str) -> float:
        return self.view().convergence_stat(metric)
