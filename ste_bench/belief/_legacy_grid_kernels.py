"""The Numba kernels behind ``ste_bench.belief.legacy_grid`` (structure of arrays; private): the public
code's Infotaxis / Entrotaxis scores on the legacy reading values (``reading_grid = "legacy"``, the public
code's 20 values around the current reading).

Callers go through ``belief.legacy_grid.legacy_scores``, which validates its inputs and hands the
kernels contiguous read-only float64 arrays; the rule is stated in that module's docstring.

* ``legacy_infotaxis_kernel`` / ``legacy_entrotaxis_kernel``: the two scores with the suite's likelihood;
* ``legacy_infotaxis_public_kernel`` / ``legacy_entrotaxis_public_kernel``: the same with the public
  code's own likelihood (``_legacy_scores``, one body for the four).

Cached, and every kernel calls only ``inline="always"`` functions, no closures: the rule of
``belief._information_kernels`` (its docstring says why: a cached kernel that calls a non-inline
compiled function runs different machine code when loaded from the cache than when freshly compiled).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..sim._fastmath import fast_exp, fast_log
from ..sim.sensor import C_MAX, HALF_LOG_2PI, RESIDUAL_CLAMP

# The legacy scores (``reading_grid = "legacy"``: the public code's rule; ``belief.legacy_grid`` states
# it).  One body; ``infotaxis`` (the score) and ``public`` (the likelihood) are
# literals at each call site (the four kernels below), so the branches on them fold away at compile
# time, as for ``_information_kernels._scores``.  Per candidate k and value z_j (j = 0..J-1):
#
#     g_ij = the likelihood of reading z_j at candidate k under particle i, in linear space:
#            suite:  N(z_j; C_ik, sigma_T(C_ik)^2) = exp(lg_ij),
#                    lg_ij = -(z_j - C_ik)^2 / (2 s2_i) - log(s2_i) / 2 - log(2 pi) / 2,
#                    s2_i = sigma_env^2 + beta^2 C_ik^2 (the filter's Eq. 3, ``sim.sensor._loglik``);
#            public: max(exp(lg_ij), 1e-200),
#                    lg_ij = -(z_j - C_ik)^2 / (2 s2_ij) - log(s2_ij) - log(2 pi) / 2,
#                    s2_ij = sigma_env^2 + beta^2 ((C_ik + z_j) / 2)^2 (gym_ste_v2's particle
#                    filter: sigma SQUARED in the normaliser, so log(s2), not log(s2) / 2);
#     u_ij = w_i g_ij,  S_j = sum_i u_ij.
#     Infotaxis:  score_k = sum_j S_j (H(w) - H(w'_j)),  w'_ij = u_ij / S_j, in bits.  With
#                 S_j H(w'_j) = S_j log S_j - sum_i u_ij log u_ij and log u_ij = log w_i + lg_ij, the
#                 term is S_j (H(w) - log S_j) + sum_i u_ij (log w_i + lg_ij): no log per (i, j),
#                 the density's own log instead (exactly the log of the g_ij used, up to fast_exp's
#                 4e-16; at the public floor lg_ij is raised to log(1e-200) with g_ij).
#     Entrotaxis: p_j = S_j / sum_j' S_j',  score_k = -sum_j p_j log2 p_j.
#
# Underflow (literal, as the public code): a g_ij below fast_exp's flush (e^-708 = 3.3e-308) is 0 (the
# public floor 1e-200 keeps every g_ij > 0).  A value whose S_j is 0 contributes 0 to the Infotaxis
# score (the public code turns that NaN into 0); an Entrotaxis candidate whose every S_j is 0 scores 0
# (the public code's 0 / 0 would score NaN and be skipped by nanargmax).  0 log 0 is never formed: a
# particle with w_i = 0 has u_ij = 0 and a finite log w_i stand-in (0), and log S_j / log p_j are taken
# only where they are > 0 (libm ``math.log``: S_j may be subnormal).  C is clamped at
# ``sim.sensor.C_MAX`` (the public likelihood's mean (C + z) / 2 too) and |z_j - C| at
# ``RESIDUAL_CLAMP``, as in the filter's likelihood, so every lg_ij is finite for any finite input.
#
# Layout as in the exact kernel (docs/design.md, section 8, lesson 1): values outer, particles inner,
# every inner loop a contiguous, branch-free run over particles; nothing per (i, j) is stored.
_PUBLIC_FLOOR = 1e-200
_LOG_PUBLIC_FLOOR = math.log(_PUBLIC_FLOOR)
_INV_LN2 = 1.0 / math.log(2.0)


@njit(inline="always")
def _legacy_scores(conc, w, sigma_env, beta, points, out, infotaxis, public):
    """The legacy score of each candidate k (row of ``conc``, (K, N)) into out[k], bits (see above).
    ``w`` (N,) normalised weights, ``points`` (J,) the values z_j."""
    n = conc.shape[1]
    n_pts = points.shape[0]
    sigma_env2 = sigma_env * sigma_env
    beta2 = beta * beta
    cs = np.empty(n)
    base = np.empty(n)
    inv_s2 = np.empty(n)
    lw = np.empty(n)
    ssum = np.empty(n_pts)
    h0 = 0.0
    for i in range(n):
        wi = w[i]
        if wi > 0.0:
            li = math.log(wi)
            lw[i] = li
            h0 -= wi * li
        else:
            lw[i] = 0.0  # u_ij = 0 for this particle, so any finite stand-in gives a 0 term
    for kk in range(conc.shape[0]):
        ck = conc[kk]
        for i in range(n):
            c = min(ck[i], C_MAX)
            cs[i] = c
            if not public:
                s2 = sigma_env2 + beta2 * c * c
                inv_s2[i] = 1.0 / s2
                base[i] = -0.5 * fast_log(s2) - HALF_LOG_2PI
        score = 0.0
        for j in range(n_pts):
            zj = points[j]
            s = 0.0
            t = 0.0
            for i in range(n):
                ci = cs[i]
                d = min(max(zj - ci, -RESIDUAL_CLAMP), RESIDUAL_CLAMP)
                if public:
                    m = min(max(0.5 * (ci + zj), -C_MAX), C_MAX)
                    s2 = sigma_env2 + beta2 * m * m
                    lg = -0.5 * d * d / s2 - fast_log(s2) - HALF_LOG_2PI
                    g = max(fast_exp(lg), _PUBLIC_FLOOR)
                    lg = max(lg, _LOG_PUBLIC_FLOOR)
                else:
                    lg = base[i] - 0.5 * d * d * inv_s2[i]
                    g = fast_exp(lg)
                u = w[i] * g
                s += u
                if infotaxis:
                    t += u * (lw[i] + lg)
            ssum[j] = s
            if infotaxis and s > 0.0:
                score += s * (h0 - math.log(s)) + t
        if infotaxis:
            out[kk] = score * _INV_LN2
        else:
            total = 0.0
            for j in range(n_pts):
                total += ssum[j]
            h = 0.0
            if total > 0.0:
                for j in range(n_pts):
                    p = ssum[j] / total
                    if p > 0.0:
                        h -= p * math.log(p)
            out[kk] = h * _INV_LN2


@njit
def legacy_infotaxis_kernel(conc, w, sigma_env, beta, points, out):
    """The public code's Infotaxis score, the suite's likelihood (Eq. 3).  See ``_legacy_scores``."""
    _legacy_scores(conc, w, sigma_env, beta, points, out, True, False)


@njit
def legacy_infotaxis_public_kernel(conc, w, sigma_env, beta, points, out):
    """The public code's Infotaxis score, its own likelihood (gym_ste_v2).  See ``_legacy_scores``."""
    _legacy_scores(conc, w, sigma_env, beta, points, out, True, True)


@njit
def legacy_entrotaxis_kernel(conc, w, sigma_env, beta, points, out):
    """The public code's Entrotaxis score, the suite's likelihood (Eq. 3).  See ``_legacy_scores``."""
    _legacy_scores(conc, w, sigma_env, beta, points, out, False, False)


@njit
def legacy_entrotaxis_public_kernel(conc, w, sigma_env, beta, points, out):
    """The public code's Entrotaxis score, its own likelihood (gym_ste_v2).  See ``_legacy_scores``."""
    _legacy_scores(conc, w, sigma_env, beta, points, out, False, True)


__all__ = ["legacy_entrotaxis_kernel", "legacy_entrotaxis_public_kernel", "legacy_infotaxis_kernel",
           "legacy_infotaxis_public_kernel"]
