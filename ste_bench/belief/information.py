"""Information measures on the particle belief: entropy, mutual information (paper Eq. IG) and the
entropy of the predictive reading distribution (Entrotaxis).

Notation: particles theta_i = (x_i, y_i, q_i) with normalised weights w_i (i = 1..N); a candidate
sensing position p_k (k = 1..K); C_ik = C(p_k | theta_i) the mean concentration of Eq. 1; the sensor
model of Eq. 2 makes a reading Gaussian, z ~ N(C_ik, sigma_T(C_ik)^2), sigma_T^2 = sigma_env^2 + beta^2 C^2.

Future readings are discretised (the paper's sum over z_hat in Eq. IG), and the discretisation is the
ONE convention below, shared by every function here and by every consumer (Infotaxis, Entrotaxis, the
DRL rewards):

Reading grid convention (``ReadingGrid``, ``make_grid``)
    * One grid per decision, shared by all K candidates, so their scores are comparable.
    * ``n_cells`` cells with *open end cells*: interior edges b_1 < ... < b_{n-1}, b_0 = -inf and
      b_n = +inf.  A cell's probability under particle i is the exact Gaussian mass
      P_ij = Phi((b_{j+1} - C_i) / sigma_i) - Phi((b_j - C_i) / sigma_i), so every row sums to 1 and
      no reading is ever lost off the end of the grid (a midpoint density times a cell width neither
      sums to 1 nor handles C > z_max; SPEED.md lesson 3).
    * Default range: b_1 = z_min = min_ik(C_ik - k_sigma sigma_T(C_ik)),
      b_{n-1} = z_max = max_ik(C_ik + k_sigma sigma_T(C_ik)) over all candidates and particles, so
      no particle's prediction sits in an open end cell (where particles would be indistinguishable).
    * Default spacing "asinh": edges uniform in the variance-stabilised reading
      g(z) = asinh(beta z / sigma_env) / beta (g(z) = z / sigma_env when beta = 0), whose derivative is
      1 / sigma_T(z).  Every cell is then the same fraction of the local noise std.  A uniform grid over
      [z_min, z_max] makes cells much wider than sigma_env near zero whenever one particle sits near
      a candidate (C up to q / (4 pi D r_min), thousands of units), which understates the
      information in the low readings that most particles predict (SPEED.md lesson 3;
      ``tests/test_information.py::test_asinh_grid_converges_faster_than_uniform`` measures it).
      "uniform" spacing stays available.
    * Default ``n_cells = 50``.

Mutual information (Eq. IG) is computed with the identity
    I(p_k) = H(Z_k) - sum_i w_i H(Z_k | theta_i),
    H(Z_k) = -sum_j pbar_kj log pbar_kj,   pbar_kj = sum_i w_i P_ikj,
    H(Z_k | theta_i) = -sum_j P_ikj log P_ikj,
which on the discretised reading equals the paper's literal form -- prior entropy -sum_i w_i log w_i
minus the expected entropy of the reweighted particles w'_i ∝ w_i P_ikj -- exactly (the NumPy twin in
``tests/reference/numpy_information.py`` evaluates the literal form; the tests compare them), but
needs no per-cell posterior pass.  Entropies are in nats.

Entrotaxis (Hutchinson et al. 2018) maximises H(Z_k), the first term, on the same grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..sim._fastmath import fast_exp, fast_log
from ..sim.plume import PlumeParams, concentration_kernel
from ..sim.sensor import SensorModel
from ._special import T_CUT, log_unit_interval, normal_tail_split
from .view import BeliefView

#: Default number of reading cells (including the two open end cells).
DEFAULT_N_CELLS = 50
#: Default half-width of the grid range beyond the extreme predictions, in units of sigma_T.
DEFAULT_K_SIGMA = 4.0
#: Default edge spacing: "asinh" (uniform in the variance-stabilised reading) or "uniform".
DEFAULT_SPACING = "asinh"
#: Default scoring method ("exact" or "table", see ``cell_scores``) and the table's node density.
DEFAULT_METHOD = "exact"
DEFAULT_NODES_PER_SIGMA = 20.0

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


# ----------------------------------------------------------------------------------------------------
# Reading grid
# ----------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ReadingGrid:
    """The discretisation of a future reading: ``n_cells`` cells, the two end cells open.

    Attributes:
        edges: (n_cells - 1,) strictly increasing interior cell edges b_1..b_{n-1}, concentration
            units.  Cell 0 is (-inf, b_1], cell n-1 is (b_{n-1}, +inf).
    """

    edges: np.ndarray

    def __post_init__(self) -> None:
        e = np.ascontiguousarray(self.edges, dtype=np.float64)
        if e.ndim != 1 or e.shape[0] < 1:
            raise ValueError(f"edges must be 1-D with at least one edge (2 cells), got shape {e.shape}")
        if not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
            raise ValueError("edges must be finite and strictly increasing")
        e.flags.writeable = False
        object.__setattr__(self, "edges", e)

    @property
    def n_cells(self) -> int:
        return self.edges.shape[0] + 1

    @property
    def z_min(self) -> float:
        """Lowest interior edge b_1: readings below it fall in the open low cell."""
        return float(self.edges[0])

    @property
    def z_max(self) -> float:
        """Highest interior edge b_{n-1}: readings above it fall in the open high cell."""
        return float(self.edges[-1])


def _stabilise(z, sensor: SensorModel):
    """g(z) = asinh(beta z / sigma_env) / beta, dg/dz = 1 / sigma_T(z); z / sigma_env when beta = 0."""
    if sensor.beta == 0.0:
        return np.asarray(z, dtype=np.float64) / sensor.sigma_env
    return np.arcsinh(sensor.beta * np.asarray(z, dtype=np.float64) / sensor.sigma_env) / sensor.beta


def _unstabilise(g, sensor: SensorModel):
    if sensor.beta == 0.0:
        return np.asarray(g, dtype=np.float64) * sensor.sigma_env
    return np.sinh(sensor.beta * np.asarray(g, dtype=np.float64)) * sensor.sigma_env / sensor.beta


def make_grid(
    concentrations,
    sensor: SensorModel,
    n_cells: int = DEFAULT_N_CELLS,
    k_sigma: float = DEFAULT_K_SIGMA,
    spacing: str = DEFAULT_SPACING,
    z_min: float | None = None,
    z_max: float | None = None,
) -> ReadingGrid:
    """The decision's reading grid (module docstring: "Reading grid convention").

    Args:
        concentrations: predicted mean concentrations C_ik, any shape (typically (K, N) from
            ``predicted_concentrations``), concentration units.  Only their extremes are used.
        sensor: the sensor model the filter assumes (sigma_env, beta).
        n_cells: number of cells (>= 2), the two open end cells included.
        k_sigma: the range reaches k_sigma * sigma_T beyond the lowest and highest prediction.
        spacing: "asinh" (default; uniform in asinh(beta z / sigma_env) / beta) or "uniform".
        z_min, z_max: override the lowest / highest interior edge (concentration units).

    Returns:
        A ``ReadingGrid`` with n_cells - 1 interior edges from z_min to z_max.
    """
    n_cells = int(n_cells)
    if n_cells < 2:
        raise ValueError(f"n_cells={n_cells} must be >= 2")
    if not (math.isfinite(k_sigma) and k_sigma >= 0):
        raise ValueError(f"k_sigma={k_sigma!r} must be a finite number >= 0")
    if spacing not in ("asinh", "uniform"):
        raise ValueError(f"spacing={spacing!r} must be 'asinh' or 'uniform'")
    c = np.asarray(concentrations, dtype=np.float64)
    if z_min is None or z_max is None:
        if c.size == 0 or not np.all(np.isfinite(c)):
            raise ValueError("concentrations must be non-empty and finite to set the grid range")
    if z_min is None:
        c_lo = float(c.min())
        z_min = c_lo - k_sigma * float(sensor.sigma_total(c_lo))
    if z_max is None:
        c_hi = float(c.max())
        z_max = c_hi + k_sigma * float(sensor.sigma_total(c_hi))
    z_min, z_max = float(z_min), float(z_max)
    if not z_max > z_min:
        # All predictions identical and k_sigma = 0: widen to one noise std either side.
        z_min, z_max = z_min - sensor.sigma_env, z_max + sensor.sigma_env
    if n_cells == 2:
        return ReadingGrid(np.array([0.5 * (z_min + z_max)]))
    if spacing == "uniform":
        edges = np.linspace(z_min, z_max, n_cells - 1)
    else:
        g = np.linspace(_stabilise(z_min, sensor), _stabilise(z_max, sensor), n_cells - 1)
        edges = _unstabilise(g, sensor)
        edges[0], edges[-1] = z_min, z_max  # exact ends despite the round trip
    return ReadingGrid(edges)


# ----------------------------------------------------------------------------------------------------
# Kernels (structure of arrays; private)
#
# cache=False (measured): with fastmath reductions these kernels give different last bits when loaded
# from Numba's on-disk cache than when freshly compiled (30 of 40 random beliefs differed by ~3e-15
# relative; the particle-filter kernels do not show it).  A near-tied Infotaxis decision could then
# differ between a cold and a warm run, breaking bit-for-bit reproducibility.  Compiling in every
# process costs ~2 s once per process and makes every process run the same code.
# ----------------------------------------------------------------------------------------------------


@njit(cache=False)
def _entropy_kernel(w):
    h = 0.0
    for i in range(w.shape[0]):
        if w[i] > 0.0:
            h -= w[i] * math.log(w[i])
    return h


@njit(cache=False)
def _concentrations_kernel(xs, ys, qs, cand, k, out):
    for c in range(cand.shape[0]):
        concentration_kernel(cand[c, 0], cand[c, 1], xs, ys, qs, k, out[c])


@njit(inline="always", cache=False)
def _asinh_fast(x):
    """asinh(x) = sign(x) log(|x| + sqrt(x^2 + 1)) with the vectorisable ``fast_log``.

    Only used to *guess* window indices (``_windows``), which are then corrected against the true
    edges, so its accuracy (absolute error ~1e-16 |log|, worse near 0 by cancellation) never matters.
    |x| is clamped to 1e150 so x^2 stays finite (fastmath assumes no inf).
    """
    a = min(abs(x), 1e150)
    r = fast_log(a + math.sqrt(a * a + 1.0))
    return r if x >= 0.0 else -r


@njit(inline="always", cache=False)
def _windows(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1):
    """Each particle's tail window for one candidate: j0_i = #{edges < C_i - T_CUT s_i} and
    j1_i = #{edges <= C_i + T_CUT s_i} (the edges j0_i <= j < j1_i need the normal tail; below it the
    CDF is taken as 0, above it as 1: ``KERNEL_T_CUT``).  Also fills cs = C_i and inv = 1 / sigma_T(C_i).

    O(N) instead of counting the edges (O(N n_edges)): the default grid's edges are uniform in
    u(z) = asinh(beta z / sigma_env) (module docstring), so u(lo) read on the edges' u-scale guesses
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


@njit(cache=False)
def _windows_array(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1):
    """``_windows`` as a callable kernel (tests compare it with the brute-force edge count)."""
    _windows(conc_k, sigma_env, beta, edges, cs, inv, lo, hi, j0, j1)


def _make_scores_kernel(want_cond: bool):
    """Build the exact scoring kernel for one value of ``want_cond`` (a compile-time constant).

    Why a factory: with ``want_cond`` a runtime argument LLVM if-converted the ``if want_cond`` in the
    edge loop into a select, so Entrotaxis paid for the log it then discarded (measured: the H(Z)-only
    run was as slow as the MI run).  As a closure constant the branch is folded away at compile time.
    """

    @njit(inline="always", cache=False)
    def edge_pass(e, c, inv_s, w, q_prev, up_prev, ga, hs):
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

    @njit(inline="always", cache=False)
    def close_pass(w, q_prev, up_prev):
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

    @njit(cache=False)
    def kernel(conc, w, sigma_env, beta, edges, out_hz, out_hcond, scratch):
        """For each candidate k (row of ``conc``, (K, N)): H(Z_k) into out_hz[k] and, when the kernel
        was built with ``want_cond``, sum_i w_i H(Z_k | theta_i) into out_hcond[k] (nats; else 0).
        ``scratch`` is an (n_cells,) work array.

        Layout (SPEED.md lesson 1): edges outer, particles inner, so every inner loop is a long,
        contiguous, branch-free run over particles.  A particle's CDF is 0 at every edge below
        C_i - T_CUT sigma_i and 1 above C_i + T_CUT sigma_i (T_CUT = KERNEL_T_CUT = 7.5: ``KERNEL_T_CUT``
        bounds the effect), so only the edges of
        its window [j0_i, j1_i) (``_windows``) need the normal tail.  Particles are counting-sorted by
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
                pj, hj = close_pass(sw[a0:a1], q_prev[a0:a1], up_prev[a0:a1])
                if j < n_edges:
                    b1 = b_run[j]
                    if b1 > a1:
                        p2, h2 = edge_pass(edges[j], sc[a1:b1], si[a1:b1], sw[a1:b1], q_prev[a1:b1],
                                           up_prev[a1:b1], g_buf[a1:b1], h_buf[a1:b1])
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

    return kernel


#: Exact scores: H(Z_k) and sum_i w_i H(Z_k | theta_i) (Infotaxis).
_cell_scores_kernel = _make_scores_kernel(True)
#: Exact H(Z_k) only (Entrotaxis; out_hcond is set to 0).
_hz_kernel = _make_scores_kernel(False)


@njit(cache=False)
def _stab_scalar(z, sigma_env, beta):
    if beta == 0.0:
        return z / sigma_env
    return math.asinh(beta * z / sigma_env) / beta


@njit(cache=False)
def _unstab_scalar(g, sigma_env, beta):
    if beta == 0.0:
        return g * sigma_env
    return math.sinh(beta * g) * sigma_env / beta


@njit(cache=False)
def _table_scores_kernel(conc, w, sigma_env, beta, edges, g_lo, dg, want_cond, table, htab, wnode,
                         pbar, out_hz, out_hcond):
    """Tabulated twin of ``_cell_scores_kernel``: the cell probabilities depend on a particle only
    through C (SPEED.md lesson 2), so they are tabulated once per decision at M = table.shape[0]
    nodes C_m uniform in the variance-stabilised reading g (spacing dg, in sigma_T units), shared by
    all candidates.  Each particle's weight is split linearly between its two neighbouring nodes, so
    per candidate the work is O(N) plus O(M n_cells), with no erfc or log per particle.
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


# ----------------------------------------------------------------------------------------------------
# Public functions
# ----------------------------------------------------------------------------------------------------


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view (no copy).

    Numba compiles a separate specialisation for read-only arrays, and under fastmath two
    specialisations of one reduction may vectorise differently and so round differently.  Every public
    entry point hands the kernels read-only arrays, as a ``BeliefView`` does, so one specialisation
    serves all callers and a tuple input gives the same bits as the equivalent belief view.
    """
    v = a.view()
    v.flags.writeable = False
    return v


def _as_arrays(belief_or_arrays):
    """(x, y, q, w) as contiguous, read-only float64 (N,) arrays from a BeliefView or a 4-tuple."""
    if isinstance(belief_or_arrays, BeliefView):
        b = belief_or_arrays
        arrs = (b.x, b.y, b.q, b.weights)
    else:
        try:
            arrs = tuple(belief_or_arrays)
        except TypeError:
            raise TypeError("belief must be a BeliefView or an (x, y, q, weights) tuple of arrays") from None
        if len(arrs) != 4:
            raise ValueError(f"belief arrays must be (x, y, q, weights), got {len(arrs)} arrays")
    x, y, q, w = (_readonly(np.ascontiguousarray(a, dtype=np.float64)) for a in arrs)
    if x.ndim != 1 or not (x.shape == y.shape == q.shape == w.shape) or x.shape[0] == 0:
        raise ValueError(f"x, y, q, weights must be 1-D of equal non-zero length, got "
                         f"{x.shape}, {y.shape}, {q.shape}, {w.shape}")
    return x, y, q, w


def _as_weights(w) -> np.ndarray:
    w = _readonly(np.ascontiguousarray(w, dtype=np.float64))
    if w.ndim != 1 or w.shape[0] == 0:
        raise ValueError(f"weights must be 1-D and non-empty, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and >= 0")
    if abs(w.sum() - 1.0) > 1e-6:
        raise ValueError(f"weights must sum to 1 (got {w.sum():.9g}); normalise them first")
    return w


def _as_candidates(candidates) -> np.ndarray:
    cand = np.ascontiguousarray(np.asarray(candidates, dtype=np.float64).reshape(-1, 2))
    if not np.all(np.isfinite(cand)):
        raise ValueError("candidate positions must be finite")
    return cand


def belief_entropy(weights) -> float:
    """Shannon entropy -sum_i w_i log w_i of the normalised particle weights, nats (first term of Eq. IG).

    Args:
        weights: (N,) normalised weights (>= 0, summing to 1), or a BeliefView.
    """
    if isinstance(weights, BeliefView):
        weights = weights.weights
    return float(_entropy_kernel(_as_weights(weights)))


def predicted_concentrations(belief_or_arrays, candidates, plume: PlumeParams) -> np.ndarray:
    """C_ik = C(p_k | theta_i) of Eq. 1 for every candidate and particle.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays.
        candidates: (K, 2) candidate sensing positions, m.
        plume: the plume parameters the filter assumes.

    Returns:
        (K, N) float64 concentrations.
    """
    x, y, q, _ = _as_arrays(belief_or_arrays)
    cand = _as_candidates(candidates)
    out = np.empty((cand.shape[0], x.shape[0]))
    _concentrations_kernel(x, y, q, cand, plume.constants(), out)
    return out


def information_scores(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    *,
    n_cells: int = DEFAULT_N_CELLS,
    k_sigma: float = DEFAULT_K_SIGMA,
    spacing: str = DEFAULT_SPACING,
    want_mi: bool = True,
    method: str = DEFAULT_METHOD,
    nodes_per_sigma: float = DEFAULT_NODES_PER_SIGMA,
) -> tuple[np.ndarray, np.ndarray, ReadingGrid]:
    """H(Z_k) and I(p_k) (Eq. IG) for every candidate in one pass; the building block of the others.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays (weights
            normalised).
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        grid: the decision's reading grid; None builds the default one from the candidates' predicted
            concentrations with ``make_grid(C, sensor, n_cells, k_sigma, spacing)``.
        want_mi: False skips the conditional-entropy term (Entrotaxis needs H(Z) only); the returned
            MI is then all NaN.
        method, nodes_per_sigma: "exact" (default) or "table", see ``cell_scores``.

    Returns:
        (predictive_entropy (K,), mutual_information (K,), grid), entropies in nats.
    """
    x, y, q, w = _as_arrays(belief_or_arrays)
    w = _as_weights(w)
    cand = _as_candidates(candidates)
    conc = np.empty((cand.shape[0], x.shape[0]))
    _concentrations_kernel(x, y, q, cand, plume.constants(), conc)
    if grid is None:
        grid = make_grid(conc, sensor, n_cells=n_cells, k_sigma=k_sigma, spacing=spacing)
    elif not isinstance(grid, ReadingGrid):
        raise TypeError(f"grid must be a ReadingGrid (see make_grid), got {type(grid).__name__}")
    hz, hcond = cell_scores(conc, w, sensor, grid, want_mi=want_mi, method=method,
                            nodes_per_sigma=nodes_per_sigma)
    mi = hz - hcond if want_mi else np.full_like(hz, np.nan)
    return hz, mi, grid


def cell_scores(conc, weights, sensor: SensorModel, grid: ReadingGrid, want_mi: bool = True,
                method: str = DEFAULT_METHOD, nodes_per_sigma: float = DEFAULT_NODES_PER_SIGMA):
    """H(Z_k) and sum_i w_i H(Z_k | theta_i) from precomputed concentrations (for callers that have them).

    Args:
        conc: (K, N) predicted concentrations C_ik.
        weights: (N,) normalised weights.
        sensor: the sensor model (sigma_env, beta).
        grid: the reading grid.
        want_mi: False skips the conditional term (returned as zeros).
        method: "exact" (default: one erfc per particle and edge within 7.5 sigma) or "table" (cell
            probabilities tabulated per decision at nodes uniform in the variance-stabilised reading,
            ``nodes_per_sigma`` nodes per sigma_T, particles interpolated linearly between nodes;
            SPEED.md lesson 2).  The table method's MI differs from the exact one by ~1e-4 relative
            (``tests/test_information.py`` measures it); it can then swap two candidates whose scores
            are that close, which is why "exact" stays the default.

    Returns:
        (hz (K,), hcond (K,)) in nats; I = hz - hcond.
    """
    conc = np.ascontiguousarray(np.atleast_2d(conc), dtype=np.float64)
    w = _as_weights(weights)
    if conc.ndim != 2 or conc.shape[1] != w.shape[0]:
        raise ValueError(f"conc must be (K, N) with N = {w.shape[0]}, got {conc.shape}")
    hz = np.empty(conc.shape[0])
    hcond = np.empty(conc.shape[0])
    scratch = np.empty(grid.n_cells)
    if method == "exact":
        kernel = _cell_scores_kernel if want_mi else _hz_kernel
        kernel(conc, w, sensor.sigma_env, sensor.beta, grid.edges, hz, hcond, scratch)
    elif method == "table":
        if not (math.isfinite(nodes_per_sigma) and nodes_per_sigma > 0):
            raise ValueError(f"nodes_per_sigma={nodes_per_sigma!r} must be a finite number > 0")
        g = _stabilise(conc, sensor)
        g_lo, g_hi = float(g.min()), float(g.max())
        dg = 1.0 / nodes_per_sigma
        n_nodes = max(int(math.ceil((g_hi - g_lo) / dg)) + 1, 2)
        table = np.empty((n_nodes, grid.n_cells))
        _table_scores_kernel(conc, w, sensor.sigma_env, sensor.beta, grid.edges, g_lo, dg, bool(want_mi),
                             table, np.empty(n_nodes), np.empty(n_nodes), scratch, hz, hcond)
    else:
        raise ValueError(f"method={method!r} must be 'exact' or 'table'")
    return hz, hcond


def mutual_information(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> np.ndarray:
    """Mutual information I(p_k) of paper Eq. IG between the source term and one future reading at each
    candidate: the expected reduction of the belief entropy, nats.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays.
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        grid: the decision's reading grid, or None for the default (``make_grid``; ``grid_options``
            n_cells, k_sigma, spacing, and method / nodes_per_sigma are passed on).

    Returns:
        (K,) float64 MI values, 0 <= I <= min(H(w), H(Z)) up to rounding.
    """
    return information_scores(belief_or_arrays, candidates, plume, sensor, grid, **grid_options)[1]


def predictive_entropy(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    grid: ReadingGrid | None = None,
    **grid_options,
) -> np.ndarray:
    """Entropy H(Z_k) of the predictive distribution of one future reading at each candidate
    (Entrotaxis), on the decision's reading grid, nats.

    Arguments as for ``mutual_information``.  Returns (K,) float64, 0 <= H <= log(n_cells).
    """
    return information_scores(belief_or_arrays, candidates, plume, sensor, grid, want_mi=False,
                              **grid_options)[0]
