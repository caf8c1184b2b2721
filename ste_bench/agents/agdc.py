"""AGDC: Autonomous Goal Detection and Cessation (Shi, Wen, Zhang, Zhang, Liu, Liu, AAAI-25,
arXiv 2409.09541) on a DQN, a baseline of the CIG-RL paper's Table III (env1: SR 86.4 %, MTD 98.4;
env2: 82.8 % / 104.3).

Method card.  What the sources say (the CIG-RL paper, Sec. II
and Table III; the AGDC abstract): a self-feedback module, plugged into DQN, PPO and DDPG, detects the
goal from the agent's own particle-filter belief and ends the episode itself ("cessation") when the
parameter std, sqrt(diag Cov(theta)), falls below a threshold zeta; random (epsilon-greedy for the
DQN) exploration; the CIG-RL paper credits it with "adopt[ing] the convergence of the particle
filter to effectively determine search termination".  Shi's public environment (GitHub
Shi-YiWei/Source-Term-Estimation-for-RL) shows a heading action in [-pi, pi] and the reward -1 per
step, +100 when the spread sqrt(tr Cov(x, y)) < 0.2.  The agent code, zeta, the network sizes and
the hyperparameters are NOT public.  What we chose, and why:

* **Goal detection and cessation** (``GoalDetector``): the goal is detected when the belief's
  position spread sqrt(Cov_xx + Cov_yy) (``BeliefView.position_std``, m) is below zeta = 0.2 m, and
  the planner then returns ``planner.STOP`` (the runner's generic cessation: no move, the estimate of
  that belief is scored, reason ``"stopped"``).  Why this statistic: it bounds both diagonal stds
  (each sqrt(Cov_ii) <= sqrt(tr)), so it is the paper's per-parameter test on (x, y) made one number,
  and it is the spread Shi's environment rewards; q is left out, its std is in mg/s and the scored
  estimate is (x, y).  Why 0.2 m: Shi's environment treats that spread as the goal, and it is twice
  the runner's own stop rule (sqrt(tr) < 0.1 m), so AGDC ends a search when its belief is "good
  enough" by its own criterion, before the runner's rule would (the runner's rule still applies
  first at every decision, as for every planner).  The detector is a rule, not a learned output:
  the paper describes the module as a threshold test that generates the cessation signal, plugged
  into three learners unchanged, which a fourth output of a Q-network would not be.  ``zeta_<x>``
  varies it; ``no_cessation`` (zeta = 0) is the DQN without the module.
* **Training**: the same detector ends training episodes (``STEEnv(cessation=...)``, checked where
  the runner would ask the planner next), so the DQN learns the search whose end the module decides.
* **Reward** (``shi_reward``): Shi's, as far as the public environment shows it: -1 per step (a move
  or a refused move out of the area: both spend a step), +100 instead at the step whose belief
  reaches the goal (the detector fires, or the runner's stricter rule, which implies it).  The reward
  sees no truth (a self-feedback signal: the point of the method); the training log's ``success``
  still scores the estimate against the truth (3 m).  ``cig_reward`` uses the shared CIG-RL reward
  instead (``common/rewards.py``, as PC-DQN), for a comparison of methods rather than rewards.
* **Learner**: stable-baselines3's DQN with PC-DQN's settings (FC 256 -> 64, the CIG-RL Table II
  size, so the learned baselines differ in method rather than capacity; lr 1e-4, a gradient step
  every 4 env steps, target copy every 1,000 env steps, epsilon 1 -> 0.05 over the first 10 % of
  training: the random exploration the paper names).  Why DQN: the first of the paper's three
  learners, and the one the CIG-RL paper's comparison names with random exploration.
* **Actions**: ``DiscreteHeadings(8)`` (Shi's continuous heading discretised for the DQN, as for
  PC-DQN; ``headings_<n>``).
* **State** (``encoder="mean_std"``): the belief's weighted mean and std of (x, y, q), normalised,
  and the agent position (8 inputs): the moments the module reads, so the policy sees how far the
  belief is from its goal; AGDC's own state is not public.

Variants: ``default``; ``no_cessation`` (zeta 0: never stops itself); ``cig_reward`` (the shared
CIG-RL extrinsic reward); ``zeta_<x>`` (m); ``headings_<n>``; composable with ``+``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..belief.view import BeliefView
from ..planner import STOP, Observation, Stop
from .common.dqn import DQNPlanner, DQNSettings, check_dqn_config
from .common.rewards import RewardConfig

if TYPE_CHECKING:
    import gymnasium as gym

    from .common.env import STEEnv


@dataclass(frozen=True)
class GoalDetector:
    """AGDC's goal detection: True when sqrt(Cov_xx + Cov_yy) of the belief (m) is below ``zeta`` (m);
    never when ``zeta`` is 0.  Picklable (it travels with the training env)."""

    zeta: float

    def __call__(self, belief: BeliefView) -> bool:
        return self.zeta > 0 and belief.position_std < self.zeta


@functools.cache
def _shi_reward_class() -> type[gym.Wrapper]:
    # Built on first use so that this module imports without gymnasium (like every agent module).
    import gymnasium as gym

    class ShiReward(gym.Wrapper):
        """Shi's reward on the training env: ``step_reward`` (-1) per step, ``goal_reward`` (+100)
        instead on the step that ends the episode with the goal reached (reason ``converged`` or
        ``stopped``); the env's own reward is discarded.  ``info`` is the env's, with ``reward_terms``
        replaced by this reward's (``step`` or ``goal``)."""

        def __init__(self, env: STEEnv, step_reward: float, goal_reward: float):
            super().__init__(env)
            self.step_reward, self.goal_reward = float(step_reward), float(goal_reward)

        def step(self, action):
            obs, _, terminated, truncated, info = self.env.step(action)
            goal = info["reason"] in ("converged", "stopped")
            info["reward_terms"] = {"goal": self.goal_reward} if goal else {"step": self.step_reward}
            return obs, self.goal_reward if goal else self.step_reward, terminated, truncated, info

    return ShiReward


def shi_reward(env: STEEnv, step_reward: float = -1.0, goal_reward: float = 100.0) -> gym.Wrapper:
    """``env`` wrapped with Shi's reward (see ``_shi_reward_class``; its ``unwrapped`` is ``env``)."""
    return _shi_reward_class()(env, step_reward, goal_reward)


@dataclass(frozen=True)
class GoalSettings:
    """AGDC's goal detection and Shi's reward: the first fields of ``AGDCConfig`` (a base of their own
    so that they stand before the DQN's, as in the manifests; ``common/dqn.py`` says why).

    Attributes:
        zeta: goal-detection threshold on sqrt(tr Cov(x, y)) of the belief, m; 0 switches the
            cessation off (``no_cessation``).
        shi_reward: train on Shi's reward (``step_reward`` per step, ``goal_reward`` at the goal);
            False: the env's reward of ``reward`` (the shared CIG-RL reward, ``cig_reward``).
        step_reward, goal_reward: Shi's -1 per step and +100 at the goal.
    """

    zeta: float = 0.2
    shi_reward: bool = True
    step_reward: float = -1.0
    goal_reward: float = 100.0


@dataclass(frozen=True)
class AGDCConfig(DQNSettings, GoalSettings):
    """Hyperparameters of AGDC on a DQN (none is public but Shi's reward; the module docstring says
    where each comes from).

    Fields in order: ``GoalSettings``'s (``zeta``, ``shi_reward``, ``step_reward``, ``goal_reward``),
    the DQN learner's (``common.dqn.DQNSettings``: PC-DQN's values), then these.

    Attributes:
        encoder: belief encoder (``mean_std``: mean and std of x, y, q and the position; 8 inputs).
        reward: the training env's reward pieces.  With Shi's reward only their area rule counts
            (a refused move stays in the episode), so I(p_{t+1}) is off by default (not computed
            only to be replaced); ``cig_reward`` switches it back on.
    """

    encoder: str = "mean_std"
    reward: RewardConfig = field(default_factory=lambda: RewardConfig(information=False))

    def __post_init__(self) -> None:
        if not (isinstance(self.zeta, int | float) and math.isfinite(self.zeta) and self.zeta >= 0):
            raise ValueError(f"zeta={self.zeta!r} must be a finite number >= 0 (m; 0: no cessation)")
        check_dqn_config(self)


class AGDC(DQNPlanner):
    """The AGDC planner: ``STOP`` when its goal detector fires on the belief, else the trained DQN's
    greedy heading."""

    name = "agdc"
    config_class = AGDCConfig
    VARIANTS = {
        "default": {},
        "no_cessation": {"zeta": 0.0},
        "cig_reward": {"shi_reward": False, "reward": {"information": True}},
        # Shi's env's boundary rule (STE_Env_discrete/PlumeModelEnv.py): the position clipped at the edge,
        # the move counting, no border penalty (Shi's -1 per step is all a clipped move pays).
        "shi_env": {"env_rules": {"boundary": "clip"}},
    }
    PARAMETRIC_VARIANTS = {"zeta": ("zeta",), "headings": ("n_headings",)}
    cfg: AGDCConfig

    def detector(self) -> GoalDetector:
        """The goal detector of the config (the same one in training and evaluation)."""
        return GoalDetector(float(self.cfg.zeta))

    def make_env(self, env_spec, seed: int) -> gym.Env:
        from .common.env import STEEnv

        cfg = self.cfg
        env = STEEnv(env_spec, self.make_encoder(), self.reward_config(), seed, actions=self.actions(),
                     cessation=self.detector())
        return shi_reward(env, cfg.step_reward, cfg.goal_reward) if cfg.shi_reward else env

    def act(self, obs: Observation) -> float | Stop:
        if self.detector()(obs.belief):
            return STOP  # the module's cessation: the runner scores this belief's estimate
        return super().act(obs)
