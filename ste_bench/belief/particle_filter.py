"""Particle filter over the source term theta = (x, y, q): Eq. 4-6 of the CIG-RL paper plus the
resample-move step the paper cites (docs/design.md, section 4).

    pf = ParticleFilter(n_particles, area, q_prior, plume, sensor, rng, ess_fraction=0.5)
    pf.update(position, z) -> bool        # True when it resampled (+ one MH move)
    pf.x, pf.y, pf.q, pf.log_weights      # (N,) arrays
    pf.weights                            # (N,) normalised
    pf.positions, pf.readings             # (T, 2), (T,) history views
    pf.view() -> BeliefView               # read-only belief for planners
    pf.estimate() -> (2,)                 # weighted mean of (x, y)
    pf.convergence_stat(metric) -> float

Algorithm, per reading z_t at p_t:

1. log w_i += log p(z_t | theta_i) (Eq. 5 in log form, Eq. 3 likelihood), normalise with a max-shift
   log-sum-exp (Eq. 6), ESS = 1 / sum w_i^2.  The same pass adds the reading's log-likelihood to each
   particle's cached history log-likelihood L_i = sum_t log p(z_t | theta_i).
2. If ESS < ess_fraction * N: systematic resampling (one uniform draw), then ONE Metropolis-Hastings
   move per particle: a Gaussian random walk with per-dimension bandwidth h_opt * (weighted std before
   resampling), h_opt = A N^(-1/(d+4)), A = (4/(d+2))^(1/(d+4)), d = 3.  The target is the posterior
   given the WHOLE history (uniform prior x all likelihoods), so the acceptance ratio is
   exp(L(proposal) - L_i): only proposals are evaluated (T readings each), L_i comes from the cache.
   Proposals outside the prior support (area box x q_prior, closed) are rejected without evaluation.

Randomness comes only from the constructor's ``rng`` (drawn in Python, handed to the kernels), so
a seed reproduces the particles bit for bit.  Per ``update`` the common path is one njit call.
Every update allocates fresh weight arrays (and resampling fresh particle arrays), so a
``BeliefView`` handed out earlier stays a valid snapshot of its step.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..sim._fastmath import (
    fast_biased_exponent,
    fast_exp,
    fast_log,
    fast_mantissa,
    log_of_split_product,
)
from ..sim.plume import K_INV_4PI_D, K_INV_LAMBDA, K_R_MIN, K_WIND_X, K_WIND_Y, PlumeParams
from ..sim.sensor import C_MAX, HALF_LOG_2PI, RESIDUAL_CLAMP, SensorModel
from .view import BeliefView

#: Dimension of theta = (x, y, q) for the kernel-density bandwidth rule.
THETA_DIM = 3
_INITIAL_HISTORY = 512


def optimal_bandwidth(n: int, d: int = THETA_DIM) -> float:
    """h_opt = A N^(-1/(d+4)) with A = (4/(d+2))^(1/(d+4)) (Gaussian-kernel rule of thumb)."""
    return (4.0 / (d + 2)) ** (1.0 / (d + 4)) * n ** (-1.0 / (d + 4))


#: Readings are clamped to +-Z_CLAMP before the fused likelihood so z * r cannot overflow; any
#: |z| that large is already far past RESIDUAL_CLAMP, so the result is unchanged.
Z_CLAMP = 1e150


# --------------------------------------------------------------------------------------------- kernels
@njit(inline="always")
def _fused_loglik(px, py, z, xs, ys, qs, inv_4pi_d, wind_x, wind_y, inv_lambda, r_min, sigma_env2, beta2):
    """log p(z | xs, ys, qs) (Eq. 1 + Eq. 3) with one division instead of three.

    With A = q e^(expo) / (4 pi D) the prediction is C = A / r, and
        sigma_T^2 = (sigma_env^2 r^2 + beta^2 A^2) / r^2 = N / r^2,   (z - C)^2 = (z r - A)^2 / r^2,
    so ll = -(M / N + log(N / r^2)) / 2 - log(2 pi) / 2 with M = (z r - A)^2; both ratios come from the
    single reciprocal 1 / (N r^2).  Packed divisions and the sqrt are the slowest instructions of the
    vectorised loop, so fewer of them matter; the result equals ``_loglik(z, _conc(...))`` to
    rounding (the tests compare it with the NumPy twin at rtol 1e-10 or tighter).
    The residual clamp of ``sim.sensor`` applies as |z r - A| <= RESIDUAL_CLAMP r.
    """
    dx = px - xs
    dy = py - ys
    r = max(math.sqrt(dx * dx + dy * dy), r_min)
    # a = C r; C is clamped at C_MAX (sim.sensor) so nn below cannot overflow for absurd q.
    a = min(qs * inv_4pi_d * fast_exp(wind_x * dx - wind_y * dy - r * inv_lambda), C_MAX * r)
    lim = RESIDUAL_CLAMP * r
    dr = min(max(z * r - a, -lim), lim)
    r2 = r * r
    nn = sigma_env2 * r2 + beta2 * a * a
    inv = 1.0 / (nn * r2)
    # (r2 * inv) = 1 / N and (nn * inv) = 1 / r^2: grouped so no intermediate can overflow.
    return -0.5 * (dr * dr * (r2 * inv) + fast_log(nn * (nn * inv))) - HALF_LOG_2PI


@njit
def _update_kernel(px, py, z, x, y, q, k, sigma_env2, beta2, lw_in, hist_ll, lw_out, w_out):
    """Weight update for one reading; returns the ESS of the new weights.

    Args:
        px, py, z: sensor position (m) and reading.
        x, y, q: (N,) particles.  k: (5,) plume constants.  sigma_env2, beta2: sensor noise.
        lw_in: (N,) normalised log-weights before the reading.
        hist_ll: (N,) cached history log-likelihood, incremented IN PLACE by this reading's.
        lw_out, w_out: (N,) outputs: normalised log-weights and weights (sum to 1).
    """
    n = x.shape[0]
    inv_4pi_d, wind_x, wind_y = k[K_INV_4PI_D], k[K_WIND_X], k[K_WIND_Y]
    inv_lambda, r_min = k[K_INV_LAMBDA], k[K_R_MIN]
    z = min(max(z, -Z_CLAMP), Z_CLAMP)
    # Pass 1 has no reduction, so it vectorises; the max and sum live in their own loops.
    for i in range(n):
        ll = _fused_loglik(px, py, z, x[i], y[i], q[i], inv_4pi_d, wind_x, wind_y, inv_lambda, r_min,
                           sigma_env2, beta2)
        hist_ll[i] += ll
        lw_out[i] = lw_in[i] + ll
    m = lw_out[0]
    for i in range(n):
        m = max(m, lw_out[i])
    s = 0.0
    for i in range(n):
        e = fast_exp(lw_out[i] - m)
        w_out[i] = e
        s += e
    # s >= 1 (the max particle contributes exp(0)), so the log and the division are safe.
    shift = m + math.log(s)
    inv_s = 1.0 / s
    ss = 0.0
    for i in range(n):
        lw_out[i] -= shift
        wi = w_out[i] * inv_s
        w_out[i] = wi
        ss += wi * wi
    return 1.0 / ss


@njit(inline="always")
def _weighted_std(a, w):
    """Weighted std of (N,) ``a`` under normalised weights ``w`` (two-pass, clamped at 0)."""
    m = 0.0
    for i in range(a.shape[0]):
        m += w[i] * a[i]
    v = 0.0
    for i in range(a.shape[0]):
        d = a[i] - m
        v += w[i] * d * d
    return math.sqrt(max(v, 0.0))


@njit(inline="always")
def _systematic_indices(w, u0, idx):
    """Systematic resampling: idx[j] = first i with cumsum(w)[i] > (u0 + j) / N, u0 in [0, 1)."""
    n = w.shape[0]
    inv_n = 1.0 / n
    i = 0
    cum = w[0]
    for j in range(n):
        u = (u0 + j) * inv_n
        # i < n - 1 guards the last few u against a cumulative sum that rounds to just below 1.
        while cum <= u and i < n - 1:
            i += 1
            cum += w[i]
        idx[j] = i


#: Readings per block of the history loop: one ``fast_log`` per (block, particle) instead of one per
#: (reading, particle); the mantissa product stays in [1, 2**LOG_BLOCK), far from under/overflow.
LOG_BLOCK = 16


@njit(inline="always")
def _history_loglik(cx, cy, cq, pos, zs, t_len, k, sigma_env2, beta2, out):
    """out[j] = sum_t log p(z_t | cx[j], cy[j], cq[j]) over the first ``t_len`` readings (Eq. 1 + 3).

    Readings in the outer loop and particles in the inner loop: a long, reduction-free, vectorised
    inner loop.  Each term is ``_fused_loglik``'s, -((z - C)^2 / s2 + log s2) / 2 - log(2 pi) / 2, but
    the log is taken once per block of ``LOG_BLOCK`` readings: sum_t log s2_t = log prod_t s2_t, with
    the product kept as an exact mantissa/exponent split (``_fastmath.log_of_split_product``) so it
    cannot under/overflow for any s2 (s2 >= sigma_env^2 >= 1e-24 is normal).  That removes the log
    polynomial and its division from the hot loop (~1.6x faster); the result agrees with summing
    ``_fused_loglik`` (the cached values of ``_update_kernel``) to ~1e-14 relative, well inside the
    tests' rtol 1e-10 against the NumPy twin.
    """
    m = cx.shape[0]
    inv_4pi_d, wind_x, wind_y = k[K_INV_4PI_D], k[K_WIND_X], k[K_WIND_Y]
    inv_lambda, r_min = k[K_INV_LAMBDA], k[K_R_MIN]
    mant = np.empty(m)
    expo = np.empty(m, dtype=np.int64)
    for j in range(m):
        out[j] = 0.0
    t0 = 0
    while t0 < t_len:
        t1 = min(t0 + LOG_BLOCK, t_len)
        for j in range(m):
            mant[j] = 1.0
            expo[j] = 0
        for t in range(t0, t1):
            px = pos[t, 0]
            py = pos[t, 1]
            z = min(max(zs[t], -Z_CLAMP), Z_CLAMP)
            for j in range(m):
                # Same arithmetic as _fused_loglik, minus the log.
                dx = px - cx[j]
                dy = py - cy[j]
                r = max(math.sqrt(dx * dx + dy * dy), r_min)
                a = min(cq[j] * inv_4pi_d * fast_exp(wind_x * dx - wind_y * dy - r * inv_lambda), C_MAX * r)
                lim = RESIDUAL_CLAMP * r
                dr = min(max(z * r - a, -lim), lim)
                r2 = r * r
                nn = sigma_env2 * r2 + beta2 * a * a
                inv = 1.0 / (nn * r2)
                s2 = nn * (nn * inv)  # sigma_T^2 = N / r^2
                out[j] -= 0.5 * (dr * dr * (r2 * inv))
                mant[j] *= fast_mantissa(s2)
                expo[j] += fast_biased_exponent(s2)
        nb = t1 - t0
        c = -HALF_LOG_2PI * nb
        for j in range(m):
            out[j] += c - 0.5 * log_of_split_product(mant[j], expo[j], nb)
        t0 = t1


@njit
def _resample_move_kernel(w, x, y, q, hist_ll, u0, eps, u, pos, zs, t_len, k, sigma_env2, beta2,
                          bounds, h, x_out, y_out, q_out, hist_out):
    """Systematic resampling followed by one MH random-walk move per particle.

    Args:
        w: (N,) normalised weights.  x, y, q, hist_ll: (N,) particles and cached history log-lik.
        u0: uniform [0, 1) for the systematic comb.  eps: (3, N) standard normals for the proposals.
        u: (N,) uniforms [0, 1) for the acceptance tests.
        pos, zs, t_len: history (cap, 2) positions and (cap,) readings; the first ``t_len`` are used.
        bounds: (6,) prior support x0, x1, y0, y1, q0, q1.  h: bandwidth factor h_opt.
        x_out, y_out, q_out, hist_out: (N,) outputs (the moved, equally weighted particles).

    Returns:
        The number of accepted moves.
    """
    n = w.shape[0]
    sx = h * _weighted_std(x, w)
    sy = h * _weighted_std(y, w)
    sq = h * _weighted_std(q, w)
    idx = np.empty(n, dtype=np.int64)
    _systematic_indices(w, u0, idx)
    for j in range(n):
        i = idx[j]
        x_out[j] = x[i]
        y_out[j] = y[i]
        q_out[j] = q[i]
        hist_out[j] = hist_ll[i]
    # Proposals inside the prior support are packed contiguously so the history loop stays dense.
    x0, x1, y0, y1, q0, q1 = bounds[0], bounds[1], bounds[2], bounds[3], bounds[4], bounds[5]
    cx = np.empty(n)
    cy = np.empty(n)
    cq = np.empty(n)
    slot = np.empty(n, dtype=np.int64)
    m = 0
    for j in range(n):
        xp = x_out[j] + sx * eps[0, j]
        yp = y_out[j] + sy * eps[1, j]
        qp = q_out[j] + sq * eps[2, j]
        if x0 <= xp <= x1 and y0 <= yp <= y1 and q0 <= qp <= q1:
            cx[m] = xp
            cy[m] = yp
            cq[m] = qp
            slot[m] = j
            m += 1
    ll = np.empty(m)
    _history_loglik(cx[:m], cy[:m], cq[:m], pos, zs, t_len, k, sigma_env2, beta2, ll)
    accepted = 0
    for a in range(m):
        j = slot[a]
        # Uniform prior: accept with probability min(1, exp(L' - L)); u < 1 always accepts L' >= L.
        if u[j] < fast_exp(min(ll[a] - hist_out[j], 0.0)):
            x_out[j] = cx[a]
            y_out[j] = cy[a]
            q_out[j] = cq[a]
            hist_out[j] = ll[a]
            accepted += 1
    return accepted


# ------------------------------------------------------------------------------------------ public API
class ParticleFilter:
    """Log-weight particle filter over theta = (x, y, q) with ESS-triggered resample-move.

    Args:
        n_particles: N (the paper uses 2,000).
        area: (x0, x1, y0, y1) search area in m: the uniform prior on the source position.
        q_prior: (q0, q1) uniform prior range of the release rate (0 <= q0 < q1).
        plume: plume parameters assumed by the filter (known, as in the paper).
        sensor: sensor noise model assumed by the filter.
        rng: the only source of randomness (initial particles, resampling, MH draws).
        ess_fraction: resample when ESS < ess_fraction * N (0.5: docs/conventions.md, section 5).

    Attributes:
        x, y, q: (N,) particles (m, m, release units).  log_weights, weights: (N,) normalised.
        scales: (3,) area width, area height, q prior width (for the normalised metric).
        n_resamples, n_accepted: counters of resample-move steps and accepted MH moves.
    """

    def __init__(self, n_particles: int, area, q_prior, plume: PlumeParams, sensor: SensorModel,
                 rng: np.random.Generator, ess_fraction: float = 0.5):
        n = int(n_particles)
        if n < 2:
            raise ValueError(f"n_particles={n_particles} must be >= 2")
        x0, x1, y0, y1 = (float(v) for v in area)
        q0, q1 = (float(v) for v in q_prior)
        if not all(math.isfinite(v) for v in (x0, x1, y0, y1, q0, q1)):
            raise ValueError(f"area {area} and q_prior {q_prior} must be finite")
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"area must be (x0, x1, y0, y1) with x0 < x1 and y0 < y1, got {area}")
        if not (0.0 <= q0 < q1):
            raise ValueError(f"q_prior must be (q0, q1) with 0 <= q0 < q1, got {q_prior}")
        if not (0.0 <= ess_fraction <= 1.0):
            raise ValueError(f"ess_fraction={ess_fraction} must lie in [0, 1]")
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (e.g. np.random.default_rng(seed))")
        self.n = n
        self.area = (x0, x1, y0, y1)
        self.q_prior = (q0, q1)
        self.plume, self.sensor, self.rng = plume, sensor, rng
        self.ess_fraction = float(ess_fraction)
        self.scales = np.array([x1 - x0, y1 - y0, q1 - q0])
        self.x = rng.uniform(x0, x1, n)
        self.y = rng.uniform(y0, y1, n)
        self.q = rng.uniform(q0, q1, n)
        self.log_weights = np.full(n, -math.log(n))
        self._w = np.full(n, 1.0 / n)
        self.hist_ll = np.zeros(n)
        # Hot-path constants, computed once.
        self._k = plume.constants()
        self._sigma_env2 = sensor.sigma_env**2
        self._beta2 = sensor.beta**2
        self._bounds = np.array([x0, x1, y0, y1, q0, q1])
        self._h = optimal_bandwidth(n)
        self._ess_threshold = self.ess_fraction * n
        self._pos = np.empty((_INITIAL_HISTORY, 2))
        self._z = np.empty(_INITIAL_HISTORY)
        self._t = 0
        self.ess = float(n)
        self.n_resamples = 0
        self.n_accepted = 0

    # ---- history -------------------------------------------------------------------------------
    @property
    def weights(self) -> np.ndarray:
        """(N,) normalised weights (sum to 1)."""
        return self._w

    @property
    def positions(self) -> np.ndarray:
        """(T, 2) read-only view of the sensing positions so far, m."""
        v = self._pos[: self._t]
        v.flags.writeable = False
        return v

    @property
    def readings(self) -> np.ndarray:
        """(T,) read-only view of the readings so far."""
        v = self._z[: self._t]
        v.flags.writeable = False
        return v

    def _grow_history(self) -> None:
        cap = 2 * self._pos.shape[0]
        pos, z = np.empty((cap, 2)), np.empty(cap)
        pos[: self._t] = self._pos[: self._t]
        z[: self._t] = self._z[: self._t]
        self._pos, self._z = pos, z

    # ---- update ----------------------------------------------------------------------------------
    def update(self, position, z: float) -> bool:
        """Assimilate reading ``z`` taken at ``position`` (x, y) in m; True when it resampled.

        Raises:
            ValueError: for a non-finite reading or position (drop or repair it first: the
                filter's weights would otherwise be undefined).  Huge finite readings are fine.
        """
        px = float(position[0])
        py = float(position[1])
        z = float(z)
        if not (math.isfinite(z) and math.isfinite(px) and math.isfinite(py)):
            raise ValueError(
                f"non-finite reading z={z!r} at ({px!r}, {py!r}): drop the reading (or clip it to a "
                "finite value) before calling ParticleFilter.update"
            )
        t = self._t
        if t == self._z.shape[0]:
            self._grow_history()
        self._pos[t, 0] = px
        self._pos[t, 1] = py
        self._z[t] = z
        self._t = t + 1
        n = self.n
        lw = np.empty(n)
        w = np.empty(n)
        ess = _update_kernel(px, py, z, self.x, self.y, self.q, self._k, self._sigma_env2, self._beta2,
                             self.log_weights, self.hist_ll, lw, w)
        self.log_weights = lw
        self._w = w
        self.ess = ess
        if ess < self._ess_threshold:
            self._resample_move()
            return True
        return False

    def _resample_move(self) -> None:
        n, rng = self.n, self.rng
        # Draw order is part of the reproducibility contract (tests/reference twins use the same).
        u0 = rng.random()
        eps = rng.standard_normal((THETA_DIM, n))
        u = rng.random(n)
        x, y, q, hist = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        self.n_accepted += _resample_move_kernel(
            self._w, self.x, self.y, self.q, self.hist_ll, u0, eps, u, self._pos, self._z, self._t,
            self._k, self._sigma_env2, self._beta2, self._bounds, self._h, x, y, q, hist)
        self.x, self.y, self.q, self.hist_ll = x, y, q, hist
        self.log_weights = np.full(n, -math.log(n))
        self._w = np.full(n, 1.0 / n)
        self.ess = float(n)
        self.n_resamples += 1

    # ---- summaries -------------------------------------------------------------------------------
    def view(self) -> BeliefView:
        """A read-only snapshot of the belief for planners."""
        return BeliefView(self.x, self.y, self.q, self._w, self.scales)

    def estimate(self) -> np.ndarray:
        """(2,) weighted mean of the particles' (x, y), m."""
        return self.view().estimate

    def convergence_stat(self, metric: str) -> float:
        """Convergence statistic under ``metric`` ("position_std_m" or "normalised_std")."""
        return self.view().convergence_stat(metric)
