"""Plain-NumPy twins of ``ste_bench.belief.information`` (slow, literal, for tests and benchmarks).

``mi_literal`` evaluates paper Eq. IG as written: prior entropy minus the expected entropy of the
reweighted particles, one posterior per reading cell; ``mi_identity`` and ``predictive_entropy_np``
use the same cell probabilities through H(Z) - sum_i w_i H(Z | theta_i).  Cell probabilities use
scipy-free ``math.erfc`` through ``np.vectorize``-free ufunc code (``scipy.special`` is not a
dependency), so they are independent of the Numba kernel's edge-skipping shortcuts.
"""

from __future__ import annotations

import math

import numpy as np

_erfc = np.frompyfunc(math.erfc, 1, 1)


def concentrations_np(x, y, q, candidates, plume):
    """(K, N) Eq. 1 in NumPy, one exponent (DESIGN.md section 4)."""
    cand = np.asarray(candidates, dtype=np.float64).reshape(-1, 2)
    k = plume.constants()
    dx = cand[:, 0:1] - x[None, :]
    dy = cand[:, 1:2] - y[None, :]
    r = np.maximum(np.hypot(dx, dy), k[4])
    return q[None, :] * k[0] / r * np.exp(k[1] * dx - k[2] * dy - r * k[3])


def normal_cdf(t):
    return 0.5 * _erfc(-np.asarray(t, dtype=np.float64) / math.sqrt(2.0)).astype(np.float64)


def cell_probabilities_np(conc, sensor, edges):
    """(..., n_cells) P_ij with open end cells, from (...,) concentrations."""
    conc = np.asarray(conc, dtype=np.float64)
    s = np.sqrt(sensor.sigma_env**2 + (sensor.beta * conc) ** 2)
    t = (np.asarray(edges)[None, :] - conc.reshape(-1, 1)) / s.reshape(-1, 1)
    f = normal_cdf(t)
    f = np.concatenate([np.zeros((f.shape[0], 1)), f, np.ones((f.shape[0], 1))], axis=1)
    return np.diff(f, axis=1).reshape(conc.shape + (len(edges) + 1,))


def _xlogx(p):
    p = np.asarray(p, dtype=np.float64)
    out = np.zeros_like(p)
    m = p > 0
    out[m] = p[m] * np.log(p[m])
    return out


def entropy_np(w):
    return float(-_xlogx(w).sum())


def mi_literal(x, y, q, w, candidates, plume, sensor, edges):
    """Eq. IG literally: H(w) - sum_j p(z_j) H(w' | z_j), w'_i ∝ w_i P_ij.  Returns (K,)."""
    conc = concentrations_np(x, y, q, candidates, plume)
    h0 = entropy_np(w)
    out = np.empty(conc.shape[0])
    for k in range(conc.shape[0]):
        p = cell_probabilities_np(conc[k], sensor, edges)  # (N, n_cells)
        joint = w[:, None] * p
        pz = joint.sum(axis=0)
        expected = 0.0
        for j in range(p.shape[1]):
            if pz[j] <= 0:
                continue
            post = joint[:, j] / pz[j]
            expected += pz[j] * entropy_np(post)
        out[k] = h0 - expected
    return out


def scores_np(x, y, q, w, candidates, plume, sensor, edges):
    """(H(Z) (K,), MI (K,)) via the identity, vectorised over cells (the benchmarks' NumPy baseline)."""
    conc = concentrations_np(x, y, q, candidates, plume)
    p = cell_probabilities_np(conc, sensor, edges)  # (K, N, n_cells)
    pz = np.einsum("i,kij->kj", w, p)
    hz = -_xlogx(pz).sum(axis=1)
    hcond = -(_xlogx(p).sum(axis=2) @ w)
    return hz, hz - hcond


def predictive_entropy_np(x, y, q, w, candidates, plume, sensor, edges):
    return scores_np(x, y, q, w, candidates, plume, sensor, edges)[0]


def make_grid_np(conc, sensor, n_cells=50, k_sigma=4.0, spacing="asinh"):
    """The default grid, written out independently of ``make_grid``."""
    lo, hi = float(np.min(conc)), float(np.max(conc))
    se, b = sensor.sigma_env, sensor.beta
    z_min = lo - k_sigma * math.sqrt(se**2 + (b * lo) ** 2)
    z_max = hi + k_sigma * math.sqrt(se**2 + (b * hi) ** 2)
    if spacing == "uniform" or b == 0:
        return np.linspace(z_min, z_max, n_cells - 1)
    g = np.linspace(math.asinh(b * z_min / se), math.asinh(b * z_max / se), n_cells - 1)
    return np.sinh(g) * se / b
