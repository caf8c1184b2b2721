"""Entrotaxis (Hutchinson, Oh & Chen, Information Fusion 2018) on the particle belief.

Maximum-entropy sampling: among ``n_headings`` evenly spaced headings, move to the candidate position
where the predictive distribution of the next reading, p(z) = sum_i w_i p(z | theta_i), has the largest
entropy H(Z) -- where the belief is least sure what the sensor will read.  H(Z) is computed on the
decision's reading grid (one grid for all candidates, open end cells; ``ste_bench.belief.reading_grid``),
so the scores of the candidates are comparable; on a fixed grid the discrete H(Z) is the differential
entropy plus a constant, so the choice matches the continuous rule up to the discretisation.
``reading_grid="legacy"`` scores as the lab's public Entrotaxis code does instead (``legacy_rule``).

The candidate set, the exclusion of moves that leave the area and the tie rule are those of
``ste_bench.baselines.greedy`` (stated there once, shared with Infotaxis; the two planners do not import
each other).  This module is only the score: H(Z_k) on the decision's grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..belief.information import information_scores
from ..planner import Observation
from .greedy import GreedyCandidatePlanner, InformationPlannerConfig
from .legacy_rule import public_scores


@dataclass(frozen=True)
class EntrotaxisConfig(InformationPlannerConfig):
    """Entrotaxis options: exactly those of ``greedy.InformationPlannerConfig`` (defaults and
    validation there)."""


class Entrotaxis(GreedyCandidatePlanner):
    """Move to the candidate whose next reading has the most uncertain predictive distribution."""

    name = "entrotaxis"
    config_class = EntrotaxisConfig

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) predictive entropy H(Z) of each feasible candidate, nats (legacy: the public code's
        score, bits)."""
        if self.cfg.legacy:
            return public_scores(obs, candidates, self.task, "entrotaxis", self.cfg.legacy_likelihood)
        hz, _, _ = information_scores(obs.belief, candidates, self.task.plume, self.task.sensor, want_mi=False,
                                      **self.cfg.grid_options)
        return hz
