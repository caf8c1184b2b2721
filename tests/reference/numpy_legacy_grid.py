"""Plain-NumPy twin of the legacy rule (``reading_grid="legacy"``: the lab's public Infotaxis / Entrotaxis
code; ``ste_bench.belief.legacy_grid``).  Written from the rule, literally and
with loops (over candidates and values; NumPy only across particles), sharing nothing with the kernel:
no log-domain shortcut, the posterior w'_j formed and its entropy taken as written.

* ``legacy_points_np``: the 20 values, in the public code's loop and order of operations;
* ``likelihood_np``: g_i(z_j) for every particle, "suite" (N(z; C, sigma_T(C)^2), Eq. 3) or "public"
  (gym_ste_v2's 1 / (sqrt(2 pi) sigma^2) exp(-(z - C)^2 / (2 sigma^2)), sigma = sigma_T((C + z) / 2),
  floored at 1e-200);
* ``legacy_infotaxis_np`` / ``legacy_entrotaxis_np``: the two scores from concentrations, bits;
* ``legacy_scores_np``: either score from a belief and candidates;
* ``legacy_decision_np``: one decision, the public code's nanargmax (exact ties to its first candidate,
  headings from -pi) over the candidates inside the closed area.
"""

from __future__ import annotations

import math

import numpy as np

from tests.reference.numpy_information import concentrations_np


def legacy_points_np(z, sensor):
    h = math.sqrt((z * sensor.beta) * (z * sensor.beta) + sensor.sigma_env * sensor.sigma_env)
    top = z + 3 * h
    bottom = z - 3 * h
    if bottom < 0:
        bottom = 0.0
    return np.array([bottom + k * (top - bottom) / 19 for k in range(20)])


def likelihood_np(zj, conc, sensor, likelihood="suite"):
    """(N,) likelihood of the value zj under each particle's predicted concentration ``conc`` (N,)."""
    c = np.asarray(conc, dtype=np.float64)
    if likelihood == "suite":
        sig = np.sqrt(sensor.sigma_env**2 + (sensor.beta * c) ** 2)
        return np.exp(-((zj - c) ** 2) / (2 * sig**2)) / (math.sqrt(2 * math.pi) * sig)
    if likelihood == "public":
        sig = np.sqrt((((c + zj) / 2) * sensor.beta) ** 2 + sensor.sigma_env**2)
        g = 1 / (math.sqrt(2 * math.pi) * sig**2) * np.exp(-(((zj - c) / sig) ** 2) / 2)
        g[np.isnan(g)] = 1e-200
        return np.maximum(g, 1e-200)
    raise ValueError(likelihood)


def _entropy_bits(v):
    v = v[v > 0]
    return float(-(v * np.log2(v)).sum())


def legacy_infotaxis_np(conc, w, sensor, points, likelihood="suite"):
    """(K,) sum_j S_j (H(w) - H(w'_j)), bits, from (K, N) concentrations."""
    conc = np.atleast_2d(np.asarray(conc, dtype=np.float64))
    w = np.asarray(w, dtype=np.float64)
    h_prior = _entropy_bits(w)
    out = np.zeros(conc.shape[0])
    for k in range(conc.shape[0]):
        for zj in points:
            u = w * likelihood_np(zj, conc[k], sensor, likelihood)
            s = u.sum()
            if s > 0:
                out[k] += s * (h_prior - _entropy_bits(u / s))
    return out


def legacy_entrotaxis_np(conc, w, sensor, points, likelihood="suite"):
    """(K,) entropy of p_j = S_j / sum S, bits, from (K, N) concentrations (0 when every S_j is 0)."""
    conc = np.atleast_2d(np.asarray(conc, dtype=np.float64))
    w = np.asarray(w, dtype=np.float64)
    out = np.zeros(conc.shape[0])
    for k in range(conc.shape[0]):
        s = np.array([(w * likelihood_np(zj, conc[k], sensor, likelihood)).sum() for zj in points])
        if s.sum() > 0:
            out[k] = _entropy_bits(s / s.sum())
    return out


def legacy_scores_np(x, y, q, w, candidates, plume, sensor, points, score, likelihood="suite"):
    conc = concentrations_np(x, y, q, candidates, plume)
    fn = legacy_infotaxis_np if score in ("infotaxis", "mi") else legacy_entrotaxis_np
    return fn(conc, w, sensor, points, likelihood)


def legacy_decision_np(task, obs, score, n_headings=4, heading_offset=0.0, likelihood="suite"):
    """One Infotaxis (score "infotaxis" / "mi") or Entrotaxis ("entrotaxis" / "hz") decision of the legacy
    rule.  Returns the chosen heading, radians."""
    h = heading_offset + 2 * math.pi * np.arange(n_headings) / n_headings
    cand = np.asarray(obs.position) + task.step_length * np.c_[np.cos(h), np.sin(h)]
    x0, x1, y0, y1 = task.area
    inside = (cand[:, 0] >= x0) & (cand[:, 0] <= x1) & (cand[:, 1] >= y0) & (cand[:, 1] <= y1)
    b = obs.belief
    points = legacy_points_np(float(obs.reading), task.sensor)
    s = np.full(n_headings, np.nan)
    s[inside] = legacy_scores_np(b.x, b.y, b.q, b.weights, cand[inside], task.plume, task.sensor, points,
                                 score, likelihood)
    # The public code's candidate order: headings -pi + 2 pi a / n, i.e. ours sorted on [-pi, pi).
    order = np.argsort([(a + math.pi) % (2 * math.pi) - math.pi for a in h], kind="stable")
    return float(h[order][np.nanargmax(s[order])])
