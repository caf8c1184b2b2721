"""Masking the headings whose move would leave the search area, for the discrete-heading (DQN) agents.

The training protocol (``docs/learned_planners.md``, section 1): a DQN agent chooses only among the
headings that stay inside the area, when it explores (a uniform draw over those headings) and when it
acts greedily (the arg-max of Q over those headings), in training and in evaluation alike.  So under the
"clip" boundary rule it never reaches a clipped move, and the boundary rule stops shaping its Q-values.

The test of a heading is the runner's, bit for bit: ``task.contains(*task.next_position(position, h))``
for h = 2 pi k / n (``actions.DiscreteHeadings``).  When no heading stays inside (an area narrower than
one step: never in the suite's envs) nothing is masked, and the boundary rule applies as without the
mask.

``MaskedDQN`` (built on first use, so this module imports without torch) is SB3's DQN with those two
choices masked; ``mask_infeasible=False`` (what a model saved before the mask existed loads with) is
SB3's DQN unchanged.

Not masked: the TD target.  SB3's update takes max_a' Q_target(s', a') over every heading (the replay
buffer keeps no masks), so next to the edge the value of a heading the agent can never take there
enters the target.  Those Q-values are never fitted at such states, so the bias is that of any
untried action; masking the target too would need the masks in the buffer (not done).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .learner_model import LearnerModel


def feasible_heading_mask(task, position, n_headings: int) -> np.ndarray:
    """(n_headings,) bool: True where the move of heading 2 pi k / n_headings stays inside ``task``'s
    area; all True when none does (module docstring)."""
    mask = np.array([task.contains(*task.next_position(position, 2.0 * math.pi * k / n_headings))
                     for k in range(n_headings)], dtype=bool)
    return mask if mask.any() else np.ones(n_headings, dtype=bool)


def masked_argmax(q_values: np.ndarray, mask: np.ndarray) -> int:
    """The index of the largest of ``q_values`` (shape (n,)) where ``mask`` is True; the first on a tie,
    as ``np.argmax`` (and torch's arg-max in SB3's greedy action) chooses."""
    return int(np.argmax(np.where(mask, q_values, -np.inf)))


def env_masks(vec_env, n_headings: int) -> np.ndarray:
    """(n_envs, n_headings) bool: each training env's feasible headings at its current position
    (``agents/common/env.py``: ``task``, ``x``, ``y`` of the unwrapped env)."""
    return np.stack([feasible_heading_mask(e.task, (e.x, e.y), n_headings) for e in vec_env.get_attr("unwrapped")])


@functools.cache
def masked_dqn_class() -> type:
    """SB3's DQN with masked exploration and greedy actions (module docstring)."""
    import torch as th
    from stable_baselines3 import DQN

    class MaskedDQN(DQN, LearnerModel):
        """SB3's DQN whose rollout actions are masked to the feasible headings when ``mask_infeasible``:
        the warm-up's and epsilon's exploratory actions are drawn uniformly over them (with the action
        space's generator, which SB3 seeds), the greedy action is the arg-max of Q over them.  The update,
        the epsilon schedule and the epsilon draw (``np.random``, as SB3's) are DQN's."""

        def __init__(self, *args, mask_infeasible: bool = False, **kwargs):
            self.mask_infeasible = bool(mask_infeasible)
            super().__init__(*args, **kwargs)

        def greedy_masked(self, obs: np.ndarray, masks: np.ndarray) -> np.ndarray:
            """(n_envs,) greedy actions of the observations ``obs`` over ``masks`` (n_envs, n)."""
            with th.no_grad():
                q = self.q_net(th.as_tensor(np.asarray(obs), dtype=th.float32, device=self.device))
            q = q.cpu().numpy()
            return np.array([masked_argmax(q[i], masks[i]) for i in range(len(masks))])

        def explore_masked(self, masks: np.ndarray) -> np.ndarray:
            """(n_envs,) uniform draws over each env's feasible headings."""
            rng = self.action_space.np_random
            return np.array([rng.choice(np.flatnonzero(m)) for m in masks])

        def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
            if not getattr(self, "mask_infeasible", False):
                return super()._sample_action(learning_starts, action_noise, n_envs)
            masks = env_masks(self.env, int(self.action_space.n))
            if self.num_timesteps < learning_starts or np.random.rand() < self.exploration_rate:
                action = self.explore_masked(masks)
            else:
                action = self.greedy_masked(self._last_obs, masks)
            return action, action  # discrete: the buffer stores the action as taken

    return MaskedDQN


def __getattr__(name: str):
    # ``DQNPlanner.model_path`` names ``MaskedDQN`` here; it is built (and torch imported) on first access.
    if name == "MaskedDQN":
        return masked_dqn_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["env_masks", "feasible_heading_mask", "masked_argmax", "masked_dqn_class"]
