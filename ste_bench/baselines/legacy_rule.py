"""The legacy rule of the greedy planners (``reading_grid = "legacy"``; an explanatory option, not the
default): the lab's public Infotaxis / Entrotaxis code's score and choice, in place of steps 3 and 4 of
the greedy candidate rule (``baselines.greedy``), which is otherwise unchanged.

    3. The score of a feasible candidate is the public code's, on its 20 values around the current
       reading (``belief.legacy_grid``: the values, the two scores and their likelihoods), bits
       (``public_scores``).
    4. The choice is the public code's ``np.nanargmax``: the largest score, exact ties to the first
       candidate in that code's order, headings -pi + 2 pi a / n, a = 0..n-1 (``public_argmax``: the
       tied heading smallest when wrapped into [-pi, pi); with the default 4 headings that is west,
       south, east, north).  No tolerance and no rng: the legacy Infotaxis score scales with the
       likelihood's size, so an absolute tolerance would turn small but distinct scores into ties.
       Step 2 stays the suite's: a candidate landing ON the area's edge is feasible here
       (``Task.contains``, the closed area), while the public code scores it NaN (it keeps 0 < x < 60,
       0 < y < 60, open); only a move landing exactly on the edge differs.  And when every move
       leaves, the heading to the area's centre, as in the greedy rule (the public nanargmax would
       raise).

Options (``greedy.InformationPlannerConfig``, checked by ``check_legacy_options``): ``legacy_likelihood``
picks the likelihood of the scores ("suite", default, or "public") and needs ``reading_grid = "legacy"``;
the legacy values have no cells and the legacy choice no tolerance, so ``LEGACY_FIXED`` must stay at
their defaults with it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..belief.legacy_grid import DEFAULT_LEGACY_LIKELIHOOD, check_legacy_likelihood, legacy_candidate_scores
from ..planner import Observation, Task

#: The greedy rule's options that must keep their defaults under the legacy rule.
LEGACY_FIXED = ("n_cells", "k_sigma", "spacing", "method", "tie_tol")


def check_legacy_options(cfg) -> None:
    """The legacy options of a greedy config (module docstring, "Options"): a one-line ValueError when
    ``legacy_likelihood`` is unknown, set without the legacy rule, or a ``LEGACY_FIXED`` option is changed
    with it.  ``cfg``: an ``InformationPlannerConfig`` (a dataclass; its field defaults are the defaults)."""
    check_legacy_likelihood(cfg.legacy_likelihood)
    if cfg.reading_grid == "legacy":
        defaults = {f.name: f.default for f in dataclasses.fields(cfg)}
        changed = [f"{k}={getattr(cfg, k)!r}" for k in LEGACY_FIXED if getattr(cfg, k) != defaults[k]]
        if changed:
            raise ValueError(f"{', '.join(changed)} cannot be combined with reading_grid='legacy' "
                             "(its 20 fixed values have no cells and only the exact scores, and its "
                             "choice is the public code's nanargmax, no tolerance)")
    elif cfg.legacy_likelihood != DEFAULT_LEGACY_LIKELIHOOD:
        raise ValueError(f"legacy_likelihood={cfg.legacy_likelihood!r} needs reading_grid='legacy' "
                         f"(got reading_grid={cfg.reading_grid!r})")


def public_scores(obs: Observation, candidates: np.ndarray, task: Task, score: str, likelihood: str) -> np.ndarray:
    """(K,) the public code's ``score`` ("infotaxis" or "entrotaxis") of the (K, 2) feasible candidates,
    bits, on the observation's belief and current reading (step 3; ``legacy_candidate_scores``)."""
    return legacy_candidate_scores(obs.belief, candidates, task.plume, task.sensor, obs.reading, score,
                                   likelihood)[0]


def public_argmax(headings: np.ndarray, scores: np.ndarray) -> int:
    """The public code's ``np.nanargmax`` on this suite's candidates (step 4): the index of the largest
    finite score, exact ties to the heading smallest when wrapped into [-pi, pi) (the public code's
    candidate order, -pi + 2 pi a / n).  ``scores`` must have a finite entry."""
    finite = np.isfinite(scores)
    best = np.flatnonzero(finite & (scores == scores[finite].max()))
    if best.size == 1:
        return int(best[0])
    wrapped = np.mod(headings[best] + math.pi, 2.0 * math.pi) - math.pi
    return int(best[np.argmin(wrapped)])


__all__ = ["LEGACY_FIXED", "check_legacy_options", "public_argmax", "public_scores"]
