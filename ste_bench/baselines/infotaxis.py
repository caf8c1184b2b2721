"""Infotaxis (Vergassola, Villermaux & Shraiman, Nature 2007) on the particle belief.

Greedy one step: among ``n_headings`` evenly spaced headings, move to the candidate position whose next
reading carries the most mutual information about the source term, i.e. the largest expected entropy
reduction of the particle belief (paper Eq. IG; the CIG-RL paper's real-world test, Sec. VI, uses four
action candidates).  The maths and the reading-grid convention live in
``ste_bench.belief.information``; the candidate skeleton shared with Entrotaxis lives in
``ste_bench.belief.candidates``; this module is only the decision rule.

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

from dataclasses import dataclass

import numpy as np

from ..belief.candidates import (
    InformationPlannerConfig,
    candidate_headings,
    choose_heading,
    feasible_candidates,
)
from ..belief.information import information_scores
from ..planner import Observation, Planner


@dataclass(frozen=True)
class InfotaxisConfig(InformationPlannerConfig):
    """Infotaxis options: exactly those of ``ste_bench.belief.candidates.InformationPlannerConfig``
    (n_headings = 4, heading_offset = 0, n_cells = 50, k_sigma = 4, spacing = "asinh",
    tie_tol = 1e-12 nats, method = "exact" by default; validated there)."""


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
            _, mi, _ = information_scores(obs.belief, cand[inside], self.task.plume, self.task.sensor,
                                          **self.cfg.grid_options)
            out[inside] = mi
        return out

    def act(self, obs: Observation) -> float:
        scores = self.scores(obs)
        self.last_scores = scores
        return choose_heading(self.task, obs.position, self.headings, scores, self.cfg.tie_tol, self.rng)
