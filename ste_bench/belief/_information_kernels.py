"""The Numba kernels behind ``ste_bench.belief.information`` (structure of arrays; private).

Callers go through the public functions of ``belief.information``, which validate their inputs, hand
the kernels contiguous read-only float64 arrays (``ste_bench._arrays.readonly_view``) and document
shapes and units; the maths (paper Eq. IG through H(Z) - sum_i w_i H(Z | theta_i)) is stated in that
module's docstring, the reading grid in ``belief.reading_grid``.

* ``entropy_kernel``: -sum_i w_i log w_i.
* ``concentrations_kernel``: C_ik of Eq. 1 for every candidate and particle.
* ``cell_scores_kernel`` / ``hz_kernel``: the exact scores, one erfc per particle and edge within
  ``KERNEL_T_CUT`` standard deviations (``_scores``); ``hz_kernel`` skips the conditional
  term (Entrotaxis).
* ``table_scores_kernel``: the tabulated twin (cell probabilities tabulated per decision as a
  function of C).
* ``windows_array``: ``_windows`` as a callable kernel, for tests.

Cached, and every kernel calls only ``inline="always"`` functions (measured, why): a cached kernel
that *calls* another compiled, non-inline njit function (as ``concentrations_kernel`` once called
``sim.plume.concentration_kernel``) runs different machine code when loaded from Numba's on-disk
cache than when freshly compiled in the process (fastmath: 149,407 of 320,000 concentrations differed
by <= 4e-15 relative), so a near-tied Infotaxis decision could differ between a cold and a warm
process.  With the callees inlined at Numba's IR level, the loaded and the fresh code give the same
bits (tests/test_kernel_cache.py runs a cold and a warm process).  These kernels were uncached for that
reason before, which cost every process ~2-6 s of compilation per planner.  Keep to the rule when
adding a kernel here: callees ``inline="always"``, no closures (a cached closure is keyed by a pickle
of its cells).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..sim._fastmath import fast_exp, fast_log
from ..sim.plume import K_INV_4PI_D, K_INV_LAMBDA, K_R_MIN, K_WIND_X, K_WIND_Y, _conc
from ._special import T_CUT, log_unit_interval, normal_tail_split

#: The exact kernel's window: a particle's normal tail is evaluated only within |t| <= KERNEL_T_CUT
#: standard deviations of its prediction; beyond it its CDF is taken as exactly 0 (below) or 1 (above).
#: Why this cut is harmless (a bound, then measured): the cells stay a partition, so no probability is
#: lost; a particle's mass beyond the cut, at most Q(7.5) = 3.2e-14 per side, is merely counted in the
#: first / last cell of its window instead of the cells outside it.  That moves at most 6.4e-14 of
#: each row P_i. and so of pbar, and changes each -P log P term by at most |dP| (|log P| + 1) with
#: |log P| <= 31 at P = 3.2e-14, i.e. H(Z) and sum_i w_i H(Z | theta_i) by < 6.4e-14 * 32 = 2e-12 nats
#: (the omitted cells themselves contribute -P log P <= 3.2e-14 * 31 = 1e-12 per side and are inside
#: that budget).  Against the NumPy twin the measured error is ~1e-13 relative, well inside 1e-10
#: (tests/test_information.py).  The table method keeps the 8.5-sigma cut of ``T_CUT``.
KERNEL_T_CUT = 7.5
_T_CUT = KERNEL_T_CUT
# log(max(p, _TINY)) keeps the logs in their normal-double domain; p = 0 then contributes 0 * log = 0.
_TINY = 1e-300
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


@njit
def entropy_kernel(w):
    h = 0.0
    for i in range(w.shape[0]):
        if w[i] > 0.0:
            h -= w[i] * math.log(w[i])
    return h


@njit
def concentrations_kernel(xs, ys, qs, cand, k, out):
    """out[c, i] = Eq. 1 at candidate c for particle i: (K, 2) ``cand``, (N,) ``xs, ys, qs``, (K, N)
    ``out``.  The loop of ``sim.plume.concentration_kernel`` with its inline scalar ``_conc`` (not a
    call of that kernel: see the module docstring on caching)."""
    inv_4pi_d, wind_x, wind_y = k[K_INV_4PI_D], k[K_WIND_X], k[K_WIND_Y]
    inv_lambda, r_min = k[K_INV_LAMBDA], k[K_R_MIN]
    for c in range(cand.shape[0]):
        px = cand[c, 0]
        py = cand[c, 1]
        row = out[c]
        for i in range(xs.shape[0]):
            row[i] = _conc(px, py, xs[i], ys[i], qs[i], inv_4pi_d, wind_x, wind_y, inv_lambda, r_min)


@njit(inline="always")
def _asinh_fast(x):
    """asinh(x) = sign(x) log(|x| + sqrt(x^2 + 1)) with the vectorisable ``fast_log``.

    Only used to *guess* window indices (``_windows``), which are then corrected against the true
    edges, so its accuracy (absolute error ~1e-16 |log|, worse near 0 by cancellation) never matters.
    |x| is clamped to 1e150 so x^2 stays finite (fastmath assumes no inf).
    """
    a = min(abs(x), 1e150)
    r = fast_log(a + math.sqrt(a * a + 1.0))
    return r if x >= 0.0 else -r


@njit(inline="always")
def _windows(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1):
    """Each particle's tail window for one candidate: j0_i = #{edges < C_i - T_CUT s_i} and
    j1_i = #{edges <= C_i + T_CUT s_i} (the edges j0_i <= j < j1_i need the normal tail; below it the
    CDF is taken as 0, above it as 1: ``KERNEL_T_CUT``).  Also fills cs = C_i and inv = 1 / sigma_T(C_i).

    O(N) instead of counting the edges (O(N n_edges)): the default grid's edges are uniform in
    u(z) = asinh(beta z / sigma_env) (``belief.reading_grid``), so u(lo) read on the edges' u-scale guesses
    the index; a short walk against the true edges then makes it the exact count, whatever the grid
    (a grid far from asinh-uniform, e.g. spacing="uniform", only makes the walks longer).  The guess
    loop is branch-free and vectorises; the walks are scalar, ~1 step each on the default grid.
    """
    n = conc_k.shape[0]
    n_edges = edges.shape[0]
    sigma_env2 = sigma_env * sigma_env
    beta2 = beta * beta
    a = beta / sigma_env
    linear = beta == 0.0 or n_edges < 2
    if linear:
        u0 = edges[0]
        du = (edges[n_edges - 1] - edges[0]) / (n_edges - 1) if n_edges > 1 else 1.0
    else:
        u0 = _asinh_fast(a * edges[0])
        du = (_asinh_fast(a * edges[n_edges - 1]) - u0) / (n_edges - 1)
    inv_du = 1.0 / du
    top = float(n_edges)
    for i in range(n):
        ci = conc_k[i]
        s = math.sqrt(sigma_env2 + beta2 * ci * ci)
        cs[i] = ci
        inv[i] = 1.0 / s
        lo_i = ci - _T_CUT * s
        hi_i = ci + _T_CUT * s
        lo[i] = lo_i
        hi[i] = hi_i
        ulo = lo_i if linear else _asinh_fast(a * lo_i)
        uhi = hi_i if linear else _asinh_fast(a * hi_i)
        # Guesses, clamped to [0, n_edges] before the int conversion (no overflow, no NaN).
        j0[i] = min(max(math.ceil((ulo - u0) * inv_du), 0.0), top)
        j1[i] = min(max(math.floor((uhi - u0) * inv_du) + 1.0, 0.0), top)
    for i in range(n):
        lo_i = lo[i]
        hi_i = hi[i]
        j = int(j0[i])
        while j > 0 and edges[j - 1] >= lo_i:
            j -= 1
        while j < n_edges and edges[j] < lo_i:
            j += 1
        j0[i] = j
        j = int(j1[i])
        while j > 0 and edges[j - 1] > hi_i:
            j -= 1
        while j < n_edges and edges[j] <= hi_i:
            j += 1
        j1[i] = j


@njit
def windows_array(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1):
    """``_windows`` as a callable kernel (tests compare it with the brute-force edge count)."""
    _windows(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1)


# The exact scoring kernel, one body for Infotaxis and Entrotaxis.  ``want_cond`` is a literal at each
# call site (the two kernels below), so after Numba's inlining the branches on it are folded away at
# compile time.  Why not a runtime argument: LLVM then if-converted the ``if want_cond`` in the edge
# loop into a select, so Entrotaxis paid for the log it then discarded (measured: the H(Z)-only run
# was as slow as the MI run).  Why not a closure factory (as before): a cached closure is keyed by a
# pickle of its cell contents, dispatchers included, which is neither cheap nor stable.


@njit(inline="always")
def _edge_pass(e, c, inv_s, w, q_prev, up_prev, ga, hs, want_cond):
    """One interior edge b_j for a contiguous run of (sorted) particles: returns this edge's cell
    (j) contributions (sum_i w_i P_ij, sum_i w_i P_ij log P_ij) and advances each particle's CDF
    state.  ``ga`` and ``hs`` are scratch slices of the run's length.

    State per particle: q_prev = the smaller normal tail at the previous edge, up_prev = 1.0 when
    that edge was above C_i (t > 0).  P_ij = F_j - F_{j-1} is then formed from the two tails
    directly when both edges are above C_i (q_{j-1} - q_j), so upper-tail cells keep their relative
    accuracy instead of the 1 - (1 - eps) cancellation.  Arithmetic selects only, no branches: the
    loops vectorise.  Arguments are slices starting at index 0, so Numba's negative-index
    wraparound (which turns the loads and stores into gathers/scatters and blocks SIMD) is provably
    not needed.

    Three loops instead of one (loop fission, measured): (1) the tail's division and polynomial
    (``normal_tail_split``), (2) its exp, the CDF state and P, (3) the P log P terms.  Fused, each
    vector iteration was one ~200-cycle dependency chain that filled the out-of-order scheduler, so
    iterations barely overlapped; the shorter loops overlap (exact kernel 1.0 -> 0.75 ms, H(Z)-only
    kernel 0.66 -> 0.58 ms on the 2,000-particle benchmark).  Same operations, so the same values
    up to fastmath's freedom in the reductions.
    """
    pj = 0.0
    hj = 0.0
    m = c.shape[0]
    for i in range(m):
        t = (e - c[i]) * inv_s[i]
        g, h = normal_tail_split(t, _T_CUT)
        ga[i] = g
        hs[i] = h if t > 0.0 else -h  # the sign carries "this edge is above C_i"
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
        pj += w[i] * p
        if want_cond:
            ga[i] = p
    if want_cond:  # compile-time constant: Entrotaxis has no log loop
        for i in range(m):
            p = ga[i]
            hj += w[i] * p * log_unit_interval(max(p, _TINY))
    return pj, hj

@njit(inline="always")
def _close_pass(w, q_prev, up_prev, want_cond):
    """Particles whose CDF reaches 1 (to double precision) at this edge: their remaining mass
    1 - F_{j-1} lies in the current cell.  Returns (sum w P, sum w P log P) over the run."""
    pj = 0.0
    hj = 0.0
    for i in range(w.shape[0]):
        uv = up_prev[i]
        qv = q_prev[i]
        p = uv * qv + (1.0 - uv) * (1.0 - qv)
        wp = w[i] * p
        pj += wp
        if want_cond:
            hj += wp * log_unit_interval(max(p, _TINY))
    return pj, hj


@njit(inline="always")
def _scores(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch, want_cond):
    """For each candidate k (row of ``conc``, (K, N)): H(Z_k) into out_hz[k] and, when ``want_cond``
    (a literal at the call site), sum_i w_i H(Z_k | theta_i) into out_hcond[k] (nats; else 0).
    ``scratch`` is an (n_cells,) work array.

    Layout (docs/design.md, section 8, lesson 1): edges outer, particles inner, so every inner
    loop is a long, contiguous, branch-free run over particles.  A particle's CDF is 0 at every
    edge below C_i - T_CUT sigma_i and 1 above C_i + T_CUT sigma_i (T_CUT = ``KERNEL_T_CUT`` = 7.5,
    whose comment bounds the effect), so only the edges of its window [j0_i, j1_i) (``_windows``)
    need the normal tail.  Particles are counting-sorted by
    j1_i; then at edge j the particles whose window has closed form a prefix [0, a_j) and, from
    b_j on, every particle's window starts after edge j, so the edge is evaluated for the run
    [a_j, b_j) only.  Particles in that run outside their window are evaluated exactly anyway
    (their tail is 0), so the ranges only save work and never change a value.  Work per candidate
    is O(N) for the windows plus ~O(N x window) normal tails.
    """
    n_edges = edges.shape[0]
    n = conc.shape[1]
    pbar = scratch
    cs = np.empty(n)
    inv = np.empty(n)
    lo = np.empty(n)
    hi = np.empty(n)
    j0f = np.empty(n)
    j1f = np.empty(n)
    sc = np.empty(n)
    si = np.empty(n)
    sw = np.empty(n)
    sj0 = np.empty(n, np.int64)
    q_prev = np.empty(n)
    up_prev = np.empty(n)
    g_buf = np.empty(n)
    h_buf = np.empty(n)
    hist = np.empty(n_edges + 2, np.int64)
    b_run = np.empty(n_edges, np.int64)
    a_run = np.empty(n_edges + 2, np.int64)
    for kk in range(conc.shape[0]):
        _windows(conc[kk], sigma_env, beta, edges, cs, inv, lo, hi, j0f, j1f)
        # Counting sort by j1 (stable), gathering the particle data into contiguous sorted arrays.
        # hist[m] becomes the number of particles with j1 < m: those with j1 = j (CDF 1 from edge
        # j on) are the run [hist[j], hist[j + 1]) and close into cell j.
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
            sw[d] = w[i]
            sj0[d] = int(j0f[i])
            q_prev[d] = 0.0  # F = 0 below the window
            up_prev[d] = 0.0
        # b_run[j]: the sorted particles from b_run[j] on all start after edge j (suffix min of
        # j0 > j).
        ptr = n
        run_min = n_edges + 1
        for j in range(n_edges - 1, -1, -1):
            while ptr > 0 and min(run_min, sj0[ptr - 1]) > j:
                run_min = min(run_min, sj0[ptr - 1])
                ptr -= 1
            b_run[j] = ptr
        hcond = 0.0
        for j in range(n_edges + 1):
            a0 = a_run[j]
            a1 = a_run[j + 1]
            pj, hj = _close_pass(sw[a0:a1], q_prev[a0:a1], up_prev[a0:a1], want_cond)
            if j < n_edges:
                b1 = b_run[j]
                if b1 > a1:
                    p2, h2 = _edge_pass(edges[j], sc[a1:b1], si[a1:b1], sw[a1:b1], q_prev[a1:b1],
                                        up_prev[a1:b1], g_buf[a1:b1], h_buf[a1:b1], want_cond)
                    pj += p2
                    hj += h2
            pbar[j] = pj
            hcond -= hj
        hz = 0.0
        for j in range(n_edges + 1):
            if pbar[j] > 0.0:
                hz -= pbar[j] * math.log(pbar[j])
        out_hz[kk] = hz
        out_hcond[kk] = hcond if want_cond else 0.0


@njit
def cell_scores_kernel(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch):
    """Exact scores (Infotaxis): H(Z_k) into out_hz[k] and sum_i w_i H(Z_k | theta_i) into out_hcond[k]
    for each row k of ``conc`` (K, N); ``scratch`` (n_cells,).  See ``_scores``."""
    _scores(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch, True)


@njit
def hz_kernel(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch):
    """Exact H(Z_k) only (Entrotaxis): out_hcond[k] is set to 0.  See ``_scores``."""
    _scores(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch, False)


@njit(inline="always")
def _stab_scalar(z, sigma_env, beta):
    if beta == 0.0:
        return z / sigma_env
    return math.asinh(beta * z / sigma_env) / beta


@njit(inline="always")
def _unstab_scalar(g, sigma_env, beta):
    if beta == 0.0:
        return g * sigma_env
    return math.sinh(beta * g) * sigma_env / beta


@njit
def table_scores_kernel(conc, w, sigma_env, beta, edges, g_lo, dg, want_cond, table, htab, wnode,
                        pbar, out_hz, out_hcond):
    """Tabulated twin of ``cell_scores_kernel``: the cell probabilities depend on a particle only
    through C (docs/design.md, section 8, lesson 2), so they are tabulated once per decision at
    M = table.shape[0] nodes C_m uniform in the variance-stabilised reading g (spacing dg, in sigma_T
    units), shared by all candidates.  Each particle's weight is split linearly between its two
    neighbouring nodes, so per candidate the work is O(N) plus O(M n_cells), with no erfc or log per
    particle.
    """
    n_nodes = table.shape[0]
    n_edges = edges.shape[0]
    n_cells = n_edges + 1
    sigma_env2 = sigma_env * sigma_env
    beta2 = beta * beta
    for m in range(n_nodes):
        cm = _unstab_scalar(g_lo + m * dg, sigma_env, beta)
        inv_s = 1.0 / math.sqrt(sigma_env2 + beta2 * cm * cm)
        f_prev = 0.0
        h = 0.0
        for j in range(n_cells):
            if j < n_edges:
                t = (edges[j] - cm) * inv_s
                if t < -T_CUT:
                    f = 0.0
                elif t > T_CUT:
                    f = 1.0
                else:
                    f = 0.5 * math.erfc(-t * _INV_SQRT2)
            else:
                f = 1.0
            p = f - f_prev
            if p < 0.0:
                p = 0.0
            table[m, j] = p
            if p > 0.0:
                h -= p * math.log(p)
            f_prev = f
        htab[m] = h
    for kk in range(conc.shape[0]):
        for m in range(n_nodes):
            wnode[m] = 0.0
        hcond = 0.0
        for i in range(conc.shape[1]):
            u = (_stab_scalar(conc[kk, i], sigma_env, beta) - g_lo) / dg
            m = int(u)
            if m < 0:
                m = 0
            if m > n_nodes - 2:
                m = n_nodes - 2
            frac = u - m
            if frac < 0.0:
                frac = 0.0
            if frac > 1.0:
                frac = 1.0
            wnode[m] += w[i] * (1.0 - frac)
            wnode[m + 1] += w[i] * frac
            hcond += w[i] * ((1.0 - frac) * htab[m] + frac * htab[m + 1])
        for j in range(n_cells):
            pbar[j] = 0.0
        for m in range(n_nodes):
            wm = wnode[m]
            if wm > 0.0:
                for j in range(n_cells):
                    pbar[j] += wm * table[m, j]
        hz = 0.0
        for j in range(n_cells):
            if pbar[j] > 0.0:
                hz -= pbar[j] * math.log(pbar[j])
        out_hz[kk] = hz
        out_hcond[kk] = hcond if want_cond else 0.0


__all__ = ["KERNEL_T_CUT", "cell_scores_kernel", "concentrations_kernel", "entropy_kernel", "hz_kernel",
           "table_scores_kernel", "windows_array"]
