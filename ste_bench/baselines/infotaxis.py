"""Infotaxis (Vergassola, Villermaux & Shraiman, Nature 2007) on the particle belief.

Greedy one step: among ``n_headings`` evenly spaced headings, move to the candidate position whose next
reading carries the most mutual information about the source term, i.e. the largest expected entropy
reduction of the particle belief (paper Eq. IG).  The candidate set, the exclusion of moves that leave
the area and the tie rule are those of ``ste_bench.baselines.greedy`` (stated there once, shared with
Entrotaxis); the maths and the reading-grid convention live in ``ste_bench.belief.information`` and
``ste_bench.belief.reading_grid``.  This module is only the score: I(p_k) on the decision's grid.
``reading_grid="legacy"`` scores as the lab's public Infotaxis code does instead (``legacy_rule``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..belief.information import information_scores
from ..planner import Observation
from .greedy import GreedyCandidatePlanner, InformationPlannerConfig
from .legacy_rule import public_scores


@dataclass(frozen=True)
class InfotaxisConfig(InformationPlannerConfig):
    """Infotaxis options: exactly those of ``greedy.InformationPlannerConfig`` (defaults and
    validation there)."""


class Infotaxis(GreedyCandidatePlanner):
    """Move to the candidate with the largest mutual information (Eq. IG) about the source term."""

    name = "infotaxis"
    config_class = InfotaxisConfig

    def candidate_scores(self, obs: Observation, candidates: np.ndarray) -> np.ndarray:
        """(K,) mutual information (Eq. IG) of each feasible candidate, nats (legacy: the public code's
        score, bits)."""
        if self.cfg.legacy:
            return public_scores(obs, candidates, self.task, "infotaxis", self.cfg.legacy_likelihood)
        _, mi, _ = information_scores(obs.belief, candidates, self.task.plume, self.task.sensor,
                                      **self.cfg.grid_options)
        return mi
