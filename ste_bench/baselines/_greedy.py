"""The shared skeleton of the one-step greedy planners (Infotaxis, Entrotaxis): score every feasible
heading of ``n_headings`` evenly spaced ones, take the best (rng tie-break), and head for the area's
centre when every move would leave it.  A subclass names its config class and how it scores the
candidate positions; everything else (candidate set, exclusion, ties) is this one piece of code.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np

from ..belief.candidates import InformationPlannerConfig, candidate_headings, choose_heading, feasible_candidates
from ..planner import Observation, Planner


class GreedyCandidatePlanner(Planner):
    """Base class: ``config_class`` (a subclass of InformationPlannerConfig) and ``candidate_scores``."""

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
        return choose_heading(self.task, obs.position, self.headings, scores, self.cfg.tie_tol, self.rng)
