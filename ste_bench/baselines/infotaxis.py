"""Infotaxis (Vergassola, Villermaux & Shraiman, Nature 2007) on the particle belief.

Greedy one step: among ``n_headings`` evenly spaced headings, move to the candidate position whose next
reading carries the most mutual information about the source term, i.e. the largest expected entropy
reduction of the particle belief (paper Eq. IG; the CIG-RL paper's real-world test, Sec. VI, uses four
action candidates).  The maths and the reading-grid convention live in
``ste_bench.belief.information``; this module is only the decision rule.

Decision rule, in order:
    1. Candidates p_k = position + step_length (cos h_k, sin h_k), h_k = heading_offset + 2 pi k / n.
    2. Candidates whose move leaves the search area are excluded.  If every candidate leaves (only
       possible when a step is longer than the area), the heading toward the area's centre is returned;
       the runner then ends the episode with its "left area" reason, as for any planner.
    3. One reading grid for the decision, built from the predicted concentrations at the feasible
       candidates (``make_grid``); scores I(p_k) on that grid.
    4. Ties: every feasible candidate within ``tie_tol`` (absolute, nats) of the best score is a
       winner, and the planner rng (handed to ``reset``) picks one uniformly.  A fixed lowest-index
       rule would bias the search toward heading_offset in symmetric beliefs (e.g. the flat prior at
       the first step); the rng keeps runs reproducible per seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..belief.information import (
    DEFAULT_K_SIGMA,
    DEFAULT_METHOD,
    DEFAULT_N_CELLS,
    DEFAULT_SPACING,
    information_scores,
)
from ..planner import Observation, Planner, Task


@dataclass(frozen=True)
class InfotaxisConfig:
    """Attributes:
    n_headings: number of evenly spaced candidate headings (4 as in the paper's Sec. VI; 8, 16 ...).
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


class Infotaxis(Planner):
    """Move to the candidate with the largest mutual information (Eq. IG) about the source term."""

    name = "infotaxis"

    def __init__(self, **config):
        self.cfg = InfotaxisConfig(**config)
        self.headings = candidate_headings(int(self.cfg.n_headings), self.cfg.heading_offset)
        #: The last decision's scores over all headings (-inf where the move leaves the area).
        self.last_scores: np.ndarray | None = None

    def scores(self, obs: Observation) -> np.ndarray:
        """(n_headings,) MI of each candidate in nats; -inf where the move leaves the area."""
        cand, inside = feasible_candidates(self.task, obs.position, self.headings)
        out = np.full(self.headings.shape[0], -np.inf)
        if inside.any():
            _, mi, _ = information_scores(
                obs.belief, cand[inside], self.task.plume, self.task.sensor,
                n_cells=self.cfg.n_cells, k_sigma=self.cfg.k_sigma, spacing=self.cfg.spacing,
                method=self.cfg.method,
            )
            out[inside] = mi
        return out

    def act(self, obs: Observation) -> float:
        scores = self.scores(obs)
        self.last_scores = scores
        if not np.isfinite(scores).any():
            return heading_to_centre(self.task, obs.position)
        return float(self.headings[pick_best(scores, self.cfg.tie_tol, self.rng)])
