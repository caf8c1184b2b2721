"""AID-RL: information-directed exploration for RL source search (Li, Chen, Yang, Yan, Neurocomputing
2023, doi 10.1016/j.neucom.2023.126281), a baseline of the CIG-RL paper's Table III (env1: SR 73.9 %,
MTD 120.4; env2: 63.4 % / 138.2).

Method card.  Sources (no public code): the paper's outline and the CIG-RL paper (Sec. II, V-A,
Table III): Q-learning whose exploration is Entrotaxis in place of epsilon-random actions, with a
greedy exploitation drive toward high-concentration readings; a particle filter for the estimate.  The
CIG-RL paper: it "combines greedy exploitation toward high-concentration regions with
information-directed exploration", and "its concentration-based exploitation can make the policy
vulnerable to spurious high-concentration measurements in highly noisy environments".  The formulas,
the state, the action count, the episode rules and the hyperparameters are NOT public.  Per aspect:
what the sources do (**Public**), what this code does (**Ours**), and **Why**.

* **State**
    - **Public**: not public.
    - **Ours** (``encoder="gmm"``): CIG-RL's GMM belief state (3 components of (x, y, q), the particle
      mean, the agent position; 26 inputs).
    - **Why**: the modes of the belief are where its information-directed exploration and its
      concentration drive send the agent, and with CIG-RL's state the two differ in exploration and
      reward rather than in what the policy sees.
* **Actions**
    - **Public**: not public (Q-learning: a discrete set).
    - **Ours**: ``DiscreteHeadings(8)`` at the env's fixed 2 m step (``headings_<n>``); Entrotaxis
      scores the same headings.
    - **Why**: 8 as for PC-DQN (its card says why); one set for the Q-network and the explorer, so
      every exploratory action is one the Q-network learns a value for.
* **Reward**
    - **Public**: a greedy drive toward high-concentration readings; the formula is not public.
    - **Ours**: the shared CIG-RL extrinsic reward (``common/rewards.py``, ``aligned_shared_reward``,
      as PC-DQN: 30 I(p_{t+1}) minus the variance-weighted distance, +10 on a successful convergence,
      -5 for a move out of the area; ``mi_x<k>`` weights I by k, ``mi_x1`` is Eq. 19 as written) plus
      the drive (``HighReadingDrive``): ``drive`` = 0.5 on each step
      whose reading exceeds every earlier reading of the episode.  ``drive_<x>`` varies it,
      ``no_drive`` removes it.
    - **Why**: the shared reward, the paper's being unknown, so the learned baselines differ in method.
      A new-maximum bonus is the concentration-seeking reward of the same literature (MVG-RDDPG's
      +0.1), what a greedy Q-learner exploits by moving up the concentration, and it responds to a
      spurious noisy spike exactly as the CIG-RL paper says AID-RL does.  0.5 is of the size of one
      step of the shared reward (0.2-0.9 for the weighted distance term, 0.05-0.10 nats for I), so it
      shapes the policy, and well below the +10 of a success, so it never outweighs finishing.
    - **Audit** (docs/learned_planners.md, section 3): with I at weight 1 this
      reward pays ``head_to_estimate`` more than Infotaxis (discounted, env1 -30.2 [-37.2, -23.6],
      env2 -27.4 [-33.1, -21.9]); the drive does not change the order.  The reward is not public, so
      the weight of I is open: at 10 they do not separate (env1 -3.8 [-16.0, +7.6], env2 +4.8
      [-4.4, +13.9]); at 30 Infotaxis out-scores ``head_to_estimate`` (env1 +54.8 [+27.8, +82.2],
      env2 +76.4 [+53.3, +98.3]), which out-scores random (+248.0, +200.3), so 30 is the default,
      chosen on the audit's validation scenarios.
* **Goal test**
    - **Public**: not public; the CIG-RL paper (Sec. V-A) ends every algorithm's episode at 300 steps
      or a particle-filter std below 0.1, success within 3 m in training and 1 m in evaluation.
    - **Ours**: none of its own.  Training: the env's rule (sqrt(tr Cov(x, y)) < 0.1 m, +10 within
      the 3 m training radius; or 300 steps).  Evaluation: the runner's (``converged``, success within
      1 m).
    - **Why**: the paper's rules, read as PC-DQN's card says; one rule for every row of a table.
* **Boundary rule**
    - **Public**: not public.
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``, ``common/env_rules.py``):
      the position is clipped at the edge and the move counts, in training and in evaluation (the
      checkpoint is scored under the rule it trained with); the training env pays the agent's
      boundary penalty (-5) on such a move.  With the heading mask (Exploration) the agent never makes one.
      Entrotaxis's exploratory actions exclude such moves already; the mask covers the greedy ones.
    - **Why**: as PC-DQN's (``pc_dqn.py``): one rule for training and evaluation, the public codes'.
* **Exploration** (the method)
    - **Public**: Entrotaxis in place of epsilon-random actions; when to explore is not public.
    - **Ours** (``EntrotaxisDQN``, SB3's DQN changed only in how an exploratory action is chosen):
      where SB3 takes a uniform random action (every warm-up step, 5,000 env steps at ``short``, and
      afterwards with probability epsilon, 1 -> 0.05 over the first 50,000 env steps at every profile,
      the training protocol; 10 % of the run for checkpoints trained before), AID-RL takes the Entrotaxis
      action: the heading whose next reading has the largest predictive entropy H(Z) under the belief
      (Hutchinson et al. 2018), from the suite's Entrotaxis planner (``baselines/entrotaxis.py``: H(Z)
      on the decision's reading grid, ``belief/information.py``; the candidate rule of
      ``baselines/greedy.py``, ties broken by a seeded rng) on the training env's current belief
      (``STEEnv.planner_observation``).  The greedy Q action, in training and in evaluation, is taken
      over the headings that stay inside (``mask_infeasible``, ``common/masking.py``).
      ``uniform_explore`` restores the (masked) uniform random action.
    - **Why**: the method's exploration, on SB3's schedule (when to explore is not public, so the
      DQN baselines share it); reusing the suite's Entrotaxis makes the explorer the planner that
      Table III scores.
* **Learner**: stable-baselines3's DQN (``EntrotaxisDQN`` above).  Why a DQN for "Q-learning": the
  state is a continuous belief, so tabular Q-learning does not apply; DQN is Q-learning with a function
  approximator (the same Bellman target, greedy exploitation), and with PC-DQN's and AGDC's settings
  (FC 256 -> 64, lr 1e-4, a gradient step every 4 env steps, target copy every 1,000 env steps) the
  three DQN baselines differ only in method.

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of its 8 headings, the expected information of
      the next reading there divided by the largest, I(p_k) / I_max (Infotaxis's kernels and reading grid,
      ``common/information_state.py``; 0 for a move that leaves the area), and I_max / log 50: 9 more
      inputs (26 -> 35).  Reward, learner, exploration and episode rules are unchanged, so the reward
      audit stands.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants: ``default``; ``info_obs`` (the information state above); ``uniform_explore`` (SB3's random
exploration); ``no_drive``; ``drive_<x>``; ``mi_x<k>`` (I weighted k in place of 30); ``headings_<n>``;
composable with ``+``.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets the penalty;
  scored under ``out_of_area``) and no heading mask.
* The weight of I was 1 (Eq. 19 as written) until the reward audit chose 30; that reading is the
  labelled variant ``mi_x1``, its checkpoints relabelled, not retrained (``scripts/relabel_training.py``).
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
from .common.masking import env_masks, masked_dqn_class
from .common.rewards import RewardConfig, aligned_shared_reward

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
    class EntrotaxisDQN(masked_dqn_class()):
        """SB3's DQN whose exploratory actions (the warm-up's, and epsilon's afterwards) are Entrotaxis
        actions on the training env's belief (``entrotaxis_action``, which only picks headings that stay
        inside) when ``explore="entrotaxis"``; the update and the schedule are DQN's, the greedy action
        ``MaskedDQN``'s (over the feasible headings when ``mask_infeasible``).  The epsilon draw is SB3's
        own (``np.random``, seeded by SB3); Entrotaxis's ties use a generator seeded from the model seed."""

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
            elif getattr(self, "mask_infeasible", False):
                action = self.greedy_masked(self._last_obs, env_masks(self.env, int(self.action_space.n)))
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
        reward: the training env's reward pieces (the shared extrinsic reward,
            ``rewards.aligned_shared_reward``: I weighted 30; the drive is added).
    """

    encoder: str = "gmm"
    gmm_components: int = 3
    gmm_iters: int = 5
    reward: RewardConfig = field(default_factory=aligned_shared_reward)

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
    VARIANTS = {"default": {}, "uniform_explore": {"explore": "uniform"}, "no_drive": {"drive": 0.0},
                "info_obs": {"info_obs": True}}  # info_obs: not the paper's state (method card)
    PARAMETRIC_VARIANTS = {"drive": ("drive",), "headings": ("n_headings",),
                           "mi_x<x>": ("reward", "information_weight")}
    model_path = "ste_bench.agents.aid_rl:EntrotaxisDQN"
    cfg: AIDRLConfig

    def make_env(self, env_spec, seed: int) -> gym.Env:
        env = super().make_env(env_spec, seed)
        return high_reading_drive(env, self.cfg.drive) if self.cfg.drive > 0 else env

    def build_model(self, vec_env, profile, seed: int):
        return build_dqn(self.model_class, self.cfg, vec_env, profile, seed, explore=self.cfg.explore)
