"""Entrotaxis (Hutchinson, Oh & Chen, Information Fusion 2018) on the particle belief.

Maximum-entropy sampling: among ``n_headings`` evenly spaced headings, move to the candidate position
where the predictive distribution of the next reading, p(z) = sum_i w_i p(z | theta_i), has the largest
entropy H(Z) -- where the belief is least sure what the sensor will read.  H(Z) is computed on the
decision's reading grid (one grid for all candidates, open end cells; see
``ste_bench.belief.information``), so the scores of the candidates are comparable; on a fixed grid the
discrete H(Z) is the differential entropy plus a constant, so the choice matches the continuous rule up
to the discretisation.

Decision rule (the same skeleton as Infotaxis; the two plug-ins do not import each other):
    1. Candidates p_k = position + step_length (cos h_k, sin h_k), h_k = heading_offset + 2 pi k / n.
    2. Candidates whose move leaves the area are excluded; if all leave, the heading toward the area's
       centre is returned and the runner ends the episode ("left area").
    3. One reading grid per decision from the feasible candidates' predictions; scores H(Z_k).
    4. Ties within ``tie_tol`` nats are broken uniformly with the planner rng (reproducible per seed,
       and no bias toward heading_offset in symmetric beliefs).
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
class EntrotaxisConfig:
    """Attributes:
    n_headings: number of evenly spaced candidate headings (4 by default; 8, 16 ... allowed).
    heading_offset: heading of candidate 0, radians (0 = +x); candidate k is offset + 2 pi k / n.
    n_cells: reading cells of the decision's grid, open end cells included (information.make_grid).
    k_sigma: grid range beyond the extreme predictions, in sigma_T units.
    spacing: grid edge spacing, "asinh" (default) or "uniform".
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


class Entrotaxis(Planner):
    """Move to the candidate whose next reading has the most uncertain predictive distribution."""

    name = "entrotaxis"

    def __init__(self, **config):
        self.cfg = EntrotaxisConfig(**config)
        self.headings = candidate_headings(int(self.cfg.n_headings), self.cfg.heading_offset)
        #: The last decision's scores over all headings (-inf where the move leaves the area).
        self.last_scores: np.ndarray | None = None

    def scores(self, obs: Observation) -> np.ndarray:
        """(n_headings,) predictive entropy H(Z) of each candidate in nats; -inf where the move leaves."""
        cand, inside = feasible_candidates(self.task, obs.position, self.headings)
        out = np.full(self.headings.shape[0], -np.inf)
        if inside.any():
            hz, _, _ = information_scores(
                obs.belief, cand[inside], self.task.plume, self.task.sensor,
                n_cells=self.cfg.n_cells, k_sigma=self.cfg.k_sigma, spacing=self.cfg.spacing,
                method=self.cfg.method,
                want_mi=False,
            )
            out[inside] = hz
        return out

    def act(self, obs: Observation) -> float:
        scores = self.scores(obs)
        self.last_scores = scores
        if not np.isfinite(scores).any():
            return heading_to_centre(self.task, obs.position)
        return float(self.headings[pick_best(scores, self.cfg.tie_tol, self.rng)])
