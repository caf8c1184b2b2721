"""The episode rules, stated once, and the one stepper that carries them out.

The evaluation loop (``runner/episode.py``) and the training env (``agents/common/env.py``) both drive an
``EpisodeStepper``: the truth (source, plume, noise), the particle filter and the agent's position live
here, and so do the rules an episode follows, in this order:

1. **First reading.**  The agent senses at the start position and the filter takes the reading.
2. **Convergence** (reason ``"converged"``): the filter's convergence statistic
   (``env.convergence_metric`` of the current belief) is below ``env.convergence_threshold``.
3. **Step limit** (reason ``"max_steps"``): ``env.max_steps`` moves have been made.  Convergence is
   checked first, so an episode whose 300th reading converges the filter counts as converged; both
   are checked before the agent is asked, so an agent can stop only an episode the rules would have
   continued.
4. **The agent's move**: a heading, or ``planner.STOP`` (reason ``"stopped"``: the agent ends its own
   episode, no move, no reading; the estimate of the belief it was shown is declared).
5. **The boundary rule** (``env.boundary``) for a move of ``step_length`` that would leave the area:
   ``"clip"``: the position is clipped to the area's edge (``Task.clip_to_area``) and the move counts;
   ``"suite"`` (the default): the episode ends ``"out_of_area"`` where the agent stands.  (Training under
   ``"suite"`` may instead refuse the move: the agent stays and senses again, ``refuse``; the training
   env's reward config chooses.)
6. **Move and sense**: the agent moves, senses at the new position (the true plume at that step, with
   its meander if any), the filter takes the reading, and the episode goes back to 2.

**The declared estimate and success.**  An episode *declares* its estimate (the filter's weighted mean)
when the filter converged or the agent stopped (``DECLARED_REASONS``); it is a success when it declared
and the estimate lies within the success radius (``env.success_radius`` in evaluation, 1 m;
``env.train_success_radius`` in training, 3 m).  An episode that ran out of steps or left the area
declared nothing and is not a success, whatever its final mean.

Determinism: every random draw comes from ``Scenario.episode_rngs()`` (noise, filter, planner), so an
episode depends only on its scenario, the env spec and the agent's choices.
"""

from __future__ import annotations

import math

import numpy as np

from .._arrays import readonly_view
from ..belief.particle_filter import ParticleFilter
from ..belief.view import BeliefView
from ..envs import EnvSpec
from ..planner import Observation, Task
from ..sim.mismatch import TruePlume, assumed_plume
from ..sim.plume import concentration_at
from ..sim.scenario import Scenario
from ..sim.sensor import SensorModel

#: The reasons whose estimate is declared (and so can be a success): the filter's stop rule and the
#: agent's own stop (``planner.STOP``).
DECLARED_REASONS: tuple[str, ...] = ("converged", "stopped")

#: Outcomes of ``EpisodeStepper.landing`` (rule 5).
INSIDE, CLIPPED, OUTSIDE = "inside", "clipped", "outside"


def make_sensor(env: EnvSpec) -> SensorModel:
    """The sensor model of ``env`` (Eq. 2); readings are not clipped at 0 (the paper's model)."""
    return SensorModel(sigma_env=env.sigma_env, beta=env.beta)


def make_task(env: EnvSpec, scenario: Scenario) -> Task:
    """What the planner is told about ``scenario`` under ``env`` (no source position, no noise draws).
    ``Task.plume`` is the plume the filter assumes: the true one unless the env sets a model mismatch
    (``sim/mismatch.py``)."""
    return Task(
        env_name=env.name,
        area=env.area,
        step_length=env.step_length,
        max_steps=env.max_steps,
        success_radius=env.success_radius,
        plume=assumed_plume(env, scenario),
        sensor=make_sensor(env),
        n_particles=env.n_particles,
        q_prior=env.q_prior,
        start=(scenario.start_x, scenario.start_y),
        convergence_metric=env.convergence_metric,
        convergence_threshold=env.convergence_threshold,
        boundary=env.boundary,
    )


def make_filter(task: Task, rng: np.random.Generator) -> ParticleFilter:
    """The particle filter of an episode of ``task`` (its prior, plume and sensor), drawing from ``rng``."""
    return ParticleFilter(task.n_particles, task.area, task.q_prior, task.plume, task.sensor, rng)


def read_sensor(scenario: Scenario, k, sensor: SensorModel, rng: np.random.Generator, x: float, y: float) -> float:
    """One noisy reading (Eq. 2) of the scenario's true plume at (x, y); ``k`` = the true plume's
    ``constants()`` at this reading (``TruePlume.constants``)."""
    c = float(concentration_at(x, y, scenario.xs, scenario.ys, scenario.q, k))
    return sensor.sample(c, rng)


class EpisodeStepper:
    """One episode's truth, filter and position, moved on by the rules of the module docstring.

    Construction is rule 1 (the first reading).  Then, per decision: ``end_reason`` (rules 2-3),
    the agent's choice, ``landing`` (rule 5) and ``move_to`` (rule 6), or ``refuse`` (training's
    refused move).

    Args:
        task: what the agent is told (``make_task``): limits, boundary rule, the filter's models.
        scenario: the scenario (source, start, episode seed).
        truth: the plume the readings come from (``TruePlume``; ``for_env`` makes the env's, with its
            meander if any).

    Attributes:
        task, scenario: as given.
        pf: the particle filter; ``belief`` its view after the latest reading (one per reading: its
            moments, computed once for the stop rule, serve the agent too).
        x, y: the agent's position, m; ``steps``: moves made (refused moves included);
            ``reading``: the latest reading; ``n_resamples``: filter resamplings so far.
        planner_rng: the episode's planner stream (``Scenario.episode_rngs``), for the agent's ``reset``.
        final_stat: the convergence statistic of ``belief`` (set by ``converged`` / ``end_reason``).
    """

    def __init__(self, task: Task, scenario: Scenario, truth: TruePlume):
        self.scenario, self.task, self._truth = scenario, task, truth
        self._noise_rng, filter_rng, self.planner_rng = scenario.episode_rngs()
        self.pf = make_filter(task, filter_rng)
        self.x, self.y = float(scenario.start_x), float(scenario.start_y)
        self.steps = 0
        self.n_resamples = 0
        self.final_stat = math.nan
        self._sense()

    @classmethod
    def for_env(cls, env: EnvSpec, scenario: Scenario) -> EpisodeStepper:
        """The episode of ``scenario`` under ``env``: its task and its true plume."""
        return cls(make_task(env, scenario), scenario, TruePlume(scenario, env))

    def _sense(self) -> None:
        """A reading at the current position and step, taken by the filter; a fresh ``belief``."""
        z = read_sensor(self.scenario, self._truth.constants(self.steps), self.task.sensor, self._noise_rng,
                        self.x, self.y)
        self.n_resamples += int(bool(self.pf.update((self.x, self.y), z)))
        self.reading = z
        self.belief: BeliefView = self.pf.view()

    def converged(self) -> bool:
        """Rule 2 on the current belief (``final_stat`` keeps the statistic)."""
        self.final_stat = float(self.belief.convergence_stat(self.task.convergence_metric))
        return self.final_stat < self.task.convergence_threshold

    def end_reason(self, move_limit: int | None = None) -> str | None:
        """Rules 2-3: ``"converged"``, ``"max_steps"`` (at ``min(move_limit, max_steps)`` moves) or None
        (the agent is asked)."""
        if self.converged():
            return "converged"
        limit = self.task.max_steps if move_limit is None else min(move_limit, self.task.max_steps)
        return "max_steps" if self.steps >= limit else None

    def landing(self, heading: float) -> tuple[float, float, str]:
        """Rule 5 for one move along ``heading`` (rad): where it lands and whether it is ``INSIDE``,
        ``CLIPPED`` to the edge (the "clip" rule) or ``OUTSIDE`` (the area; the "suite" rule)."""
        nx, ny = self.task.next_position((self.x, self.y), heading)
        if self.task.contains(nx, ny):
            return nx, ny, INSIDE
        if self.task.boundary == "clip":
            nx, ny = self.task.clip_to_area(nx, ny)
            return nx, ny, CLIPPED
        return nx, ny, OUTSIDE

    def move_to(self, x: float, y: float) -> None:
        """Rule 6: the move (to a ``landing`` inside or clipped) and the reading there."""
        self.x, self.y = x, y
        self.steps += 1
        self._sense()

    def refuse(self) -> None:
        """Training's refused move (rule 5's alternative under "suite"): the agent stays and senses again."""
        self.steps += 1
        self._sense()

    def error(self) -> float:
        """Distance from the current estimate to the true source, m."""
        est = self.belief.estimate
        return math.hypot(est[0] - self.scenario.xs, est[1] - self.scenario.ys)

    def observation(self) -> Observation:
        """What the agent is shown now: step, position, latest reading, history and belief (read-only)."""
        return Observation(
            step=self.steps,
            position=readonly_view((self.x, self.y), dtype=np.float64),
            reading=self.reading,
            positions=readonly_view(self.pf.positions, dtype=np.float64),
            readings=readonly_view(self.pf.readings, dtype=np.float64),
            belief=self.belief,
        )


__all__ = ["CLIPPED", "DECLARED_REASONS", "EpisodeStepper", "INSIDE", "OUTSIDE", "make_filter", "make_sensor",
           "make_task", "read_sensor"]
