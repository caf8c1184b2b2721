"""The DQN learner of the discrete-heading planners (PC-DQN, GMM IG-RL, AGDC, AID-RL): its settings,
their checks, the SB3 model built from them, and the planner base that puts the three together.

Why one piece: the four DQN baselines of Table III share one learner on purpose (``pc_dqn.py``'s
method card says where each value comes from), so that their comparison is one of method (state,
reward, exploration, cessation) rather than of learner.  Written once, the setting cannot drift
between them, and an agent file keeps only what is its own::

    @dataclass(frozen=True)
    class MyConfig(DQNSettings):                    # n_headings, net_arch, ..., exploration_final_eps
        encoder: str = "mean_std"
        reward: RewardConfig = field(default_factory=RewardConfig)

        def __post_init__(self) -> None:
            check_dqn_config(self)                  # the DQN's ranges and check_learner_config's

    class MyAgent(DQNPlanner):                      # DiscreteHeadings(n_headings), SB3's DQN
        name = "my_agent"
        config_class = MyConfig

Field order: a dataclass lists its bases' fields before its own, the rightmost base's first, and that
order is the order of the config's manifest dict (``configs.config_to_dict``), to which committed
training folders are bound.  A config whose own fields stand before the DQN's in its manifests puts
them in a dataclass of their own, listed after ``DQNSettings`` among the bases (``AGDCConfig(DQNSettings,
GoalSettings)``: the goal settings, then the DQN's, then the config's own).

Importable without torch: ``build_dqn`` takes the model class (``SB3Planner.model_class`` imports it).

The training protocol is the default of every DQN agent: epsilon over 50,000 env steps at every
profile, the "clip" boundary rule in training and evaluation, and only the headings that stay inside
the area, exploring and greedy (``masking.py``).  Checkpoints trained before it rebuild their own
settings from their manifests (the fields' ``when_absent``, ``ste_bench/config_records.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...config_records import recorded_field
from .actions import DiscreteHeadings
from .configs import check_learner_config
from .env_rules import EnvRules
from .masking import feasible_heading_mask, masked_argmax
from .sb3_planner import SB3Planner

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

    from ...planner import Observation
    from .profiles import TrainingProfile


@dataclass(frozen=True)
class DQNSettings:
    """The DQN learner's settings, the first fields of a DQN planner's config (its base).

    The values are PC-DQN's (its method card): none is public, so SB3's DQN defaults are kept but for
    the target copy, and the network is the CIG-RL Table II size, so the learned baselines differ in
    method rather than capacity.  Buffer, batch and warm-up come from the training profile, as for
    every agent.

    Attributes:
        n_headings: discrete actions, evenly spaced headings (action k: 2 pi k / n rad); >= 2.
        net_arch: hidden layer widths of the Q-network (FC 256 -> 64).
        learning_rate, gamma, train_freq, gradient_steps: of SB3's DQN (its defaults: 1e-4, 0.99, a
            gradient step every 4 env steps).
        target_update_interval: env steps between copies of the target network; 1,000, not SB3's
            10,000 (a default for Atari's 10M steps: the ``short`` profile's 150,000 steps would copy
            it only 15 times).
        exploration_fraction, exploration_initial_eps, exploration_final_eps: the epsilon-greedy
            schedule, linear from initial to final (SB3's: 1.0 -> 0.05); epsilon is the probability of
            an exploratory action.  ``exploration_fraction`` (a share of the run's own budget, SB3's
            0.1) sets its length only when ``exploration_steps`` is 0: the schedule of the checkpoints
            trained before the training protocol.
        exploration_steps: env steps over which epsilon decays (50,000, the same at every profile: a
            third of ``short``; ``paper`` explores over its first ~170 of 80,000 episodes, as ``short``
            does); 0 = ``exploration_fraction`` of the run.
        env_rules: the training env's episode rules where they differ from the env preset's
            (``env_rules.py``): by default the "clip" boundary rule, which the checkpoint is also scored
            under (the protocol's one rule, docs/design.md section 4); a variant may set a convergence
            test and success radius of training too.
        mask_infeasible: choose only among the headings whose move stays inside the area, exploring and
            greedy, in training and evaluation (``masking.py``); True by default.
        info_obs: add each heading's expected information to the state (``information_state.py``; the
            ``info_obs`` variant); False by default, the method's own state.

    A manifest written before the training protocol has none of ``env_rules``, ``exploration_steps``,
    ``mask_infeasible`` and rebuilds the config it was trained with (fraction-based epsilon, the suite's
    boundary rule, no mask: their ``when_absent``, ``config_records``).
    """

    n_headings: int = 8
    net_arch: tuple[int, ...] = (256, 64)
    learning_rate: float = 1e-4
    gamma: float = 0.99
    train_freq: int = 4
    gradient_steps: int = 1
    target_update_interval: int = 1000
    exploration_fraction: float = 0.1
    exploration_initial_eps: float = 1.0
    exploration_final_eps: float = 0.05
    # A manifest from before the training protocol has none of these three keys: ``when_absent`` is
    # what it was trained with (``config_records``).
    env_rules: EnvRules = recorded_field(default_factory=lambda: EnvRules(boundary="clip"), when_absent=EnvRules)
    exploration_steps: int = recorded_field(50_000, when_absent=0)
    mask_infeasible: bool = recorded_field(True, when_absent=False)
    info_obs: bool = recorded_field(False, omit_at_default=True)  # added after checkpoints were committed


def check_dqn_config(cfg: Any) -> None:
    """The ranges of a DQN planner's config, for its ``__post_init__``: ``n_headings`` an integer >= 2,
    ``check_learner_config``'s (``net_arch``, ``learning_rate``, ``gamma``, ``encoder``), the update
    counts >= 1, ``exploration_steps`` an integer >= 0, ``exploration_fraction`` in (0, 1] and
    0 <= final <= initial eps <= 1.  Raises
    ValueError naming the field (the first bad one, in that order)."""
    if isinstance(cfg.n_headings, bool) or not (isinstance(cfg.n_headings, int) and cfg.n_headings >= 2):
        raise ValueError(f"n_headings={cfg.n_headings!r} must be an integer >= 2")
    check_learner_config(cfg)
    if cfg.train_freq < 1 or cfg.gradient_steps < 1 or cfg.target_update_interval < 1:
        raise ValueError(f"train_freq={cfg.train_freq}, gradient_steps={cfg.gradient_steps} and "
                         f"target_update_interval={cfg.target_update_interval} must be >= 1")
    if isinstance(cfg.exploration_steps, bool) or not (isinstance(cfg.exploration_steps, int)
                                                        and cfg.exploration_steps >= 0):
        raise ValueError(f"exploration_steps={cfg.exploration_steps!r} must be an integer >= 0 "
                         "(0: exploration_fraction of the run)")
    if not 0 < cfg.exploration_fraction <= 1:
        raise ValueError(f"exploration_fraction={cfg.exploration_fraction} must lie in (0, 1]")
    if not 0 <= cfg.exploration_final_eps <= cfg.exploration_initial_eps <= 1:
        raise ValueError(f"exploration eps must satisfy 0 <= final ({cfg.exploration_final_eps}) <= "
                         f"initial ({cfg.exploration_initial_eps}) <= 1")


def exploration_fraction(cfg: DQNSettings, profile: TrainingProfile) -> float:
    """SB3's ``exploration_fraction`` that makes epsilon decay over ``cfg.exploration_steps`` env steps
    (``cfg.exploration_fraction`` when that is 0).  Exact in env steps: a training (and its resumes)
    runs SB3 to ``profile.total_steps``, SB3's ``_total_timesteps`` (``training._learn``)."""
    if not cfg.exploration_steps:
        return cfg.exploration_fraction
    return min(1.0, cfg.exploration_steps / profile.total_steps)


def build_dqn(model_class: type[BaseAlgorithm], cfg: DQNSettings, vec_env: VecEnv, profile: TrainingProfile,
              seed: int, **extra: Any) -> BaseAlgorithm:
    """A fresh ``model_class`` (``masking.MaskedDQN`` or a subclass) on ``vec_env`` with ``cfg``'s learner
    settings and the profile's buffer, batch and warm-up; MLP policy, CPU, silent.  ``extra`` goes to
    the class as well (a subclass's own arguments, e.g. AID-RL's ``explore``)."""
    return model_class(
        "MlpPolicy", vec_env, learning_rate=cfg.learning_rate, buffer_size=profile.buffer_size,
        learning_starts=profile.learning_starts, batch_size=profile.batch_size, gamma=cfg.gamma,
        train_freq=cfg.train_freq, gradient_steps=cfg.gradient_steps,
        target_update_interval=cfg.target_update_interval, exploration_fraction=exploration_fraction(cfg, profile),
        exploration_initial_eps=cfg.exploration_initial_eps, exploration_final_eps=cfg.exploration_final_eps,
        policy_kwargs={"net_arch": list(cfg.net_arch)}, seed=seed, device="cpu", verbose=0,
        mask_infeasible=cfg.mask_infeasible, **extra,
    )


class DQNPlanner(SB3Planner):
    """The base of a DQN planner: ``DiscreteHeadings(cfg.n_headings)`` actions and SB3's DQN built by
    ``build_dqn`` (``config_class`` derives from ``DQNSettings``).  An agent with a DQN subclass sets
    ``model_path`` and, for the subclass's own arguments, overrides ``build_model`` with
    ``build_dqn(..., **extra)``.

    Args: ``SB3Planner``'s (``checkpoint``: a training folder or its model.zip, required to act;
    ``variant``: the training variant, a loaded checkpoint bringing its own; the evaluation options).
    """

    model_path = "ste_bench.agents.common.masking:MaskedDQN"
    cfg: DQNSettings

    def actions(self) -> DiscreteHeadings:
        return DiscreteHeadings(self.cfg.n_headings)

    def information_headings(self) -> np.ndarray:
        """The information state's candidates: the agent's own ``n_headings`` headings."""
        from .information_state import evenly_spaced_headings

        return evenly_spaced_headings(self.cfg.n_headings)

    def action_mask(self, obs: Observation) -> np.ndarray | None:
        """The feasible headings at ``obs.position`` when the config masks them (``masking.py``)."""
        if not self.cfg.mask_infeasible:
            return None
        return feasible_heading_mask(self.task, obs.position, self.cfg.n_headings)

    def policy_action(self, state: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The greedy heading index; over the feasible headings when ``mask`` is given."""
        if mask is None:
            return super().policy_action(state)
        import torch as th

        with th.no_grad():
            q = self.policy.q_net(th.as_tensor(state).unsqueeze(0)).cpu().numpy()[0]
        return np.array(masked_argmax(q, mask))

    def build_model(self, vec_env: VecEnv, profile: TrainingProfile, seed: int) -> BaseAlgorithm:
        return build_dqn(self.model_class, self.cfg, vec_env, profile, seed)


__all__ = ["DQNPlanner", "DQNSettings", "build_dqn", "check_dqn_config", "exploration_fraction"]
