"""Gaussian-mixture summary of the particle belief: the DRL agent's belief features (CIG-RL Eq. 14-15).

Every environment step the DRL agent (CIG-RL) needs a fixed-size summary of the weighted particles
theta_i = (x_i, y_i, q_i), w_i.  The paper fits a Gaussian mixture with L = 3 components to them and puts
each component's mean, the diagonal of its covariance and its mixing weight into the state,
"consistently ordered to avoid label switching".  ``fit_weighted_gmm`` is that fit (weighted EM, full
3x3 covariances, deterministic, warm-startable from the previous step's fit) and ``gmm_state_vector``
the state layout.

Coordinates.  The fit is done, and its means / covariances are returned, in NORMALISED coordinates
    u = (theta - offsets) / scales,
so metres over a 60 m area and release rates in [0, 5000] become comparable.  The caller passes
``scales = (Lx, Ly, q_max - q_min)`` and ``offsets = (x_min, y_min, q_min)``; the prior box is then the
unit cube.  The same scales / offsets must be passed again when a fit is used as ``init``.

Algorithm (the NumPy twin ``tests/reference/numpy_gmm.py`` is the same algorithm, written plainly):

* E-step: log r_il = log pi_l + log N(u_i | mu_l, S_l) - log p(u_i), with log p(u_i) by log-sum-exp
  over the components; closed-form 3x3 Cholesky, log-det and triangular solve per component.
* M-step with particle weight w_i r_il: pi_l = sum_i w_i r_il, weighted mean and full covariance
  (two passes), plus ``reg`` on the diagonal (particles resampled into exact duplicates would
  otherwise collapse a component to a point).
* Stopping: after each M-step the weighted mean log-likelihood sum_i w_i log p(u_i) of the NEW
  parameters is computed; EM stops when it improved by less than ``tol`` (never in an iteration that
  re-seeded a component) or after ``n_iter`` M-steps.  The returned ``log_likelihood`` belongs to the
  returned parameters (one more E-step than M-steps).
* Cold start (``init=None``): particles are sorted (stably) along the normalised dimension of largest
  weighted variance and split by cumulative weight into L parts of weight ~1/L each: particle j (in
  sorted order) goes to part floor(L * (c_j - w_j / 2)), c_j the inclusive cumulative weight (its
  "midpoint quantile").  Each part gives the initial weight, mean and covariance (+ reg) of one
  component.  No randomness anywhere, so the same belief always gives the same fit.
* Re-seeding: a component whose weight is below ``min(1e-3, 0.5 / L)`` (an empty cold-start part, a
  warm-start component whose particles are gone, or one that EM starves) is re-seeded at the
  worst-explained heavy particle, argmax_i (log w_i - log p(u_i)) (largest ratio of particle weight
  to mixture density, over particles with w_i > 0), with the pooled covariance of all particles
  (+ reg) and weight 1e-3 (the threshold).  Several dead components are re-seeded one after another:
  each new one is added to the mixture density before the next is placed, and later seeds skip
  particles that coincide with an earlier seed (unless no other heavy particle is left), so two seeds
  do not start identical and stay identical.  The fit therefore always returns L
  finite components with positive-definite covariances, also for degenerate beliefs (all particles
  identical, N < L, one particle carrying all the weight).
* Ordering of the returned components: weight descending, near-ties (|dw| < 1e-9) by mean x, then mean
  y (see ``_order``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cmp_to_key

import numpy as np

from .._arrays import readonly_view
from .._jit import njit
from ..sim._fastmath import fast_exp, fast_log
from .view import _weighted_moments

#: A component lighter than this (or than 0.5 / L for very many components) is re-seeded.
MIN_WEIGHT = 1e-3
#: Two weights closer than this count as tied for the output order (then mean x, then mean y decide).
WEIGHT_TIE = 1e-9
#: Component log-densities are floored here so log-sum-exp never sees -inf (inf - inf = NaN).
LOGP_FLOOR = -1e300
LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True, eq=False)
class GMMFit:
    """A weighted Gaussian-mixture fit over normalised theta, u = (theta - offsets) / scales.

    Attributes:
        means: (L, 3) component means (normalised coordinates; order u_x, u_y, u_q).
        covs: (L, 3, 3) full component covariances (normalised coordinates; include ``reg``).
        weights: (L,) mixing weights, descending (ties by mean x, then mean y), sum to 1.
        log_likelihood: weighted mean log-likelihood sum_i w_i log p(u_i) of the particles under this
            fit, with p the density in normalised coordinates (nats).
        n_iter: EM iterations (M-steps) run.

    The arrays are read-only, so a fit can be kept and passed back as ``init`` safely.
    ``eq=False``: dataclass equality on arrays is ambiguous; compare the fields with NumPy.
    """

    means: np.ndarray
    covs: np.ndarray
    weights: np.ndarray
    log_likelihood: float
    n_iter: int

    @property
    def n_components(self) -> int:
        return self.weights.shape[0]

    @property
    def variances(self) -> np.ndarray:
        """(L, 3) diagonals of ``covs`` (normalised coordinates)."""
        return np.diagonal(self.covs, axis1=1, axis2=2).copy()


# --------------------------------------------------------------------------------------------- kernels
@njit(inline="always")
def _chol3(c, reg):
    """Closed-form Cholesky factor L (lower) of a symmetric 3x3 ``c``: (l00, l10, l20, l11, l21, l22).

    Each squared pivot is floored at ``reg``: for S = C + reg I with C positive semi-definite every
    pivot is >= reg exactly (pivots are Schur complements, >= lambda_min(S) >= reg), so the floor only
    absorbs rounding and keeps the factor finite for any finite symmetric input.
    """
    l00 = math.sqrt(max(c[0, 0], reg))
    l10 = c[1, 0] / l00
    l20 = c[2, 0] / l00
    l11 = math.sqrt(max(c[1, 1] - l10 * l10, reg))
    l21 = (c[2, 1] - l20 * l10) / l11
    l22 = math.sqrt(max(c[2, 2] - l20 * l20 - l21 * l21, reg))
    return l00, l10, l20, l11, l21, l22


@njit(inline="always")
def _component_logpdf(ux, uy, uq, mean, cov, log_pi, reg, out):
    """out[i] = log pi + log N(u_i | mean, cov), floored at LOGP_FLOOR (branch-free, vectorises)."""
    l00, l10, l20, l11, l21, l22 = _chol3(cov, reg)
    const = log_pi - (math.log(l00) + math.log(l11) + math.log(l22)) - 1.5 * LOG_2PI
    i00 = 1.0 / l00
    i11 = 1.0 / l11
    i22 = 1.0 / l22
    m0, m1, m2 = mean[0], mean[1], mean[2]
    for i in range(ux.shape[0]):
        # Forward substitution L z = u - mean; the Mahalanobis distance is |z|^2.
        z0 = (ux[i] - m0) * i00
        z1 = (uy[i] - m1 - l10 * z0) * i11
        z2 = (uq[i] - m2 - l20 * z0 - l21 * z1) * i22
        out[i] = max(const - 0.5 * (z0 * z0 + z1 * z1 + z2 * z2), LOGP_FLOOR)


@njit(inline="always")
def _logsumexp_rows(logp, active, mx, s, logmix):
    """logmix[i] = log sum_{l active} exp(logp[l, i]); leaves exp(logp - max) in the active rows
    and 1 / sum in ``s``.  Component-outer loops over particles, so every loop vectorises."""
    n = logp.shape[1]
    n_comp = logp.shape[0]
    mx[:] = LOGP_FLOOR
    for l in range(n_comp):
        if active[l]:
            row = logp[l]
            for i in range(n):
                mx[i] = max(mx[i], row[i])
    s[:] = 0.0
    for l in range(n_comp):
        if active[l]:
            row = logp[l]
            for i in range(n):
                e = fast_exp(row[i] - mx[i])  # argument <= 0: fast_exp's domain
                row[i] = e
                s[i] += e
    for i in range(n):
        # s >= 1: the maximal component contributes exp(0).
        logmix[i] = mx[i] + fast_log(s[i])
        s[i] = 1.0 / s[i]


@njit(inline="always")
def _estep(ux, uy, uq, w, means, covs, pis, reg, logp, active, mx, s, logmix):
    """Weighted mean log-likelihood of the mixture; leaves w_i r_il in ``logp[l, i]``."""
    n_comp = means.shape[0]
    for l in range(n_comp):
        _component_logpdf(ux, uy, uq, means[l], covs[l], math.log(pis[l]), reg, logp[l])
    _logsumexp_rows(logp, active, mx, s, logmix)
    ll = 0.0
    for i in range(ux.shape[0]):
        ll += w[i] * logmix[i]
        s[i] = w[i] * s[i]
    for l in range(n_comp):
        row = logp[l]
        for i in range(ux.shape[0]):
            row[i] *= s[i]
    return ll


@njit(inline="always")
def _mstep(ux, uy, uq, wr, means, covs, pis, reg, min_weight, dead):
    """Weighted M-step from ``wr[l, i] = w_i r_il``; components lighter than ``min_weight`` are only
    flagged in ``dead`` (their mean and covariance are left for ``_reseed``)."""
    n = ux.shape[0]
    total = 0.0
    for l in range(means.shape[0]):
        row = wr[l]
        sw = s0 = s1 = s2 = 0.0
        for i in range(n):
            r = row[i]
            sw += r
            s0 += r * ux[i]
            s1 += r * uy[i]
            s2 += r * uq[i]
        pis[l] = sw
        total += sw
        dead[l] = sw < min_weight
        if dead[l]:
            continue
        inv = 1.0 / sw
        m0, m1, m2 = s0 * inv, s1 * inv, s2 * inv
        c00 = c01 = c02 = c11 = c12 = c22 = 0.0
        for i in range(n):
            r = row[i]
            d0 = ux[i] - m0
            d1 = uy[i] - m1
            d2 = uq[i] - m2
            c00 += r * d0 * d0
            c01 += r * d0 * d1
            c02 += r * d0 * d2
            c11 += r * d1 * d1
            c12 += r * d1 * d2
            c22 += r * d2 * d2
        means[l, 0], means[l, 1], means[l, 2] = m0, m1, m2
        covs[l, 0, 0] = c00 * inv + reg
        covs[l, 1, 1] = c11 * inv + reg
        covs[l, 2, 2] = c22 * inv + reg
        covs[l, 0, 1] = covs[l, 1, 0] = c01 * inv
        covs[l, 0, 2] = covs[l, 2, 0] = c02 * inv
        covs[l, 1, 2] = covs[l, 2, 1] = c12 * inv
    for l in range(means.shape[0]):
        pis[l] /= total


@njit(inline="always")
def _reseed(ux, uy, uq, w, means, covs, pis, dead, pooled, reg, min_weight, logp, mx, s, logmix):
    """Re-seed the ``dead`` components (see the module docstring); returns whether any was.

    Rare path: plain loops with branches and libm are fine here.
    """
    n_comp = means.shape[0]
    n = ux.shape[0]
    n_dead = 0
    for l in range(n_comp):
        n_dead += dead[l]
    if n_dead == 0:
        return False
    live = np.empty(n_comp, dtype=np.bool_)
    for l in range(n_comp):
        live[l] = not dead[l]
        if live[l]:
            _component_logpdf(ux, uy, uq, means[l], covs[l], math.log(pis[l]), reg, logp[l])
    _logsumexp_rows(logp, live, mx, s, logmix)  # log density of the live part of the mixture
    log_seed = math.log(min_weight)
    taken = np.zeros(n, dtype=np.bool_)  # particles at an already placed seed
    for l in range(n_comp):
        if not dead[l]:
            continue
        j = -1
        j_any = 0
        best = best_any = -np.inf
        for i in range(n):
            if w[i] > 0.0:
                score = math.log(w[i]) - logmix[i]
                if score > best_any:
                    best_any = score
                    j_any = i
                if score > best and not taken[i]:
                    best = score
                    j = i
        if j < 0:  # every heavy particle sits at a seed already (e.g. all particles identical)
            j = j_any
        for i in range(n):
            if ux[i] == ux[j] and uy[i] == uy[j] and uq[i] == uq[j]:
                taken[i] = True
        means[l, 0], means[l, 1], means[l, 2] = ux[j], uy[j], uq[j]
        _copy33(pooled, covs[l])
        pis[l] = min_weight
        # Add the new component to the mixture density before placing the next one.
        row = logp[l]
        _component_logpdf(ux, uy, uq, means[l], covs[l], log_seed, reg, row)
        for i in range(n):
            a, b = logmix[i], row[i]
            hi, lo = max(a, b), min(a, b)
            logmix[i] = hi + math.log1p(math.exp(lo - hi))
    total = pis.sum()
    for l in range(n_comp):
        pis[l] /= total
    return True


@njit(inline="always")
def _copy33(src, dst):
    """dst[:, :] = src for 3x3 arrays (an explicit loop compiles ~3 s faster than slice assignment)."""
    for a in range(3):
        for b in range(3):
            dst[a, b] = src[a, b]


@njit(inline="always")
def _stable_argsort(v):
    """Indices that sort ``v`` ascending, equal values in index order (bottom-up merge sort).

    Hand-written because ``np.argsort`` adds ~1 s to the kernel's compile time; cold starts only.
    """
    n = v.shape[0]
    idx = np.arange(n)
    tmp = np.empty(n, dtype=np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            a, b, k = lo, mid, lo
            while a < mid and b < hi:
                if v[idx[b]] < v[idx[a]]:  # strict: ties take the left run first (stable)
                    tmp[k] = idx[b]
                    b += 1
                else:
                    tmp[k] = idx[a]
                    a += 1
                k += 1
            while a < mid:
                tmp[k] = idx[a]
                a += 1
                k += 1
            while b < hi:
                tmp[k] = idx[b]
                b += 1
                k += 1
        idx, tmp = tmp, idx
        width *= 2
    return idx


@njit(inline="always")
def _quantile_init(ux, uy, uq, w, pooled, means, covs, pis, reg):
    """Cold start: split by weighted midpoint quantiles along the dimension of largest variance.

    Sets each part's weight in ``pis`` (summing to 1) and, for parts with weight > 0, its weighted
    mean and covariance + reg; parts that are too light are re-seeded by the caller.
    """
    n_comp = means.shape[0]
    n = ux.shape[0]
    dim = 0
    for d in range(1, 3):
        if pooled[d, d] > pooled[dim, dim]:
            dim = d
    vals = ux if dim == 0 else (uy if dim == 1 else uq)
    order = _stable_argsort(vals)  # equal values keep particle order
    part = np.empty(n, dtype=np.int64)
    c = 0.0
    for jj in range(n):
        i = order[jj]
        c += w[i]
        k = int(math.floor(n_comp * (c - 0.5 * w[i])))
        part[i] = min(max(k, 0), n_comp - 1)
    wk = np.empty(n)
    mean = np.empty(3)
    cov = np.empty((3, 3))
    for k in range(n_comp):
        tot = 0.0
        for i in range(n):
            wk[i] = w[i] if part[i] == k else 0.0
            tot += wk[i]
        pis[k] = tot
        means[k, :] = 0.0
        covs[k, :, :] = 0.0
        if tot > 0.0:
            wk /= tot
            _weighted_moments(ux, uy, uq, wk, mean, cov)
            for d in range(3):
                means[k, d] = mean[d]
            _copy33(cov, covs[k])
        for d in range(3):
            covs[k, d, d] += reg
    total = pis.sum()
    for k in range(n_comp):
        pis[k] /= total


@njit
def _em_kernel(x, y, q, w, offsets, inv_scales, means, covs, pis, cold, n_iter, tol, reg, min_weight):
    """Weighted EM on plain arrays; ``means`` (L, 3), ``covs`` (L, 3, 3), ``pis`` (L,) are updated IN
    PLACE (the initial fit when ``cold`` is False, ignored otherwise).

    Args:
        x, y, q: (N,) particle coordinates; w: (N,) weights summing to 1 (N >= 1).
        offsets, inv_scales: (3,) normalisation u = (theta - offsets) * inv_scales.
        cold: deterministic quantile initialisation instead of the given fit.
        n_iter: maximum M-steps; tol: stop when the weighted mean log-likelihood gains less.
        reg: > 0 added to covariance diagonals; min_weight: re-seed threshold.
    Returns:
        (log_likelihood of the final parameters, number of M-steps run).
    """
    n = x.shape[0]
    n_comp = means.shape[0]
    ux = np.empty(n)
    uy = np.empty(n)
    uq = np.empty(n)
    o0, o1, o2 = offsets[0], offsets[1], offsets[2]
    s0, s1, s2 = inv_scales[0], inv_scales[1], inv_scales[2]
    for i in range(n):
        ux[i] = (x[i] - o0) * s0
        uy[i] = (y[i] - o1) * s1
        uq[i] = (q[i] - o2) * s2
    pmean = np.empty(3)
    pooled = np.empty((3, 3))
    _weighted_moments(ux, uy, uq, w, pmean, pooled)
    for d in range(3):
        pooled[d, d] += reg
    if cold:
        _quantile_init(ux, uy, uq, w, pooled, means, covs, pis, reg)
    logp = np.empty((n_comp, n))
    mx = np.empty(n)
    s = np.empty(n)
    logmix = np.empty(n)
    dead = pis < min_weight
    active = np.ones(n_comp, dtype=np.bool_)
    _reseed(ux, uy, uq, w, means, covs, pis, dead, pooled, reg, min_weight, logp, mx, s, logmix)
    ll = _estep(ux, uy, uq, w, means, covs, pis, reg, logp, active, mx, s, logmix)
    n_run = 0
    for _ in range(n_iter):
        _mstep(ux, uy, uq, logp, means, covs, pis, reg, min_weight, dead)
        reseeded = _reseed(ux, uy, uq, w, means, covs, pis, dead, pooled, reg, min_weight, logp, mx, s,
                           logmix)
        ll_new = _estep(ux, uy, uq, w, means, covs, pis, reg, logp, active, mx, s, logmix)
        n_run += 1
        gain = ll_new - ll
        ll = ll_new
        if not reseeded and gain < tol:
            break
    return ll, n_run


# ------------------------------------------------------------------------------------------ public API
def _vector3(name, v) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"{name} must be 3 finite numbers (x, y, q), got {v!r}")
    return a


def _real(name, v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None


def _integer(name, v, lowest) -> int:
    try:
        ok = not isinstance(v, bool) and int(v) == v and v >= lowest
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be an integer >= {lowest}, got {v!r}")
    return int(v)


def _order(means: np.ndarray, weights: np.ndarray) -> list[int]:
    """Output order of the components: weight descending, near-ties by mean x, then mean y.

    EM's component labels are arbitrary (any permutation is the same mixture) and can swap between
    steps, so a state vector built in EM's order would jump around for the agent ("label switching").
    Sorting by weight makes slot 0 always the heaviest mode; the coordinate tie-break makes equal
    weights (e.g. the symmetric fits of degenerate beliefs) still come out in a fixed order.
    """

    def cmp(a, b):
        dw = weights[a] - weights[b]
        if abs(dw) >= WEIGHT_TIE:
            return -1 if dw > 0 else 1
        for d in (0, 1):
            if means[a, d] != means[b, d]:
                return -1 if means[a, d] < means[b, d] else 1
        return 0

    return sorted(range(weights.shape[0]), key=cmp_to_key(cmp))


def fit_weighted_gmm(points_x, points_y, points_q, weights, n_components: int = 3, *,
                     scales=(1.0, 1.0, 1.0), offsets=(0.0, 0.0, 0.0), init: GMMFit | None = None,
                     n_iter: int = 5, tol: float = 1e-6, reg: float = 1e-6) -> GMMFit:
    """Weighted Gaussian-mixture fit (EM) of particles, in normalised coordinates (see module docstring).

    Args:
        points_x, points_y, points_q: (N,) float64 particle source positions (m) and release rates.
        weights: (N,) non-negative particle weights (normalised here if they do not sum to 1).
        n_components: L >= 1 mixture components.
        scales, offsets: (3,) normalisation u = (theta - offsets) / scales, e.g. scales
            (Lx, Ly, q_max - q_min) and offsets (x_min, y_min, q_min); scales > 0.
        init: the previous step's fit (same L, same scales / offsets) to warm-start EM from; None for
            the deterministic quantile cold start.
        n_iter: maximum EM iterations (M-steps), >= 0 (0 only evaluates / re-seeds the start).
        tol: stop early when the weighted mean log-likelihood improves by less than this.
        reg: > 0 added to every covariance diagonal (normalised units squared).

    Returns:
        ``GMMFit`` with (L, 3) means and (L, 3, 3) covariances in NORMALISED coordinates, (L,) weights
        summing to 1, ordered by weight (descending; ties by mean x, then mean y).

    Raises:
        ValueError: mismatched or non-finite inputs, negative or all-zero weights, bad options.
    """
    # Read-only views whatever the caller passes: _em_kernel is then compiled once, for the read-only
    # arrays a BeliefView hands out, not again for a caller's writable copies.
    x, y, q = (readonly_view(np.ascontiguousarray(a, dtype=np.float64)) for a in (points_x, points_y, points_q))
    w = np.ascontiguousarray(weights, dtype=np.float64)
    if not (x.ndim == y.ndim == q.ndim == w.ndim == 1) or not (x.shape == y.shape == q.shape == w.shape):
        raise ValueError(f"points_x, points_y, points_q and weights must be 1-D of one length, got shapes "
                         f"{x.shape}, {y.shape}, {q.shape}, {w.shape}")
    if x.shape[0] == 0:
        raise ValueError("need at least one particle")
    if not (np.isfinite(x).all() and np.isfinite(y).all() and np.isfinite(q).all()):
        raise ValueError("particle coordinates must be finite")
    if not np.isfinite(w).all() or w.min() < 0.0:
        raise ValueError("weights must be finite and non-negative")
    total = w.sum()
    if not total > 0.0:
        raise ValueError("weights sum to zero")
    # Always a fresh (writable) array, for the same reason: one type for w whatever the caller passes.
    w = w / total
    n_comp = _integer("n_components", n_components, 1)
    n_iter = _integer("n_iter", n_iter, 0)
    reg = _real("reg", reg)
    if not (math.isfinite(reg) and reg > 0.0):
        raise ValueError(f"reg must be a finite number > 0, got {reg!r}")
    tol = _real("tol", tol)
    if math.isnan(tol):
        raise ValueError("tol must be a number, got nan")
    sc = _vector3("scales", scales)
    if not (sc > 0.0).all():
        raise ValueError(f"scales must be > 0, got {scales!r}")
    off = _vector3("offsets", offsets)
    means = np.empty((n_comp, 3))
    covs = np.empty((n_comp, 3, 3))
    pis = np.empty(n_comp)
    if init is not None:
        im, ic, iw = (np.asarray(a, dtype=np.float64) for a in (init.means, init.covs, init.weights))
        if im.shape != (n_comp, 3) or ic.shape != (n_comp, 3, 3) or iw.shape != (n_comp,):
            raise ValueError(f"init has {iw.shape[0] if iw.ndim else '?'} components with shapes "
                             f"{im.shape}, {ic.shape}, {iw.shape}; expected n_components={n_comp}")
        if not (np.isfinite(im).all() and np.isfinite(ic).all() and np.isfinite(iw).all()) or iw.min() < 0 \
                or not iw.sum() > 0:
            raise ValueError("init must have finite means/covs and non-negative weights with a positive sum")
        means[:], covs[:], pis[:] = im, ic, iw / iw.sum()
    min_weight = min(MIN_WEIGHT, 0.5 / n_comp)
    ll, n_run = _em_kernel(x, y, q, w, off, 1.0 / sc, means, covs, pis, init is None, n_iter, tol, reg,
                           min_weight)
    idx = _order(means, pis)
    return GMMFit(means=readonly_view(means[idx]), covs=readonly_view(covs[idx]), weights=readonly_view(pis[idx]),
                  log_likelihood=float(ll), n_iter=int(n_run))


#: Number of state-vector entries per component: mean (3), variance diagonal (3), weight (1).
STATE_PER_COMPONENT = 7


def gmm_state_vector(fit: GMMFit) -> np.ndarray:
    """The fit as the DRL state's belief block: (L * 7,) float64, component by component in fit order.

    Layout, for component l = 0..L-1 (heaviest first), at offset 7 l:
        [mu_x, mu_y, mu_q, var_x, var_y, var_q, pi]
    i.e. the mean (3), the covariance diagonal (3) and the mixing weight, all in the fit's normalised
    coordinates (off-diagonal covariances are not part of the state, paper Eq. 15).
    """
    return np.concatenate([fit.means, fit.variances, fit.weights[:, None]], axis=1).ravel()


__all__ = ["GMMFit", "fit_weighted_gmm", "gmm_state_vector", "MIN_WEIGHT", "STATE_PER_COMPONENT"]
