"""The gymnasium training environment: the shared simulator and particle filter, no second simulator.

One episode is the runner's: ``reset`` and ``step`` drive the same ``runner.stepper.EpisodeStepper``
as the evaluation loop, so the first reading, convergence before the step limit, the boundary rule,
the stop and the declared estimate are the rules stated there, once.  What training adds is here:
the rewards (``rewards.py``), the observation encoder (``encoders.py``), the success radius of
training (``env.train_success_radius``, 3 m) and the refused move.  Scenarios come from the TRAIN
branch of the scenario tree (``sim.scenario.train_scenarios``), disjoint from every evaluation draw:
episode k of training seed S is train scenario k of seed S, so a resumed training continues the same
scenario stream.

Action: by default one value a in [-1, 1], heading = a * pi (paper Eq. 9 with a fixed step length);
any action set of ``actions.py`` (e.g. ``DiscreteHeadings(8)`` for DQN agents) via ``actions=``.
Observation: ``encoder.encode(belief, position, last_heading)``, float32 in [0, 1]^dim; ``last_heading``
is the heading of the step's action (rad, also when the move was refused), None after ``reset``.
Rewards by outcome: a declared estimate within the training radius (a convergence, or a stop) earns
the success bonus (+10) in place of the step's reward; otherwise each step earns the step reward
(information, distance).  The boundary rule is the env spec's (``EnvSpec.boundary``).  Under "clip"
the move counts and the step's reward gets ``RewardConfig.out_of_area_penalty`` as the ``boundary``
term (an agent whose source pays no border penalty sets it to 0; ``info["clipped_move"]`` is True).
Under "suite" a move that would leave the area gets the penalty and is refused: the agent stays and
senses again (``EpisodeStepper.refuse``), unless ``RewardConfig.out_of_area_ends_episode`` makes it
terminal (the evaluation rule).  Cessation: an action whose heading is ``STOP`` (no move, no reading)
or, after a step's update, the ``cessation`` rule on the belief (an agent's goal detection, e.g.
AGDC's, checked where the runner would ask the planner: after the convergence and step-limit checks);
reason ``"stopped"``, terminal, scored like a convergence (for the action: 0 when not a success, as
nothing happened).  Truncation: the step limit.  Every extrinsic reward is multiplied by
``RewardConfig.scale`` (1 by default: x * 1.0 is x exactly).
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np

from ...belief.view import BeliefView
from ...envs import EnvSpec
from ...planner import STOP, Observation
from ...runner.stepper import CLIPPED, OUTSIDE, EpisodeStepper
from ...sim.scenario import Scenario, train_scenarios
from .actions import ContinuousHeading, HeadingActions
from .encoders import BeliefEncoder, GMMBeliefEncoder, make_encoder
from .rewards import (
    RewardConfig,
    adaptive_weight,
    check_information_source,
    distance_term,
    gmm_information_gain,
    information_term,
    step_reward,
    step_terms,
)


def observation_space(dim: int) -> gym.spaces.Box:
    """The observation space of a training env whose encoder makes ``dim`` values: float32 in [0, 1]^dim
    (also what loading a checkpoint gives its model: ``SB3Planner.checkpoint_objects``)."""
    return gym.spaces.Box(0.0, 1.0, shape=(dim,), dtype=np.float32)


class STEEnv(gym.Env):
    """Source term estimation as a gymnasium environment.

    Args:
        env: the env spec (use ``env.replace(n_particles=..., max_steps=...)`` for a cheaper one).
        encoder: belief encoder (default: CIG-RL's GMM state).
        reward: reward pieces (default: CIG-RL's Eq. 19-20).
        seed: training seed S: selects the train-branch scenario stream.
        actions: the action set (default: CIG-RL's continuous heading a * pi); one whose ``heading``
            returns ``planner.STOP`` for an action has a cessation action (module docstring).
        cessation: the agent's own stop rule, ``cessation(belief) -> bool``, asked after each step's
            update (module docstring); None (default): none.

    ``info`` of each step: ``reason`` ("converged", "max_steps", "stopped", "out_of_area" or ""), ``is_success``,
    ``refused_move`` / ``clipped_move`` (the move would have left the area: refused, or clipped),
    ``mi``, ``distance``, ``weight``, ``error_m`` (at the end), ``scenario_id``, and ``reward_terms``: the
    step's reward split by piece (``information``, ``distance``, ``boundary``, ``goal``; scaled like the
    reward, summing to it up to rounding), which ``ste-bench audit`` adds up.  An agent's reward wrapper
    replaces or extends them with its own pieces.
    """

    metadata = {"render_modes": []}

    def __init__(self, env: EnvSpec, encoder: BeliefEncoder | None = None, reward: RewardConfig | None = None,
                 seed: int = 0, actions: HeadingActions | None = None,
                 cessation: Callable[[BeliefView], bool] | None = None):
        super().__init__()
        self.spec_env = env
        self.encoder = encoder or GMMBeliefEncoder()
        self.reward_cfg = reward or RewardConfig()
        check_information_source(self.reward_cfg, self.encoder)  # information_kind="gmm_ig" needs a GMM encoder
        self.train_seed = int(seed)
        self.episode_index = 0  # next train scenario to draw; saved in checkpoints
        self.actions = actions or ContinuousHeading()
        self.action_space = self.actions.space()
        self.cessation = cessation
        self.observation_space = observation_space(self.encoder.dim)
        self._scenario: Scenario | None = None

    # ---- episode ------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start the next training scenario (or ``options["scenario"]``).  ``seed`` restarts the
        scenario stream of that training seed from its first scenario (gymnasium's seeding rule)."""
        super().reset(seed=seed)
        if seed is not None:
            self.train_seed, self.episode_index = int(seed), 0
        if options and "scenario" in options:
            scenario = options["scenario"]
        else:
            scenario = train_scenarios(self.spec_env, 1, seed=self.train_seed, start=self.episode_index)[0]
            self.episode_index += 1
        self._scenario = scenario
        self.episode = EpisodeStepper.for_env(self.spec_env, scenario)  # the first reading (stepper rule 1)
        self.task = self.episode.task
        self._on_reading()
        self.encoder.reset(self.task)
        return self.encoder.encode(self.belief, (self.x, self.y)), {"scenario_id": scenario.scenario_id}

    def _on_reading(self) -> None:
        """Called after every reading (the first, and each step's): a hook for an agent's env that feeds
        its encoder more than the belief (MVG-RDDPG's reading history)."""

    @property
    def belief(self) -> BeliefView:
        """The filter's belief after the latest reading."""
        return self.episode.belief

    @property
    def x(self) -> float:
        """The agent's position, m (x)."""
        return self.episode.x

    @property
    def y(self) -> float:
        """The agent's position, m (y)."""
        return self.episode.y

    @property
    def steps(self) -> int:
        """Moves made in this episode (refused moves included)."""
        return self.episode.steps

    @property
    def pf(self):
        """The episode's particle filter."""
        return self.episode.pf

    def planner_observation(self) -> Observation:
        """What a planner would be shown at this decision (the runner's ``Observation`` of the current
        state: step, position, latest reading, history, belief; read-only views), so a baseline planner
        can act in the training env (AID-RL's Entrotaxis exploration)."""
        if self._scenario is None:
            raise RuntimeError("call reset() before planner_observation()")
        return self.episode.observation()

    def _cease(self):
        """The cessation action: no move, no reading; the episode ends ``stopped`` with the current
        estimate, +10 (times the scale) when it is within the training radius, else 0."""
        cfg = self.reward_cfg
        info = self._step_info()
        success = self._declare(info, "stopped")
        obs = self.encoder.encode(self.belief, (self.x, self.y))
        info["reward_terms"] = {"goal": cfg.success_bonus * cfg.scale} if success else {}
        return obs, float(cfg.success_bonus if success else 0.0) * cfg.scale, True, False, info

    def _step_info(self) -> dict:
        """A step's ``info`` before anything happened (see the class docstring for the keys)."""
        return {"reason": "", "is_success": False, "mi": 0.0, "distance": 0.0, "weight": 1.0,
                "refused_move": False, "clipped_move": False, "scenario_id": self._scenario.scenario_id,
                "reward_terms": {}}

    def _declare(self, info: dict, reason: str) -> bool:
        """The episode ends declaring its estimate (a convergence or a stop): ``info`` gets ``reason``,
        the error and whether the estimate lies within the training radius, which is returned."""
        err = self.episode.error()
        success = err <= self.spec_env.train_success_radius
        info.update(reason=reason, is_success=success, error_m=err)
        return success

    def step(self, action):
        if self._scenario is None:
            raise RuntimeError("call reset() before step()")
        heading = self.actions.heading(action)
        if heading is STOP:  # a cessation action: the agent ends its episode here
            return self._cease()
        cfg = self.reward_cfg
        ep = self.episode
        info = self._step_info()
        nx, ny, where = ep.landing(heading)  # stepper rule 5: inside, clipped to the edge, or outside
        if where == OUTSIDE and cfg.out_of_area_ends_episode:
            info.update(reason="out_of_area", error_m=ep.error(),
                        reward_terms={"boundary": cfg.out_of_area_penalty * cfg.scale})
            obs = self.encoder.encode(self.belief, (self.x, self.y), last_heading=heading)
            return obs, cfg.out_of_area_penalty * cfg.scale, True, False, info
        # RewardConfig.information_kind: Eq. 16's expected MI now, or the realised GMM gain after the reading.
        expected_mi = cfg.information and cfg.information_kind == "mi"
        gmm_ig = cfg.information and cfg.information_kind == "gmm_ig"
        moved = where != OUTSIDE
        if moved:
            # I(p_{t+1}) under the belief before the new reading (Eq. 16).
            mi = information_term(self.belief, (nx, ny), self.task, cfg.mi_cells) if expected_mi else 0.0
            ep.move_to(nx, ny)
        else:
            ep.refuse()  # the suite's rule in training: the agent stays and senses again
        self._on_reading()
        fit_before = getattr(self.encoder, "last_fit", None)  # the GMM of b_t, before encode refits on b_{t+1}
        obs = self.encoder.encode(self.belief, (self.x, self.y), last_heading=heading)
        if moved:
            if gmm_ig:  # the realised GMM information gain of the step (rewards.gmm_information_gain)
                mi = gmm_information_gain(fit_before, self.encoder.last_fit)
            weight = adaptive_weight(self.belief.normalised_trace, cfg.trace_floor)
            dist = distance_term((self.x, self.y), self.belief.estimate, self.task, cfg.distance_units)
            reward = step_reward(mi, dist, weight, cfg)
            info.update(mi=mi, distance=dist, weight=weight, reward_terms=step_terms(mi, dist, weight, cfg))
            if where == CLIPPED:
                reward += cfg.out_of_area_penalty
                info["clipped_move"] = True
                info["reward_terms"]["boundary"] = cfg.out_of_area_penalty * cfg.scale
        else:
            reward = cfg.out_of_area_penalty
            info.update(refused_move=True, reward_terms={"boundary": cfg.out_of_area_penalty * cfg.scale})
        terminated = truncated = False
        reason = ep.end_reason()  # stepper rules 2-3, then the agent's own stop rule where the runner would ask
        if reason == "converged":
            terminated = True
            if self._declare(info, "converged"):
                reward = cfg.success_bonus
                info["reward_terms"] = {"goal": cfg.success_bonus * cfg.scale}
        elif reason == "max_steps":
            truncated = True
            info.update(reason="max_steps", error_m=ep.error())
        elif self.cessation is not None and self.cessation(self.belief):
            terminated = True
            if self._declare(info, "stopped"):
                reward = cfg.success_bonus
                info["reward_terms"] = {"goal": cfg.success_bonus * cfg.scale}
        return obs, float(reward) * cfg.scale, terminated, truncated, info


def make_env(env: str = "env1", encoder: str = "gmm", seed: int = 0) -> STEEnv:
    """The env behind ``gymnasium.make("ste_bench/STE-v0", env=..., encoder=..., seed=...)``.

    Args:
        env: an env preset name or alias (``env1``, ``2``, ...) or a .toml path.
        encoder: belief encoder name, ``"gmm"`` (CIG-RL's state, default), ``"dbscan"`` (PC-DQN's) or
            ``"mean_std"``.
        seed: training seed S (the train-branch scenario stream).
    """
    from ...envs import load_env

    return STEEnv(load_env(env), make_encoder(encoder), seed=seed)
