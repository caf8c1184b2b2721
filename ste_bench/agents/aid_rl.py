"""AID-RL: information-directed exploration for RL source search (Li, Chen, Yang, Yan, Neurocomputing
2023, doi 10.1016/j.neucom.2023.126281), a baseline of the CIG-RL paper's Table III (env1: SR 73.9 %,
MTD 120.4; env2: 63.4 % / 138.2).

Method card.  What the sources say (the CIG-RL paper, Sec. II
and Table III): Q-learning whose exploration is Entrotaxis in place of epsilon-random actions, with a
greedy exploitation drive toward high-concentration readings; a particle filter for the estimate.  The
CIG-RL paper: it "combines greedy exploitation toward high-concentration regions with
information-directed exploration", and "its concentration-based exploitation can make the policy
vulnerable to spurious high-concentration measurements in highly noisy environments".  The formulas,
the state, the action count and the hyperparameters are NOT public.  What we chose, and why:

* **Learner**: stable-baselines3's DQN (``EntrotaxisDQN``, a subclass that changes only how an
  exploratory action is chosen).  Why a DQN for "Q-learning": the state is a continuous belief, so
  tabular Q-learning does not apply; DQN is Q-learning with a function approximator (the same
  Bellman target, greedy exploitation), and with PC-DQN's and AGDC's settings (FC 256 -> 64, lr 1e-4,
  a gradient step every 4 env steps, target copy every 1,000 env steps) the three DQN baselines
  differ only in method.
* **Exploration** (the method): where SB3's DQN takes a uniform random action (every warm-up step,
  and with probability epsilon, 1 -> 0.05 over the first 10 % of training, afterwards), AID-RL takes
  the Entrotaxis action: the heading whose next reading has the largest predictive entropy H(Z)
  under the belief (Hutchinson et al. 2018).  It reuses the suite's Entrotaxis planner
  (``baselines/entrotaxis.py``: H(Z) on the decision's reading grid, ``belief/information.py``) and
  its candidate rule (``baselines/greedy.py``: the same n headings as the DQN's actions, 2 pi k / n,
  moves out of the area excluded, ties broken by a seeded rng), on the training env's current belief
  (``STEEnv.planner_observation``).  ``uniform_explore`` restores the random action (the ablation of
  the exploration).  Evaluation is the greedy Q action (no exploration), as for every DQN here.
* **Drive toward high readings** (``HighReadingDrive``): a reward of ``drive`` = 0.5 on each step
  whose reading exceeds every earlier reading of the episode, added to the shared extrinsic reward.
  Why this form: a new-maximum bonus is the concentration-seeking reward of the same literature
  (MVG-RDDPG's +0.1), it is what a greedy Q-learner exploits by moving up the concentration, and it
  responds to a spurious noisy spike exactly as the CIG-RL paper says AID-RL does.  Why 0.5: of the
  size of one step of the shared reward (0.2-0.9 for the weighted distance term, 0.05-0.10 nats for
  I), so the drive shapes the policy, and well below the +10 of a successful convergence, so it
  never outweighs finishing.  ``drive_<x>`` varies it, ``no_drive`` removes it.
* **Reward** otherwise: the shared CIG-RL extrinsic reward (``common/rewards.py``, as PC-DQN), the
  paper's being unknown, so the learned baselines differ in method rather than in reward.
* **Actions**: ``DiscreteHeadings(8)`` (``headings_<n>``); Entrotaxis scores the same headings.
* **State** (``encoder="gmm"``): CIG-RL's GMM belief state (3 components of (x, y, q), the particle
  mean, the agent position; 26 inputs): AID-RL's state is not public, and the modes of the belief
  are where its information-directed exploration and its concentration drive send the agent.

Variants: ``default``; ``uniform_explore`` (SB3's random exploration); ``no_drive``; ``drive_<x>``;
``headings_<n>``; composable with ``+``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..baselines.greedy import pick_best
from ..registry import make_planner
from .common.dqn import DQNPlanner, DQNSettings, build_dqn, check_dqn_config
from .common.rewards import RewardConfig

if TYPE_CHECKING:
    import gymnasium as gym

    from .common.env import STEEnv

#: How an exploratory action is chosen (``AIDRLConfig.explore``).
EXPLORE_CHOICES = ("entrotaxis", "uniform")


def entrotaxis_action(env: STEEnv, n_headings: int, rng: np.random.Generator) -> int:
    """The Entrotaxis action k (heading 2 pi k / n) in the training env's current state: the feasible
    heading with the largest predictive entropy H(Z) of the next reading (nats), ties broken with
    ``rng``; a uniform action when every move would leave the area (the env refuses it).  Entrotaxis
    comes from the registry (agents never import another planner's module); one instance per heading
    count, reset on every call."""
    explorer = _explorer(n_headings)
    explorer.reset(env.task, rng)
    scores = explorer.scores(env.planner_observation())  # (n,), -inf where the move leaves the area
    if not np.isfinite(scores).any():
        return int(rng.integers(n_headings))
    return pick_best(scores, explorer.cfg.tie_tol, rng)


@functools.cache
def _explorer(n_headings: int):
    """The registry's Entrotaxis with ``n_headings`` headings (made once per count and process)."""
    return make_planner("entrotaxis", n_headings=n_headings)


@functools.cache
def _entrotaxis_dqn_class() -> type:
    # Built on first use so that this module imports without torch (like every agent module).
    from stable_baselines3 import DQN

    class EntrotaxisDQN(DQN):
        """SB3's DQN whose exploratory actions (the warm-up's, and epsilon's afterwards) are Entrotaxis
        actions on the training env's belief (``entrotaxis_action``) when ``explore="entrotaxis"``;
        the update, the schedule and the greedy action are DQN's.  The epsilon draw is SB3's own
        (``np.random``, seeded by SB3); Entrotaxis's ties use a generator seeded from the model seed."""

        def __init__(self, *args, explore: str = "entrotaxis", **kwargs):
            if explore not in EXPLORE_CHOICES:
                raise ValueError(f"explore={explore!r}: choose one of {', '.join(EXPLORE_CHOICES)}")
            self.explore = explore
            self._explore_rng: np.random.Generator | None = None
            super().__init__(*args, **kwargs)

        def _excluded_save_params(self) -> list[str]:
            return [*super()._excluded_save_params(), "_explore_rng"]

        def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
            if self.explore == "uniform":
                return super()._sample_action(learning_starts, action_noise, n_envs)
            warm_up = self.num_timesteps < learning_starts
            if warm_up or np.random.rand() < self.exploration_rate:
                if getattr(self, "_explore_rng", None) is None:  # a loaded model has none yet
                    seq = np.random.SeedSequence(self.seed or 0, spawn_key=(0xA1D,))
                    self._explore_rng = np.random.default_rng(seq)
                n = int(self.action_space.n)
                envs = self.env.get_attr("unwrapped")
                action = np.array([entrotaxis_action(envs[i], n, self._explore_rng) for i in range(n_envs)])
            else:
                action, _ = self.policy.predict(self._last_obs, deterministic=True)
            return action, action  # discrete: the buffer stores the action as taken

    return EntrotaxisDQN


def __getattr__(name: str):
    # ``AIDRL.model_path`` names ``EntrotaxisDQN`` here; it is built (and torch imported) on first access.
    if name == "EntrotaxisDQN":
        return _entrotaxis_dqn_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.cache
def _drive_class() -> type[gym.Wrapper]:
    import gymnasium as gym

    class HighReadingDrive(gym.Wrapper):
        """Adds ``drive`` to the reward of each step whose reading exceeds every earlier reading of
        the episode (the first reading, at the start, sets the bar); ``info["new_max"]`` says so."""

        def __init__(self, env: STEEnv, drive: float):
            super().__init__(env)
            self.drive = float(drive)
            self._max, self._n = -math.inf, 0

        def reset(self, **kwargs):
            out = self.env.reset(**kwargs)
            readings = self.env.unwrapped.pf.readings
            self._max, self._n = float(np.max(readings)), readings.shape[0]
            return out

        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            readings = self.env.unwrapped.pf.readings
            new_max = readings.shape[0] > self._n and float(readings[-1]) > self._max  # a reading was taken
            if readings.shape[0] > self._n:
                self._max, self._n = max(self._max, float(readings[-1])), readings.shape[0]
            info["new_max"] = bool(new_max)
            if new_max:
                info["reward_terms"] = {**info.get("reward_terms", {}), "drive": self.drive}
            return obs, float(reward) + (self.drive if new_max else 0.0), terminated, truncated, info

    return HighReadingDrive


def high_reading_drive(env: STEEnv, drive: float) -> gym.Wrapper:
    """``env`` with AID-RL's drive toward high readings (``_drive_class``; its ``unwrapped`` is ``env``)."""
    return _drive_class()(env, drive)


@dataclass(frozen=True)
class ExploreSettings:
    """AID-RL's exploration and drive: the first fields of ``AIDRLConfig`` (a base of their own so
    that they stand before the DQN's, as in the manifests; ``common/dqn.py`` says why).

    Attributes:
        explore: exploratory action, ``entrotaxis`` (the method) or ``uniform`` (SB3's random one).
        drive: reward for a reading above every earlier one of the episode (the drive toward high
            readings); >= 0, 0 switches it off.
    """

    explore: str = "entrotaxis"
    drive: float = 0.5


@dataclass(frozen=True)
class AIDRLConfig(DQNSettings, ExploreSettings):
    """Hyperparameters of AID-RL (none is public; the module docstring says where each comes from).

    Fields in order: ``ExploreSettings``'s (``explore``, ``drive``), the DQN learner's
    (``common.dqn.DQNSettings``: PC-DQN's values; ``n_headings`` are also Entrotaxis's candidates,
    and epsilon is the probability of an exploratory, Entrotaxis, action), then these.

    Attributes:
        encoder: belief encoder (``gmm``: CIG-RL's state; another of ``encoders.ENCODERS``).
        gmm_components, gmm_iters: of the GMM state (3 components, 5 warm-started EM iterations).
        reward: the training env's reward pieces (the shared extrinsic reward; the drive is added).
    """

    encoder: str = "gmm"
    gmm_components: int = 3
    gmm_iters: int = 5
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        if self.explore not in EXPLORE_CHOICES:
            raise ValueError(f"explore={self.explore!r}: choose one of {', '.join(EXPLORE_CHOICES)}")
        if not (isinstance(self.drive, int | float) and math.isfinite(self.drive) and self.drive >= 0):
            raise ValueError(f"drive={self.drive!r} must be a finite number >= 0")
        check_dqn_config(self)
        if self.gmm_components < 1 or self.gmm_iters < 1:
            raise ValueError(f"gmm_components={self.gmm_components} and gmm_iters={self.gmm_iters} must be >= 1")


class AIDRL(DQNPlanner):
    """The AID-RL planner: a trained DQN's greedy heading (exploration, Entrotaxis's, is training only)."""

    name = "aid_rl"
    config_class = AIDRLConfig
    VARIANTS = {"default": {}, "uniform_explore": {"explore": "uniform"}, "no_drive": {"drive": 0.0}}
    PARAMETRIC_VARIANTS = {"drive": ("drive",), "headings": ("n_headings",)}
    model_path = "ste_bench.agents.aid_rl:EntrotaxisDQN"
    cfg: AIDRLConfig

    def make_env(self, env_spec, seed: int) -> gym.Env:
        env = super().make_env(env_spec, seed)
        return high_reading_drive(env, self.cfg.drive) if self.cfg.drive > 0 else env

    def build_model(self, vec_env, profile, seed: int):
        return build_dqn(self.model_class, self.cfg, vec_env, profile, seed, explore=self.cfg.explore)
