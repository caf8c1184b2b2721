"""Entrotaxis (Hutchinson, Oh & Chen, Information Fusion 2018) on the particle belief.

Maximum-entropy sampling: among ``n_headings`` evenly spaced headings, move to the candidate position
where the predictive distribution of the next reading, p(z) = sum_i w_i p(z | theta_i), has the largest
entropy H(Z) -- where the belief is least sure what the sensor will read.  H(Z) is computed on the
decision's reading grid (one grid for all candidates, open end cells; see
``ste_bench.belief.information``), so the scores of the candidates are comparable; on a fixed grid the
discrete H(Z) is the differential entropy plus a constant, so the choice matches the continuous rule up
to the discretisation.

Decision rule (the same skeleton as Infotaxis, shared through the core module
``ste_bench.belief.candidates``; the two plug-ins do not import each other):
    1. Candidates p_k = position + step_length (cos h_k, sin h_k), h_k = heading_offset + 2 pi k / n.
    2. Candidates whose move leaves the area are excluded; if all leave, the heading toward the area's
       centre is returned and the runner ends the episode ("left area").
    3. One reading grid per decision from the feasible candidates' predictions; scores H(Z_k).
    4. Ties within ``tie_tol`` nats are broken uniformly with the planner rng (reproducible per seed,
       and no bias toward heading_offset in symmetric beliefs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..belief.candidates import InformationPlannerConfig
from ..belief.information import information_scores
from ..planner import Observation
from ._greedy import GreedyCandidatePlanner


@dataclass(frozen=True)
class EntrotaxisConfig(InformationPlannerConfig):
    """Entrotaxis options: exactly those of ``ste_bench.belief.candidates.InformationPlannerConfig``
    (n_headings = 4, heading_offset = 0, n_cells = 50, k_sigma = 4, spacing = "asinh",
    tie_tol = 1e-12 nats, method = "exact" by default; validated there)."""


class Entrotaxis(GreedyCandidatePlanner):
    """Move to the candidate whose next reading has the most uncertain predictive distribution."""

    name = "entrotaxis"
    config_class = EntrotaxisConfig

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) predictive entropy H(Z) of each feasible candidate, nats."""
        hz, mi, _ = information_scores(obs.belief, candidates, self.task.plume, self.task.sensor, want_mi=False,
                                       **self.cfg.grid_options)
        return hz
