"""The one-step greedy candidate rule shared by Infotaxis, Entrotaxis, space-aware infotaxis and DCEE,
and its config.

This is the one statement of the rule; ``infotaxis.py``, ``entrotaxis.py``, ``space_aware_infotaxis.py``
and ``dcee.py`` only say how they score a candidate.  Per decision:

    1. Candidates p_k = position + step_length (cos h_k, sin h_k), h_k = heading_offset + 2 pi k / n,
       k = 0..n-1, with n = ``n_headings`` (default 4, i.e. 0, 90, 180 and 270 deg for
       heading_offset = 0: the four action candidates of the CIG-RL paper's real-world test, Sec. VI;
       8, 16 ... allowed) (``candidate_headings``, ``feasible_candidates``).
    2. Candidates whose move leaves the search area are excluded.  If every candidate leaves (only
       possible when a step is longer than the area), the heading toward the area's centre is returned
       (``heading_to_centre``); the runner then ends the episode with its "out_of_area" reason, as for
       any planner.
    3. (the subclass) One reading grid for the decision, built from the feasible candidates'
       predictions (``belief.reading_grid.make_grid``), and one score per feasible candidate on it
       (``GreedyCandidatePlanner.candidate_scores``): I(p_k) for Infotaxis, H(Z_k) for Entrotaxis, and
       minus the expected cost after the next reading for space-aware infotaxis and DCEE.
    4. Ties: every feasible candidate within ``tie_tol`` (absolute, nats) of the best score is a winner,
       and the planner rng (handed to ``reset``) picks one uniformly (``pick_best``).  A fixed
       lowest-index rule would bias the search toward heading_offset in symmetric beliefs (e.g. the
       flat prior at the first step); the rng keeps runs reproducible per seed.

With ``reading_grid = "legacy"`` steps 3 and 4 are the lab's public code's instead (``legacy_rule``).

The rule lives beside the baselines that use it, not in the core: nothing in ``ste_bench`` outside
``baselines/`` needs it.  Why these defaults: docs/conventions.md, section 7.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..belief.information import (
    DEFAULT_K_SIGMA,
    DEFAULT_METHOD,
    DEFAULT_N_CELLS,
    DEFAULT_READING_GRID,
    DEFAULT_SPACING,
)
from ..belief.legacy_grid import DEFAULT_LEGACY_LIKELIHOOD
from ..belief.reading_grid import check_reading_grid
from ..config_records import recorded_field
from ..planner import Observation, Planner, Task
from .legacy_rule import check_legacy_options, public_argmax

#: Scores within this many nats of the best tie (rule step 4).
DEFAULT_TIE_TOL = 1e-12


@dataclass(frozen=True)
class InformationPlannerConfig:
    """Options of the greedy candidate rule (module docstring), shared by Infotaxis and Entrotaxis.

    Attributes:
        n_headings: number of evenly spaced candidate headings (default 4; rule step 1).
        heading_offset: heading of candidate 0, radians (0 = +x); candidate k is offset + 2 pi k / n.
        n_cells: reading cells of the decision's grid, open end cells included (``make_grid``).
        k_sigma: grid range beyond the extreme predictions, in sigma_T units.
        spacing: grid edge spacing, "asinh" (default, uniform in the variance-stabilised reading) or
            "uniform".
        tie_tol: scores within this many nats of the best count as tied (broken with the planner rng).
        method: "exact" (default) or "table" (tabulated cell probabilities, ~7x faster, scores within
            ~1e-4 relative; ``belief.information.cell_scores``).
        reading_grid: "predictive" (default: the grid above, over the whole predictive range) or
            "legacy" (the lab's public code's scores and nanargmax: ``legacy_rule``, which also checks
            the options it fixes).  Recorded in ``config()`` only when not "predictive"
            (``omit_at_default``).
        legacy_likelihood: the likelihood of the legacy scores, "suite" (default) or "public"
            (``legacy_rule``); only with reading_grid = "legacy".  Recorded in ``config()`` only when
            not "suite".
    """

    n_headings: int = 4
    heading_offset: float = 0.0
    n_cells: int = DEFAULT_N_CELLS
    k_sigma: float = DEFAULT_K_SIGMA
    spacing: str = DEFAULT_SPACING
    tie_tol: float = DEFAULT_TIE_TOL
    method: str = DEFAULT_METHOD
    # Added after results were committed: left out of ``config()`` at their default, so a results
    # folder made before they existed stays bound to the same config (``config_records``).
    reading_grid: str = recorded_field(DEFAULT_READING_GRID, omit_at_default=True)
    legacy_likelihood: str = recorded_field(DEFAULT_LEGACY_LIKELIHOOD, omit_at_default=True)

    def __post_init__(self) -> None:
        if int(self.n_headings) != self.n_headings or self.n_headings < 1:
            raise ValueError(f"n_headings={self.n_headings!r} must be an integer >= 1")
        if not math.isfinite(self.heading_offset):
            raise ValueError("heading_offset must be finite (radians)")
        if self.n_cells < 2:
            raise ValueError(f"n_cells={self.n_cells} must be >= 2")
        if not (self.tie_tol >= 0):
            raise ValueError("tie_tol must be >= 0")
        if self.method not in ("exact", "table"):
            raise ValueError(f"method={self.method!r} must be 'exact' or 'table'")
        check_reading_grid(self.reading_grid)
        check_legacy_options(self)

    @property
    def legacy(self) -> bool:
        """True for the public code's rule (``reading_grid = "legacy"``)."""
        return self.reading_grid == "legacy"

    @property
    def grid_options(self) -> dict:
        """The keyword arguments of ``information.information_scores`` that this config sets (the
        default grid only)."""
        return {"n_cells": self.n_cells, "k_sigma": self.k_sigma, "spacing": self.spacing,
                "method": self.method}


def candidate_headings(n_headings: int, offset: float) -> np.ndarray:
    """(n,) headings offset + 2 pi k / n, radians (rule step 1)."""
    return offset + 2.0 * math.pi * np.arange(n_headings) / n_headings


def feasible_candidates(task: Task, position, headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) landing positions (m) of one move along each heading, and the (K,) mask of those inside."""
    pos = np.array([task.next_position(position, h) for h in headings], dtype=np.float64).reshape(-1, 2)
    inside = np.array([task.contains(px, py) for px, py in pos], dtype=bool)
    return pos, inside


def heading_to_centre(task: Task, position) -> float:
    """Fallback heading (rad) when no candidate stays inside: straight at the centre of the area."""
    x0, x1, y0, y1 = task.area
    return float(math.atan2(0.5 * (y0 + y1) - position[1], 0.5 * (x0 + x1) - position[0]))


def pick_best(scores: np.ndarray, tie_tol: float, rng: np.random.Generator) -> int:
    """Index of the largest score; ties (within tie_tol) broken uniformly with ``rng`` (rule step 4)."""
    best = np.flatnonzero(scores >= scores.max() - tie_tol)
    return int(best[0]) if best.size == 1 else int(best[rng.integers(best.size)])


def choose_heading(task: Task, position, headings: np.ndarray, scores: np.ndarray, tie_tol: float,
                   rng: np.random.Generator) -> float:
    """Steps 2 and 4 of the rule: the best-scoring heading (rng tie-break), or the heading to the
    area's centre when every score is -inf (every move leaves the area)."""
    if not np.isfinite(scores).any():
        return heading_to_centre(task, position)
    return float(headings[pick_best(scores, tie_tol, rng)])


class GreedyCandidatePlanner(Planner):
    """Base class of the one-step greedy planners: a subclass sets ``config_class`` (a subclass of
    ``InformationPlannerConfig``) and implements ``candidate_scores``; the candidate set, exclusion and
    ties are the rule of the module docstring."""

    config_class: ClassVar[type[InformationPlannerConfig]] = InformationPlannerConfig

    def __init__(self, **config):
        self.cfg = self.config_class(**config)
        self.headings = candidate_headings(int(self.cfg.n_headings), self.cfg.heading_offset)
        #: The last decision's scores over all headings (-inf where the move leaves the area).
        self.last_scores: np.ndarray | None = None

    @abc.abstractmethod
    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) scores of the (K, 2) feasible candidate positions (m); higher is better."""

    def scores(self, obs: Observation) -> np.ndarray:
        """(n_headings,) scores of each heading; -inf where the move leaves the area."""
        cand, inside = feasible_candidates(self.task, obs.position, self.headings)
        out = np.full(self.headings.shape[0], -np.inf)
        if inside.any():
            out[inside] = self.candidate_scores(obs, cand[inside])
        return out

    def act(self, obs: Observation) -> float:
        scores = self.scores(obs)
        self.last_scores = scores
        if self.cfg.legacy and np.isfinite(scores).any():
            return float(self.headings[public_argmax(self.headings, scores)])
        return choose_heading(self.task, obs.position, self.headings, scores, self.cfg.tie_tol, self.rng)


__all__ = ["DEFAULT_TIE_TOL", "GreedyCandidatePlanner", "InformationPlannerConfig", "candidate_headings",
           "choose_heading", "feasible_candidates", "heading_to_centre", "pick_best"]
