"""The candidate-move skeleton shared by the one-step information planners (Infotaxis, Entrotaxis).

Both plug-ins score the same candidate set with a different information measure
(``ste_bench.belief.information``) and decide with the same rule; that rule lives here, in the core,
because plug-ins never import each other (DESIGN.md section 2):

    1. Candidates p_k = position + step_length (cos h_k, sin h_k), h_k = heading_offset + 2 pi k / n
       (``candidate_headings``, ``feasible_candidates``).
    2. Candidates whose move leaves the search area are excluded.  If every candidate leaves (only
       possible when a step is longer than the area), the heading toward the area's centre is returned
       (``heading_to_centre``); the runner then ends the episode with its "left area" reason.
    3. (the planner) One reading grid for the decision from the feasible candidates' predictions, and
       one score per feasible candidate on it.
    4. Ties: every feasible candidate within ``tie_tol`` (absolute, nats) of the best score is a winner,
       and the planner rng picks one uniformly (``pick_best``).  A fixed lowest-index rule would bias the
       search toward heading_offset in symmetric beliefs (e.g. the flat prior at the first step); the rng
       keeps runs reproducible per seed.

``InformationPlannerConfig`` holds the options both planners share (their configs subclass it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .information import DEFAULT_K_SIGMA, DEFAULT_METHOD, DEFAULT_N_CELLS, DEFAULT_SPACING

if TYPE_CHECKING:  # type hints only: the core's planner types import belief, not the reverse
    from ..planner import Task


@dataclass(frozen=True)
class InformationPlannerConfig:
    """Attributes:
    n_headings: number of evenly spaced candidate headings (4 as in the CIG-RL paper's Sec. VI; 8, 16
        ... allowed).
    heading_offset: heading of candidate 0, radians (0 = +x); candidate k is offset + 2 pi k / n.
    n_cells: reading cells of the decision's grid, open end cells included (information.make_grid).
    k_sigma: grid range beyond the extreme predictions, in sigma_T units.
    spacing: grid edge spacing, "asinh" (default, uniform in the variance-stabilised reading) or
        "uniform".
    tie_tol: scores within this many nats of the best count as tied (broken with the planner rng).
    method: "exact" (default) or "table" (tabulated cell probabilities, ~7x faster, scores within
        ~1e-4 relative; information.cell_scores).
    """

    n_headings: int = 4
    heading_offset: float = 0.0
    n_cells: int = DEFAULT_N_CELLS
    k_sigma: float = DEFAULT_K_SIGMA
    spacing: str = DEFAULT_SPACING
    tie_tol: float = 1e-12
    method: str = DEFAULT_METHOD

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

    @property
    def grid_options(self) -> dict:
        """The keyword arguments of ``information.information_scores`` that this config sets."""
        return {"n_cells": self.n_cells, "k_sigma": self.k_sigma, "spacing": self.spacing,
                "method": self.method}


def candidate_headings(n_headings: int, offset: float) -> np.ndarray:
    """(n,) headings offset + 2 pi k / n, radians."""
    return offset + 2.0 * math.pi * np.arange(n_headings) / n_headings


def feasible_candidates(task: Task, position, headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) landing positions of one move along each heading, and the (K,) mask of those inside."""
    pos = np.array([task.next_position(position, h) for h in headings], dtype=np.float64).reshape(-1, 2)
    inside = np.array([task.contains(px, py) for px, py in pos], dtype=bool)
    return pos, inside


def heading_to_centre(task: Task, position) -> float:
    """Fallback heading when no candidate stays inside: straight at the centre of the area."""
    x0, x1, y0, y1 = task.area
    return float(math.atan2(0.5 * (y0 + y1) - position[1], 0.5 * (x0 + x1) - position[0]))


def pick_best(scores: np.ndarray, tie_tol: float, rng: np.random.Generator) -> int:
    """Index of the largest score; ties (within tie_tol) broken uniformly with ``rng``."""
    best = np.flatnonzero(scores >= scores.max() - tie_tol)
    return int(best[0]) if best.size == 1 else int(best[rng.integers(best.size)])


def choose_heading(task: Task, position, headings: np.ndarray, scores: np.ndarray, tie_tol: float,
                   rng: np.random.Generator) -> float:
    """Steps 2 and 4 of the rule: the best-scoring heading (rng tie-break), or the heading to the
    area's centre when every score is -inf (every move leaves the area)."""
    if not np.isfinite(scores).any():
        return heading_to_centre(task, position)
    return float(headings[pick_best(scores, tie_tol, rng)])


__all__ = ["InformationPlannerConfig", "candidate_headings", "choose_heading", "feasible_candidates",
           "heading_to_centre", "pick_best"]
