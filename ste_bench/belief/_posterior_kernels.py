"""The Numba kernels behind ``ste_bench.belief.posterior`` (private).

For each candidate k and reading cell j of the decision's grid, the kernels sum over particles
w_i P_ikj times a few features of particle i, where P_ikj is the probability that particle i's reading
at candidate k falls in cell j.  Divided by pbar_kj = sum_i w_i P_ikj they are the moments of the
reweighted belief w'_i ∝ w_i P_ikj, the posterior after that reading (``belief.posterior`` states the
maths).  Three modes, one body (``_posterior_sums``; the mode is a literal at each call site, so its
branches fold away at compile time, as in ``_information_kernels``):

* ``posterior_moments_kernel`` (mode ``MOMENTS``): pbar and the posterior mean only (DCEE);
* ``posterior_particles_kernel`` (mode ``PARTICLES``): every moment, and sum_i u log u with
  u = w_i P_ikj, from which the entropy of the posterior's particle weights follows;
* ``posterior_cells_kernel`` (mode ``CELLS``): every moment, and sum_c A log A over square position
  cells (A_c = sum_{i in c} w_i P_ikj), from which the binned position entropy follows.
* ``space_aware_cost_kernel``: space-aware infotaxis' expected cost from the sums of either of the
  last two.

The layout and the cell probabilities are those of the exact information kernel
(``_information_kernels._scores``): edges outer, particles inner; each particle's normal tail only
within ``KERNEL_T_CUT`` standard deviations of its prediction (``_windows``); particles counting-sorted
by the edge where their CDF reaches 1, so every inner loop is one contiguous run.  Where the information
kernel forms sum_i w_i P log P per edge, this one forms the weighted sums (vectorised) and, for the
weights' entropy, the same P log P loop plus sum_i w_i P log w_i (one more sum: log u = log w + log P).
The cells mode scatters w_i P_ij into the particle's cell, gathers each cell's total back and takes the
logs on that contiguous buffer; it costs a scatter and a gather per (particle, edge) more.  Caching:
every callee is ``inline="always"`` (``_information_kernels``' module docstring says why).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..sim._fastmath import fast_exp
from ._information_kernels import _T_CUT, _TINY, _windows
from ._special import log_unit_interval, normal_tail_split

#: Per-(candidate, cell) sums: sum_i w_i P_ikj times 1, dx_i, dy_i, dx_i^2 + dy_i^2, distance_ik.
N_SUMS = 5
#: The kernels' modes (module docstring).
MOMENTS, PARTICLES, CELLS = 0, 1, 2


@njit(inline="always")
def _stat_edge_pass(e, c, inv_s, w0, w1, w2, w3, w4, wlw, q_prev, up_prev, ga, hs, wp_out, mode):
    """One interior edge for a run of sorted particles: the cell's sums sum_i P_ij wm[i] (``w0`` =
    w_i, ``w1``..``w4`` = w_i times each feature, ``wlw`` = w_i log w_i; separate contiguous arrays
    so the loops vectorise), the last two only past ``MOMENTS``; in ``PARTICLES`` mode also
    sum_i w_i P_ij log P_ij; in ``CELLS`` mode w_i P_ij of each particle into ``wp_out``.  The CDF
    state update is ``_information_kernels._edge_pass``'s, and so is the loop fission: the tails,
    then P, then the weighted sums, then the logs."""
    m = c.shape[0]
    for i in range(m):
        t = (e - c[i]) * inv_s[i]
        g, h = normal_tail_split(t, _T_CUT)
        ga[i] = g
        hs[i] = h if t > 0.0 else -h
    s0 = 0.0
    for i in range(m):
        hv = hs[i]
        q = abs(hv) * fast_exp(ga[i])
        up = 1.0 if hv > 0.0 else 0.0
        f = q + up * (1.0 - 2.0 * q)  # Phi(t)
        uv = up_prev[i]
        qv = q_prev[i]
        p = max(uv * (qv - q) + (1.0 - uv) * (f - qv), 0.0)
        q_prev[i] = q
        up_prev[i] = up
        ga[i] = p
        wp = p * w0[i]
        s0 += wp
        if mode == CELLS:
            wp_out[i] = wp
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    s4 = 0.0
    s5 = 0.0
    for i in range(m):
        p = ga[i]
        s1 += p * w1[i]
        s2 += p * w2[i]
        if mode != MOMENTS:
            s3 += p * w3[i]
            s4 += p * w4[i]
        if mode == PARTICLES:
            s5 += p * wlw[i]
    if mode == PARTICLES:
        for i in range(m):
            p = ga[i]
            s5 += w0[i] * p * log_unit_interval(max(p, _TINY))
    return s0, s1, s2, s3, s4, s5


@njit(inline="always")
def _stat_close_pass(w0, w1, w2, w3, w4, wlw, q_prev, up_prev, wp_out, mode):
    """Particles whose CDF reaches 1 at this edge: their remaining mass 1 - F_{j-1} lies in the
    current cell.  The sums of ``_stat_edge_pass``."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    s4 = 0.0
    s5 = 0.0
    for i in range(w0.shape[0]):
        uv = up_prev[i]
        qv = q_prev[i]
        p = uv * qv + (1.0 - uv) * (1.0 - qv)
        wp = p * w0[i]
        s0 += wp
        s1 += p * w1[i]
        s2 += p * w2[i]
        if mode != MOMENTS:
            s3 += p * w3[i]
            s4 += p * w4[i]
        if mode == PARTICLES:
            s5 += p * wlw[i] + wp * log_unit_interval(max(p, _TINY))
        if mode == CELLS:
            wp_out[i] = wp
    return s0, s1, s2, s3, s4, s5


@njit(inline="always")
def _cell_entropy_sum(cells, wp, acc, buf):
    """sum_c A_c log A_c, A_c = sum of ``wp`` over the particles of position cell c (``cells``), for
    one reading cell; ``acc`` (n_space,) is all zero on entry and on exit.

    Three branch-free loops: scatter-add into the cells; gather each particle's cell total into
    ``buf`` and zero the cell (so a cell's later particles gather 0, and 0 log 0 counts 0); then the
    contiguous log loop, which vectorises as the information kernel's does."""
    m = cells.shape[0]
    for i in range(m):
        acc[cells[i]] += wp[i]
    for i in range(m):
        ci = cells[i]
        buf[i] = acc[ci]
        acc[ci] = 0.0
    s = 0.0
    for i in range(m):
        v = buf[i]
        s += v * log_unit_interval(min(max(v, _TINY), 1.0))
    return s


@njit(inline="always")
def _cell_index(x, y, cell_grid):
    """Row-major index of the square cell holding (x, y) on the grid (x_min, y_min, cell_size, nx, ny);
    positions outside count in the nearest border cell (``posterior.spatial_cells`` is its twin)."""
    nx = int(cell_grid[3])
    ny = int(cell_grid[4])
    ix = min(max(math.floor((x - cell_grid[0]) / cell_grid[2]), 0.0), nx - 1.0)
    iy = min(max(math.floor((y - cell_grid[1]) / cell_grid[2]), 0.0), ny - 1.0)
    return int(iy) * nx + int(ix)


@njit(inline="always")
def _posterior_sums(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent, mode):
    """For each candidate k (row of ``conc``, (K, N)) and reading cell j (n_edges + 1 cells):
    out_sums[k, j, m] = sum_i w_i P_ikj f_ikm with f_ik = (1, dx_i, dy_i, dx_i^2 + dy_i^2,
    ||(xs_i, ys_i) - cand_k||) (m = 0..2 only in ``MOMENTS`` mode, the rest 0), and out_ent[k, j] =
    sum_i u log u (``PARTICLES``), sum_c A log A over the cells of ``cell_grid`` = (x_min, y_min,
    cell_size, nx, ny) (``CELLS``), or 0.  The counting sort and the runs are
    ``_information_kernels._scores``'."""
    n_edges = edges.shape[0]
    n = conc.shape[1]
    cs = np.empty(n)
    inv = np.empty(n)
    lo = np.empty(n)
    hi = np.empty(n)
    j0f = np.empty(n)
    j1f = np.empty(n)
    sc = np.empty(n)
    si = np.empty(n)
    sw0 = np.empty(n)
    sw1 = np.empty(n)
    sw2 = np.empty(n)
    sw3 = np.zeros(n)
    sw4 = np.zeros(n)
    swlw = np.zeros(n)
    scell = np.zeros(n, np.int32)
    sj0 = np.empty(n, np.int64)
    q_prev = np.empty(n)
    up_prev = np.empty(n)
    g_buf = np.empty(n)
    h_buf = np.empty(n)
    wp = np.empty(n)
    hist = np.empty(n_edges + 2, np.int64)
    b_run = np.empty(n_edges, np.int64)
    a_run = np.empty(n_edges + 2, np.int64)
    n_space = int(cell_grid[3]) * int(cell_grid[4]) if mode == CELLS else 1
    acc = np.zeros(max(n_space, 1))
    buf = np.empty(n)
    cells = np.zeros(n, np.int32)
    wlogw = np.zeros(n)
    for i in range(n):
        if mode == CELLS:
            cells[i] = _cell_index(xs[i], ys[i], cell_grid)
        if mode == PARTICLES and w[i] > 0.0:
            wlogw[i] = w[i] * math.log(w[i])
    for kk in range(conc.shape[0]):
        _windows(conc[kk], sigma_env, beta, edges, cs, inv, lo, hi, j0f, j1f)
        for m in range(n_edges + 2):
            hist[m] = 0
        for i in range(n):
            hist[int(j1f[i]) + 1] += 1
        for m in range(1, n_edges + 2):
            hist[m] += hist[m - 1]
        for m in range(n_edges + 2):
            a_run[m] = hist[m]
        for i in range(n):
            m = int(j1f[i])
            d = hist[m]
            hist[m] = d + 1
            sc[d] = cs[i]
            si[d] = inv[i]
            wi = w[i]
            sw0[d] = wi
            sw1[d] = wi * dx[i]
            sw2[d] = wi * dy[i]
            if mode != MOMENTS:
                sw3[d] = wi * (dx[i] * dx[i] + dy[i] * dy[i])
                ex = xs[i] - cand[kk, 0]
                ey = ys[i] - cand[kk, 1]
                sw4[d] = wi * math.sqrt(ex * ex + ey * ey)
            if mode == PARTICLES:
                swlw[d] = wlogw[i]
            if mode == CELLS:
                scell[d] = cells[i]
            sj0[d] = int(j0f[i])
            q_prev[d] = 0.0  # F = 0 below the window
            up_prev[d] = 0.0
        ptr = n
        run_min = n_edges + 1
        for j in range(n_edges - 1, -1, -1):
            while ptr > 0 and min(run_min, sj0[ptr - 1]) > j:
                run_min = min(run_min, sj0[ptr - 1])
                ptr -= 1
            b_run[j] = ptr
        for j in range(n_edges + 1):
            a0 = a_run[j]
            a1 = a_run[j + 1]
            s0, s1, s2, s3, s4, s5 = _stat_close_pass(sw0[a0:a1], sw1[a0:a1], sw2[a0:a1], sw3[a0:a1], sw4[a0:a1],
                                                      swlw[a0:a1], q_prev[a0:a1], up_prev[a0:a1], wp[a0:a1], mode)
            b1 = a1
            if j < n_edges:
                b1 = max(b_run[j], a1)
                if b1 > a1:
                    t0, t1, t2, t3, t4, t5 = _stat_edge_pass(
                        edges[j], sc[a1:b1], si[a1:b1], sw0[a1:b1], sw1[a1:b1], sw2[a1:b1], sw3[a1:b1],
                        sw4[a1:b1], swlw[a1:b1], q_prev[a1:b1], up_prev[a1:b1], g_buf[a1:b1], h_buf[a1:b1],
                        wp[a1:b1], mode)
                    s0 += t0
                    s1 += t1
                    s2 += t2
                    s3 += t3
                    s4 += t4
                    s5 += t5
            out_sums[kk, j, 0] = s0
            out_sums[kk, j, 1] = s1
            out_sums[kk, j, 2] = s2
            out_sums[kk, j, 3] = s3
            out_sums[kk, j, 4] = s4
            if mode == CELLS:
                out_ent[kk, j] = _cell_entropy_sum(scell[a0:b1], wp[a0:b1], acc, buf)
            else:
                out_ent[kk, j] = s5


@njit
def posterior_moments_kernel(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent):
    """``_posterior_sums`` in ``MOMENTS`` mode: pbar and the posterior mean (DCEE)."""
    _posterior_sums(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent, 0)


@njit
def posterior_particles_kernel(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums,
                               out_ent):
    """``_posterior_sums`` in ``PARTICLES`` mode: every moment and the weights' u log u sums."""
    _posterior_sums(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent, 1)


@njit
def posterior_cells_kernel(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent):
    """``_posterior_sums`` in ``CELLS`` mode: every moment and the position cells' A log A sums."""
    _posterior_sums(conc, w, dx, dy, xs, ys, cand, cell_grid, sigma_env, beta, edges, out_sums, out_ent, 2)


_INV_LN2 = 1.0 / math.log(2.0)


@njit
def space_aware_cost_kernel(sums, ent, step_length, threshold, out):
    """Space-aware infotaxis' expected cost per candidate from a particles or cells kernel's output
    (the planner's card, ``baselines.space_aware_infotaxis``): out[k] = sum_j pbar_kj J_kj,
    J = 0 if sqrt(tr Cov') < threshold else log2(max(D' / step_length + 2^(H' - 1) - 1/2, 1)),
    D' = E'[distance], H' = (log pbar - ent / pbar) / log 2 the posterior entropy in bits; cells with
    pbar = 0 count 0."""
    for kk in range(sums.shape[0]):
        total = 0.0
        for j in range(sums.shape[1]):
            pb = sums[kk, j, 0]
            if pb <= 0.0:
                continue
            inv = 1.0 / pb
            ex = sums[kk, j, 1] * inv
            ey = sums[kk, j, 2] * inv
            trace = max(sums[kk, j, 3] * inv - ex * ex - ey * ey, 0.0)
            if math.sqrt(trace) < threshold:
                continue
            h_bits = max(math.log(pb) - ent[kk, j] * inv, 0.0) * _INV_LN2
            moves = sums[kk, j, 4] * inv / step_length
            total += pb * math.log2(max(moves + 2.0 ** (h_bits - 1.0) - 0.5, 1.0))
        out[kk] = total


__all__ = ["CELLS", "MOMENTS", "N_SUMS", "PARTICLES", "posterior_cells_kernel", "posterior_moments_kernel",
           "posterior_particles_kernel", "space_aware_cost_kernel"]
