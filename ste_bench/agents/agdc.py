"""AGDC: Autonomous Goal Detection and Cessation (Shi, Wen, Zhang, Zhang, Liu, Liu, AAAI-25,
arXiv 2409.09541) on a DQN, a baseline of the CIG-RL paper's Table III (env1: SR 86.4 %, MTD 98.4;
env2: 82.8 % / 104.3).

Method card.  Sources: the AGDC abstract, the CIG-RL paper (Sec. II, V-A, Table III) and Shi's public
environment (GitHub Shi-YiWei/Source-Term-Estimation-for-RL, ``STE_Env_discrete/PlumeModelEnv.py``;
``STE_Env_continous/PlumeModelEnv.py`` is the same env).  A self-feedback module, plugged into DQN,
PPO and DDPG, detects the goal from the agent's own particle-filter belief and ends the episode itself
("cessation") when the parameter std sqrt(diag Cov(theta)) falls below a threshold zeta; random
(epsilon-greedy for the DQN) exploration; the CIG-RL paper credits it with "adopt[ing] the convergence
of the particle filter to effectively determine search termination".  The agent code, zeta, the
network sizes and the hyperparameters are NOT public.  Two stored versions of Shi's discrete env file
differ; "Shi's env" below is the one that matches the continuous env (heading action, threshold 0.2,
no border penalty); the other is noted where it differs (4 axis moves, 700 particles, threshold 0.4, a
-50 border penalty).  Which one the paper trained on is not confirmed.  Per aspect: what the sources do
(**Public**), what this code does (**Ours**), and **Why**.

* **State**
    - **Public**: Shi's env observes the agent's position (x, y, z) only (the other version adds the
      current reading), with the source and the start fixed in the env; the paper's state is not public.
    - **Ours** (``encoder="mean_std"``): the belief's weighted mean and std of (x, y, q), normalised,
      and the agent position (8 inputs).
    - **Why**: our source is drawn anew each episode (TRAIN branch), so a position alone cannot tell a
      policy where the source is; the mean and std are the moments the goal detector reads, so the policy sees
      how far the belief is from its goal.
* **Actions**
    - **Public**: Shi's env: a heading in [-pi, pi] with a step of 1 (``speed``); the other version: 4
      axis moves.
    - **Ours**: ``DiscreteHeadings(8)`` at the suite's fixed 2 m step (``headings_<n>``).
    - **Why**: a DQN needs a discrete set: the continuous heading discretised as for PC-DQN (its card
      says why 8); the step is every planner's.
* **Reward**
    - **Public** (Shi's env): -1 per step, +100 instead at the step whose spread passes the goal test;
      it sees no truth.  A move clipped at the edge pays nothing more (the other version: -50).
    - **Ours** (``shi_reward``, the default): -1 per step (a move, a refused or a clipped move: each
      spends a step), +100 instead at the step whose belief reaches the goal (the detector fires, or
      the runner's stricter rule, which implies it).  The training log's ``success`` still scores the
      estimate against the truth (3 m).  ``cig_reward``: the shared CIG-RL reward (``common/rewards.py``,
      as PC-DQN).
    - **Why**: Shi's, as far as the public env shows it; a reward without the truth is a self-feedback
      signal, the point of the method.  ``cig_reward`` compares methods rather than rewards.
    - **Audit** (docs/learned_planners.md, section 3): Shi's reward ranks Infotaxis above
      ``head_to_estimate`` (discounted, env1 +31.6 [+16.3, +48.0], env2 +42.9) and that above random,
      as intended.
* **Goal test** (the method: ``GoalDetector``, goal detection and cessation)
    - **Public**: the paper: the parameter std sqrt(diag Cov(theta)) below zeta (not public).  Shi's
      env: sqrt(tr Cov(x, y)) < 0.2 in its length units, whose step is 1 (the other version: 0.4), the
      covariance of a resampled copy of the particles; the episode ends there or at the step limit,
      with no accuracy test.
    - **Ours**: the goal is detected when ``BeliefView.position_std`` = sqrt(Cov_xx + Cov_yy) (weighted,
      m) is below zeta = 0.2 m; the planner then returns ``planner.STOP`` (the runner's cessation: no
      move, the estimate of that belief scored, reason ``"stopped"``; success within 1 m).  The runner's
      own rule (sqrt(tr) < 0.1 m, ``converged``) still comes first at every decision.  The same
      detector ends training episodes (``STEEnv(cessation=...)``, checked where the runner would ask the
      planner next), so training ends at the first step with a spread below 0.2 m or at the step limit:
      Shi's end of an episode.  ``zeta_<x>`` varies it; ``no_cessation`` (zeta = 0) is the DQN alone.
    - **Why**: the statistic bounds both diagonal stds (each sqrt(Cov_ii) <= sqrt(tr)), so it is the
      paper's per-parameter test on (x, y) made one number, and it is Shi's spread; q is left out (its
      std is in mg/s and the scored estimate is (x, y)).  0.2 m is Shi's threshold and twice the
      runner's, so AGDC stops when its belief is "good enough" by its own criterion, before the runner
      would.  A rule, not a learned output: the paper's module is a threshold test plugged into three
      learners unchanged, which a fourth output of a Q-network would not be.
* **Boundary rule**
    - **Public**: Shi's env clips the position at the edge and the move counts, with no penalty (the
      other version: -50); the episode goes on.
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``, ``common/env_rules.py``):
      the position is clipped at the edge and the move counts, in training and in evaluation (the
      checkpoint is scored under the rule it trained with); such a move costs what every step costs
      (Shi's -1; Shi's reward replaces the env's -5).  With the heading mask (Exploration) the agent
      never makes one.
      ``shi_env`` is Shi's agent as its code has it: the same clip rule without the mask (a heading
      that gets clipped may be chosen) and epsilon over 10 % of the run.
    - **Why**: as PC-DQN's (``pc_dqn.py``): one rule for training and evaluation, Shi's own; the mask
      is ours (``shi_env`` measures what it changes).
* **Exploration**
    - **Public**: random exploration (the CIG-RL paper, Sec. I-II); the schedule is not public.
    - **Ours** (the training protocol, ``common/dqn.py``): SB3's DQN with uniform random actions for the
      profile's warm-up (``learning_starts``, 5,000 env steps at ``short``), then epsilon linear from
      1.0 to 0.05 over the first 50,000 env steps (``exploration_steps``, the same at every profile: a
      third of ``short``, about 170 episodes), 0.05 after; every exploratory and greedy action is drawn
      only from the headings that stay inside (``mask_infeasible``, ``common/masking.py``); greedy
      (masked) in evaluation, where the detector still stops.
    - **Why**: as PC-DQN's: the schedule is unknown.
* **Learner**: stable-baselines3's DQN with PC-DQN's settings (FC 256 -> 64, the CIG-RL Table II
  size, so the learned baselines differ in method rather than capacity; lr 1e-4, a gradient step
  every 4 env steps, target copy every 1,000 env steps, the epsilon schedule above: the random
  exploration the paper names).  Why DQN: the first of the paper's three learners, and the one the
  CIG-RL paper's comparison names with random exploration.

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of its 8 headings, the expected information of
      the next reading there divided by the largest, I(p_k) / I_max (Infotaxis's kernels and reading grid,
      ``common/information_state.py``; 0 for a move that leaves the area), and I_max / log 50: 9 more
      inputs (8 -> 17).  Reward, learner, exploration and episode rules are unchanged, so the reward audit
      stands. The goal detector still reads the belief only.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants: ``default``; ``info_obs`` (the information state above); ``no_cessation`` (zeta 0: never stops
itself); ``cig_reward`` (the shared CIG-RL extrinsic reward); ``shi_env`` (Shi's boundary rule: clip, no
penalty); ``zeta_<x>`` (m); ``headings_<n>``; composable with ``+``.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets the penalty;
  scored under ``out_of_area``), epsilon decayed over 10 % of the run (15,000 steps at ``short``) and no
  heading mask (the fields' ``when_absent``).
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
        "info_obs": {"info_obs": True},  # not Shi's state: each heading's expected information added
        "cig_reward": {"shi_reward": False, "reward": {"information": True}},
        # Shi's env's boundary rule (STE_Env_discrete/PlumeModelEnv.py): the position clipped at the edge,
        # the move counting, no border penalty (Shi's -1 per step is all a clipped move pays), and no
        # mask: Shi's agent may choose a heading that gets clipped.  Epsilon keeps the schedule the
        # committed shi_env folders trained with (10 % of the run; Shi's is not public), so they stay
        # bound to this variant.
        "shi_env": {"env_rules": {"boundary": "clip"}, "mask_infeasible": False, "exploration_steps": 0},
    }
    PARAMETRIC_VARIANTS = {"zeta": ("zeta",), "headings": ("n_headings",)}
    cfg: AGDCConfig

    def detector(self) -> GoalDetector:
        """The goal detector of the config (the same one in training and evaluation)."""
        return GoalDetector(float(self.cfg.zeta))

    def make_env(self, env_spec, seed: int) -> gym.Env:
        from .common.env import STEEnv

        cfg = self.cfg
        env = STEEnv(env_spec, self.state_encoder(), self.reward_config(), seed, actions=self.actions(),
                     cessation=self.detector())
        return shi_reward(env, cfg.step_reward, cfg.goal_reward) if cfg.shi_reward else env

    def act(self, obs: Observation) -> float | Stop:
        if self.detector()(obs.belief):
            return STOP  # the module's cessation: the runner scores this belief's estimate
        return super().act(obs)
