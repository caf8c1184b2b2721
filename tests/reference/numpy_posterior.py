"""Plain-NumPy twins of ``ste_bench.belief.posterior`` and of the space-aware infotaxis and DCEE scores.

* ``posteriors_literal``: each one-reading posterior written out -- for every candidate and reading
  cell, w'_i = w_i P_ij / pbar_j, then its mean, tr Cov(x, y), mean distance and binned position
  entropy (``np.bincount`` over the cells) directly; cell probabilities from ``math.erfc``
  (``numpy_information.cell_probabilities_np``), no window cut.  For the correctness tests.
* ``posteriors_vectorised``: the same sums with whole-array NumPy over (K, N, J) and the NR erfc
  (``numpy_information.erfc_np``), no Python loop over particles or cells (the position cells' sums
  as one einsum over a one-hot matrix): the benchmarks' "[numpy]".
* ``sai_scores_np`` / ``dcee_scores_np``: the planners' costs from either (lower is better).
"""

from __future__ import annotations

import math

import numpy as np

from tests.reference.numpy_information import (
    _INV_SQRT2,
    cell_probabilities_np,
    concentrations_np,
    erfc_np,
    make_grid_np,
)


def _cells(x, y, area, cell_size):
    """Each particle's position cell (row-major) and the number of cells; cell size 0: each particle its
    own cell (the entropy of the weights)."""
    if cell_size == 0:
        return np.arange(len(x)), len(x)
    x0, x1, y0, y1 = area
    nx = max(int(math.ceil((x1 - x0) / cell_size)), 1)
    ny = max(int(math.ceil((y1 - y0) / cell_size)), 1)
    ix = np.clip(np.floor((x - x0) / cell_size), 0, nx - 1).astype(int)
    iy = np.clip(np.floor((y - y0) / cell_size), 0, ny - 1).astype(int)
    return iy * nx + ix, nx * ny


def posteriors_literal(x, y, q, w, candidates, plume, sensor, edges, area, cell_size):
    """dict of (K, J) arrays: pbar, mean_x, mean_y, trace_cov, mean_distance, entropy_bits."""
    cand = np.asarray(candidates, dtype=np.float64).reshape(-1, 2)
    conc = concentrations_np(x, y, q, cand, plume)
    cells, n_space = _cells(x, y, area, cell_size)
    k, n_cells = cand.shape[0], len(edges) + 1
    out = {name: np.full((k, n_cells), np.nan) for name in
           ("pbar", "mean_x", "mean_y", "trace_cov", "mean_distance", "entropy_bits")}
    for kk in range(k):
        p = cell_probabilities_np(conc[kk], sensor, edges)  # (N, J)
        d = np.hypot(x - cand[kk, 0], y - cand[kk, 1])
        for j in range(n_cells):
            u = w * p[:, j]
            s = u.sum()
            out["pbar"][kk, j] = s
            if s <= 0:
                continue
            wp = u / s
            ex, ey = wp @ x, wp @ y
            out["mean_x"][kk, j], out["mean_y"][kk, j] = ex, ey
            out["trace_cov"][kk, j] = wp @ ((x - ex) ** 2 + (y - ey) ** 2)
            out["mean_distance"][kk, j] = wp @ d
            pc = np.bincount(cells, weights=wp, minlength=n_space)
            pc = pc[pc > 0]
            out["entropy_bits"][kk, j] = -(pc * np.log2(pc)).sum()
    return out


def posteriors_vectorised(x, y, q, w, candidates, plume, sensor, edges, area, cell_size, entropy=True):
    """The dict of ``posteriors_literal`` with array operations over (K, N, J) (NaN where pbar = 0)."""
    cand = np.asarray(candidates, dtype=np.float64).reshape(-1, 2)
    conc = concentrations_np(x, y, q, cand, plume)  # (K, N)
    s = np.sqrt(sensor.sigma_env**2 + (sensor.beta * conc) ** 2)
    t = (np.asarray(edges, dtype=np.float64) - conc[:, :, None]) / s[:, :, None]
    f = 0.5 * erfc_np(t * -_INV_SQRT2)
    k, n = conc.shape
    p = np.empty((k, n, f.shape[2] + 1))
    p[:, :, 0] = f[:, :, 0]
    np.subtract(f[:, :, 1:], f[:, :, :-1], out=p[:, :, 1:-1])
    p[:, :, -1] = 1.0 - f[:, :, -1]
    np.maximum(p, 0.0, out=p)
    u = w[None, :, None] * p  # (K, N, J)
    pbar = u.sum(axis=1)
    inv = np.where(pbar > 0, 1.0 / np.where(pbar > 0, pbar, 1.0), np.nan)
    mx0, my0 = w @ x, w @ y
    dx, dy = x - mx0, y - my0
    ex = np.einsum("knj,n->kj", u, dx) * inv
    ey = np.einsum("knj,n->kj", u, dy) * inv
    trace = np.maximum(np.einsum("knj,n->kj", u, dx * dx + dy * dy) * inv - ex * ex - ey * ey, 0.0)
    dist = np.hypot(cand[:, 0:1] - x[None, :], cand[:, 1:2] - y[None, :])  # (K, N)
    mean_d = np.einsum("knj,kn->kj", u, dist) * inv
    out = {"pbar": pbar, "mean_x": ex + mx0, "mean_y": ey + my0, "trace_cov": trace, "mean_distance": mean_d}
    if entropy:
        if cell_size == 0:  # each particle its own cell: sum_i u log u
            alog = (u * np.log(np.where(u > 0, u, 1.0))).sum(axis=1)
        else:
            cells, n_space = _cells(x, y, area, cell_size)
            onehot = np.zeros((n, n_space))
            onehot[np.arange(n), cells] = 1.0
            a = np.einsum("knj,nc->kjc", u, onehot)  # (K, J, cells)
            alog = (a * np.log(np.where(a > 0, a, 1.0))).sum(axis=2)
        out["entropy_bits"] = np.maximum(np.log(np.where(pbar > 0, pbar, 1.0)) - alog * inv, 0.0) / math.log(2)
    return out


def sai_scores_np(post, step_length, threshold):
    """Space-aware infotaxis' expected cost sum_j pbar_j J_j per candidate (lower is better)."""
    d_moves = post["mean_distance"] / step_length
    j = np.log2(np.maximum(d_moves + 2.0 ** (post["entropy_bits"] - 1.0) - 0.5, 1.0))
    j = np.where(np.sqrt(post["trace_cov"]) < threshold, 0.0, j)
    return np.nansum(post["pbar"] * j, axis=1)


def dcee_scores_np(post, candidates, prior_mean):
    """DCEE's cost ||p_k - x_hat||^2 + sum_j pbar_j tr Cov_j per candidate (lower is better)."""
    cand = np.asarray(candidates, dtype=np.float64).reshape(-1, 2)
    exploit = ((cand - np.asarray(prior_mean)[None, :]) ** 2).sum(axis=1)
    return exploit + np.nansum(post["pbar"] * post["trace_cov"], axis=1)


def decision_np(task, obs, planner, n_headings=4, heading_offset=0.0, cell_size=None):
    """One space-aware infotaxis (``planner="sai"``, entropy cells of ``cell_size`` m) or DCEE
    (``"dcee"``) decision in vectorised NumPy: candidates, feasibility, the default grid, the
    posteriors, argmin (lowest index on exact ties).  Returns the heading, radians."""
    h = heading_offset + 2 * math.pi * np.arange(n_headings) / n_headings
    cand = np.asarray(obs.position) + task.step_length * np.c_[np.cos(h), np.sin(h)]
    x0, x1, y0, y1 = task.area
    inside = (cand[:, 0] >= x0) & (cand[:, 0] <= x1) & (cand[:, 1] >= y0) & (cand[:, 1] <= y1)
    b = obs.belief
    c = concentrations_np(b.x, b.y, b.q, cand[inside], task.plume)
    edges = make_grid_np(c, task.sensor)
    post = posteriors_vectorised(b.x, b.y, b.q, b.weights, cand[inside], task.plume, task.sensor, edges,
                                 task.area, cell_size, entropy=planner == "sai")
    if planner == "sai":
        cost = sai_scores_np(post, task.step_length, task.convergence_threshold)
    else:
        cost = dcee_scores_np(post, cand[inside], (b.weights @ b.x, b.weights @ b.y))
    return float(h[inside][np.argmin(cost)])
