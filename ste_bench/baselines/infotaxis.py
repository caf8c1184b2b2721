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

from ..belief.candidates import InformationPlannerConfig
from ..belief.information import information_scores
from ..planner import Observation
from ._greedy import GreedyCandidatePlanner


@dataclass(frozen=True)
class InfotaxisConfig(InformationPlannerConfig):
    """Infotaxis options: exactly those of ``ste_bench.belief.candidates.InformationPlannerConfig``
    (n_headings = 4, heading_offset = 0, n_cells = 50, k_sigma = 4, spacing = "asinh",
    tie_tol = 1e-12 nats, method = "exact" by default; validated there)."""


class Infotaxis(GreedyCandidatePlanner):
    """Move to the candidate with the largest mutual information (Eq. IG) about the source term."""

    name = "infotaxis"
    config_class = InfotaxisConfig

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) mutual information (Eq. IG) of each feasible candidate, nats."""
        hz, mi, _ = information_scores(obs.belief, candidates, self.task.plume, self.task.sensor,
                                       **self.cfg.grid_options)
        return mi
