"""The legacy reading grid (``reading_grid="legacy"``; an explanatory option, not the default): the lab's
public Infotaxis / Entrotaxis code's future-reading values and scores, on this suite's belief, plume and
sensor model.

The public code is Park's IROS_RDDPG-STE (``infotaxis/<n>dir/infotaxis.py``,
``entrotaxis/<n>dir/entrotaxis.py``) with the particle likelihood of gym_ste_v2's
``envs/common/particle_filter.py``, all read for this option and implemented literally.  Notation as
in ``belief.information``: particles theta_i with normalised weights w_i, C_ik = C(p_k | theta_i) the
mean concentration of Eq. 1 at candidate p_k, sigma_T(C)^2 = sigma_env^2 + beta^2 C^2 (Eq. 2).

Legacy reading values (``LegacyGrid``, ``make_legacy_grid``)
    NOT a grid of cells (``belief.reading_grid``) but 20 values at which a likelihood is evaluated.
    The public code's rule, on this sensor model (sigma_env, beta; the public code's env_sig and
    sensor_sig_m):

    * s = sqrt((z beta)^2 + sigma_env^2), z the agent's CURRENT reading (the public code's
      ``measure``, the observation's latest gas reading): this sensor model's sigma_T evaluated at
      z (Eq. 2; ``SensorModel.sigma_total(z)``), for a negative z too (z enters squared).  The public
      code replaces s = 0 by 1e-10; here s >= sigma_env >= ``sim.sensor.MIN_SIGMA_ENV`` > 0, so that
      never applies.
    * lo = max(0, z - 3 s), hi = z + 3 s, z_j = lo + (j (hi - lo)) / 19, j = 0..19, in the public
      code's order of operations (so the values are its values bit for bit): the LOWER END is raised
      to 0 and the values are then evenly spaced from it to hi; no value is clipped on its own, so
      they are distinct and increasing whenever hi > 0.  When hi <= 0 (a reading far below 0,
      possible only with beta < 1/3) the public rule runs from 0 DOWN to hi, and so does this one:
      the values are then decreasing and <= 0.  One set of values per decision, shared by every
      candidate and particle.
    ``LegacyGrid`` checks only that the values are finite (any count >= 1, so that tests can score
    a hand-computable case on 2 or 3 values); ``make_legacy_grid`` makes the public 20.

Legacy scores (``legacy_scores``, ``legacy_candidate_scores``)
    They are neither H(Z) nor the MI of ``belief.information``, so they have their own functions and
    units (bits: the public code takes log2 in both).  Per decision, with z the current reading:
        z_j, j = 0..19: the values above;
        g_ikj: the likelihood of reading z_j at candidate k under particle i, by
            ``legacy_likelihood``:
            "suite" (default): N(z_j; C_ik, sigma_T(C_ik)^2), the density the particle filter
                weighs with (Eq. 3);
            "public": the public particle filter's own, 1 / (sqrt(2 pi) sigma^2) exp(-(z_j - C_ik)^2
                / (2 sigma^2)) with sigma = sigma_T((C_ik + z_j) / 2) = sqrt((beta (C_ik + z_j) / 2)^2
                + sigma_env^2) (sigma SQUARED in the normaliser, as that code writes it, so it is not
                a normalised density), floored at 1e-200 (as is a NaN there);
        u_ikj = w_i g_ikj,   S_kj = sum_i u_ikj        (never normalised: not over j, not per particle)
        Infotaxis:  score_k = sum_j S_kj (H(w) - H(w'_kj)),  w'_kj = u_kj / S_kj,
                    H(v) = -sum_i v_i log2 v_i (0 log 0 = 0); a value with S_kj = 0 contributes 0
                    (the public code turns that term's NaN into 0);
        Entrotaxis: p_kj = S_kj / sum_j' S_kj',  score_k = -sum_j p_kj log2 p_kj  (0 when every
                    S_kj = 0, where the public code's 0 / 0 would give NaN).
    Infotaxis' score is the expected entropy reduction weighted by the un-normalised S_kj, so it
    scales with the likelihood's size: a candidate whose predictions lie far from every z_j (e.g. a
    step into the plume from a low reading) has tiny S_kj and scores near 0, whatever it would
    teach.  The planners take the public code's np.nanargmax (``baselines.legacy_rule``).
    Numerics (``_legacy_grid_kernels``, ``_legacy_scores``): the densities in linear space, as the
    public code, with the filter's clamps on C and |z - C| (never binding on a physical input);
    H(w'_kj) through log u = log w + log g, so no 0 log 0 and no log per (particle, value).  The NumPy
    twin ``tests/reference/numpy_legacy_grid.py`` evaluates the rule literally, with loops; the tests
    compare them, and both on a hand-computed 3-particle case.  No "table" method, no n_cells /
    k_sigma / spacing.

Layout: this module is the option's public API (validation, shapes, units) on the input checks and
concentrations of ``belief.information``; its Numba kernels are in ``belief._legacy_grid_kernels``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim.plume import PlumeParams
from ..sim.sensor import SensorModel
from ._legacy_grid_kernels import (
    legacy_entrotaxis_kernel,
    legacy_entrotaxis_public_kernel,
    legacy_infotaxis_kernel,
    legacy_infotaxis_public_kernel,
)
from .information import _as_arrays, _score_buffers, predicted_concentrations

#: The legacy rule's point count and half-width (in sigma_T(z) units) around the current reading.
LEGACY_N_POINTS = 20
LEGACY_HALF_WIDTH = 3.0
#: The legacy scores' likelihoods ("Legacy scores"): the suite's filter likelihood or the public code's.
LEGACY_LIKELIHOODS = ("suite", "public")
DEFAULT_LEGACY_LIKELIHOOD = "suite"
#: The legacy scores: the public code's Infotaxis and Entrotaxis.
LEGACY_SCORES = ("infotaxis", "entrotaxis")
_LEGACY_KERNELS = {("infotaxis", "suite"): legacy_infotaxis_kernel,
                   ("infotaxis", "public"): legacy_infotaxis_public_kernel,
                   ("entrotaxis", "suite"): legacy_entrotaxis_kernel,
                   ("entrotaxis", "public"): legacy_entrotaxis_public_kernel}


def check_legacy_likelihood(legacy_likelihood: str) -> str:
    """``legacy_likelihood`` itself when it is one of ``LEGACY_LIKELIHOODS``; else a one-line ValueError."""
    if legacy_likelihood not in LEGACY_LIKELIHOODS:
        raise ValueError(f"legacy_likelihood={legacy_likelihood!r} must be one of "
                         + ", ".join(repr(v) for v in LEGACY_LIKELIHOODS))
    return legacy_likelihood


@dataclass(frozen=True, eq=False)
class LegacyGrid:
    """The legacy rule's future-reading values (module docstring: "Legacy reading values").

    Attributes:
        points: (J,) read-only finite values z_j, concentration units (J = 20 from
            ``make_legacy_grid``).
        reading: the current reading z they are centred on.
        sigma: s = sigma_T(z), the half-width's unit.
    """

    points: np.ndarray
    reading: float
    sigma: float

    def __post_init__(self) -> None:
        p = np.ascontiguousarray(self.points, dtype=np.float64)
        if p.ndim != 1 or p.shape[0] < 1 or not np.all(np.isfinite(p)):
            raise ValueError(f"legacy reading values must be a 1-D array of finite values, got shape {p.shape}")
        p.flags.writeable = False
        object.__setattr__(self, "points", p)

    @property
    def n_points(self) -> int:
        return self.points.shape[0]


def make_legacy_grid(reading: float, sensor: SensorModel) -> LegacyGrid:
    """The public code's 20 values around the current reading: z_j = lo + (j (hi - lo)) / 19 with
    lo = max(0, z - 3 s), hi = z + 3 s, s = sigma_T(z) = sqrt((z beta)^2 + sigma_env^2) (module
    docstring: "Legacy reading values").

    Args:
        reading: the agent's current (latest) reading z, concentration units, finite.
        sensor: the sensor model the filter assumes (sigma_env, beta).

    Raises:
        ValueError: ``reading`` is not finite, or so large (|z beta| ~ 1e154) that the values are not.
    """
    z = float(reading)
    if not math.isfinite(z):
        raise ValueError(f"reading={reading!r} must be finite to centre the legacy reading values")
    zb = z * sensor.beta
    s = math.sqrt(zb * zb + sensor.sigma_env * sensor.sigma_env)
    lo = max(0.0, z - LEGACY_HALF_WIDTH * s)
    hi = z + LEGACY_HALF_WIDTH * s
    with np.errstate(over="ignore", invalid="ignore"):
        points = lo + (np.arange(LEGACY_N_POINTS, dtype=np.float64) * (hi - lo)) / (LEGACY_N_POINTS - 1)
    if not (math.isfinite(hi) and np.all(np.isfinite(points))):
        raise ValueError(f"reading={reading!r} is too large for finite legacy reading values")
    return LegacyGrid(points, z, s)


def legacy_candidate_scores(
    belief_or_arrays,
    candidates,
    plume: PlumeParams,
    sensor: SensorModel,
    reading: float,
    score: str,
    likelihood: str = DEFAULT_LEGACY_LIKELIHOOD,
    grid: LegacyGrid | None = None,
) -> tuple[np.ndarray, LegacyGrid]:
    """The public code's Infotaxis or Entrotaxis score of every candidate (module docstring, "Legacy
    scores"), bits.

    Args:
        belief_or_arrays: a BeliefView or an (x, y, q, weights) tuple of (N,) arrays (weights
            normalised).
        candidates: (K, 2) candidate sensing positions, m.
        plume, sensor: the models the filter assumes.
        reading: the current reading z the values are centred on (ignored when ``grid`` is given).
        score: "infotaxis" or "entrotaxis".
        likelihood: "suite" (default: the filter's Eq. 3) or "public" (the public code's).
        grid: the decision's values; None makes them with ``make_legacy_grid(reading, sensor)``.

    Returns:
        (scores (K,), grid).
    """
    arrays = _as_arrays(belief_or_arrays)
    conc = predicted_concentrations(arrays, candidates, plume)
    if grid is None:
        grid = make_legacy_grid(reading, sensor)
    return legacy_scores(conc, arrays[3], sensor, grid, score, likelihood), grid


def legacy_scores(conc, weights, sensor: SensorModel, grid: LegacyGrid, score: str,
                  likelihood: str = DEFAULT_LEGACY_LIKELIHOOD) -> np.ndarray:
    """The public code's Infotaxis or Entrotaxis score on the legacy values (module docstring, "Legacy
    scores"), from precomputed concentrations.

    Args:
        conc: (K, N) predicted concentrations C_ik.
        weights: (N,) normalised weights.
        sensor: the sensor model (sigma_env, beta).
        grid: the decision's ``LegacyGrid`` (``make_legacy_grid(z, sensor)``).
        score: "infotaxis" (sum_j S_j (H(w) - H(w'_j))) or "entrotaxis" (the entropy of S_j / sum S).
        likelihood: "suite" (default) or "public".

    Returns:
        (K,) scores, bits.
    """
    if not isinstance(grid, LegacyGrid):
        raise TypeError(f"grid must be a LegacyGrid (see make_legacy_grid), got {type(grid).__name__}")
    if score not in LEGACY_SCORES:
        raise ValueError(f"score={score!r} must be one of " + ", ".join(repr(v) for v in LEGACY_SCORES))
    check_legacy_likelihood(likelihood)
    conc, w, out, _ = _score_buffers(conc, weights)
    _LEGACY_KERNELS[score, likelihood](conc, w, sensor.sigma_env, sensor.beta, grid.points, out)
    return out


__all__ = ["DEFAULT_LEGACY_LIKELIHOOD", "LEGACY_HALF_WIDTH", "LEGACY_LIKELIHOODS", "LEGACY_N_POINTS", "LEGACY_SCORES",
           "LegacyGrid", "check_legacy_likelihood", "legacy_candidate_scores", "legacy_scores", "make_legacy_grid"]
