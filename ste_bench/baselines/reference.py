"""Two trivial reference planners that prove the episode loop end to end.

They are floors, not methods: any planner worth publishing should beat both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..planner import Observation, Planner, nearest_feasible_heading


@dataclass(frozen=True)
class RandomHeadingConfig:
    """Attributes:
    n_headings: 0 for a uniform heading in [-pi, pi); k > 0 for one of k evenly spaced headings.
    stay_inside: redraw (up to 32 times) a heading whose move would leave the area.
    """

    n_headings: int = 0
    stay_inside: bool = True


class RandomHeading(Planner):
    """A uniformly random heading each step, drawn from the episode's planner rng."""

    name = "random_heading"
    config_class = RandomHeadingConfig

    def __init__(self, **config):
        self.cfg = RandomHeadingConfig(**config)
        if self.cfg.n_headings < 0:
            raise ValueError("n_headings must be >= 0")

    def _draw(self) -> float:
        if self.cfg.n_headings == 0:
            return float(self.rng.uniform(-math.pi, math.pi))
        return 2.0 * math.pi * int(self.rng.integers(self.cfg.n_headings)) / self.cfg.n_headings

    def act(self, obs: Observation) -> float:
        heading = self._draw()
        if self.cfg.stay_inside:
            for _ in range(32):
                if self.task.contains(*self.task.next_position(obs.position, heading)):
                    break
                heading = self._draw()
        return heading


@dataclass(frozen=True)
class HeadToEstimateConfig:
    """Attributes:
    jitter: std (rad) of a random heading perturbation; it breaks the ties when the agent stands on
        the estimate and keeps the planner from sampling one spot forever.
    stay_inside: a heading whose move would leave the area becomes the nearest heading that stays
        inside (``planner.nearest_feasible_heading``, the learned planners' ``feasible``
        option).  True since the training protocol's one boundary rule: the floor never leaves the area, as
        Infotaxis, Entrotaxis and ``random_heading`` never do, so no boundary rule changes its
        episodes.  False is the rule of the rows made before (39 and 21 of 1,000 env1 / env2 episodes
        ended ``out_of_area``).
    """

    jitter: float = 0.3
    stay_inside: bool = True


class HeadToEstimate(Planner):
    """Head straight for the belief's current position estimate (weighted particle mean)."""

    name = "head_to_estimate"
    config_class = HeadToEstimateConfig

    def __init__(self, **config):
        self.cfg = HeadToEstimateConfig(**config)
        if self.cfg.jitter < 0:
            raise ValueError("jitter must be >= 0")

    def act(self, obs: Observation) -> float:
        target = obs.belief.estimate
        dx, dy = target[0] - obs.position[0], target[1] - obs.position[1]
        heading = float(math.atan2(dy, dx) + self.cfg.jitter * self.rng.standard_normal())
        if self.cfg.stay_inside:
            heading = float(nearest_feasible_heading(self.task, obs.position, heading))
        return heading
