"""Imitation of Infotaxis for the CIG-RL study (docs/cig_rl_study.md): a labelled variant, NOT the paper's method.

Why it exists: a small MLP cloned from Infotaxis's choices on CIG-RL's own 26-value state reaches
84-92 % SR where the `short` SAC policies reach 39-59 %, so the state allows far more than SAC learns
at that budget.  This arm measures how much of that gap SAC closes when it is shown the expert.

What it does (``imitation_sac.ImitationSAC``, ``imitation_weight`` w > 0):

* **Labels on the learner's own states** (DAgger-style, not a fixed demonstration set): at every
  env step of training the Infotaxis heading h* on the training env's current belief is computed
  (``expert_heading``, the suite's Infotaxis with its default 4 headings, moves out of the area
  excluded, ties broken by a seeded rng) and stored beside the transition in the replay buffer
  (``imitation_sac.ExpertReplayBuffer.expert_headings``).  Cost: one Infotaxis decision per env step
  (0.6 ms, ``benchmarks/test_bench_training.py``).
* **Expert warm-up**: the uniform-random actions of SAC's warm-up (``learning_starts`` env steps) are
  replaced by the Infotaxis action, as AID-RL replaces its exploration by Entrotaxis.
* **Auxiliary loss** in the actor's update: ``w * mean|Q(s, pi(s))| * L_imit`` added to SAC's actor
  loss, with ``L_imit = mean(1 - cos(pi a - h*))`` over the batch (``imitation_loss``; a is a
  reparameterised draw of the actor on the batch, so the loss pulls the heading and keeps the spread
  small).  Scaling by the batch's mean |Q| (detached) makes w unit-free, as TD3+BC does: w = 1 weighs
  imitation like the critic's scale.  The cosine makes a = -1 and a = +1 (the same heading, pi) one
  target.  The term's gradient joins SAC's own actor gradient before the one Adam step, through a step
  pre-hook of the actor's optimiser (``imitation_sac.ImitationSAC._imitation_pre_step``); its draw is
  its own (SB3's ``SAC.train`` keeps its draw local), so a training now differs from one made when the
  update was a copy of ``SAC.train`` sharing that draw (the committed imitation checkpoints).

Evaluation is unchanged: the trained actor alone, without Infotaxis.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import torch as th

    from ..common.env import STEEnv


def expert_heading(env: STEEnv, expert, rng: np.random.Generator) -> float:
    """The Infotaxis heading (rad) in the training env's current state: ``expert`` (an ``Infotaxis``
    planner) reset on the env's task with ``rng`` and asked for its decision on
    ``env.planner_observation()``; the heading to the area's centre when every move leaves the area
    (Infotaxis's own rule)."""
    expert.reset(env.task, rng)
    return float(expert.act(env.planner_observation()))


def heading_to_action(heading: float) -> float:
    """The continuous action a in [-1, 1] whose heading a * pi is ``heading`` (rad): the heading wrapped
    to (-pi, pi], divided by pi (pi gives +1)."""
    wrapped = math.remainder(float(heading), 2.0 * math.pi)  # [-pi, pi]
    if wrapped == -math.pi:
        wrapped = math.pi
    return wrapped / math.pi


def imitation_loss(actions: th.Tensor, headings: th.Tensor) -> th.Tensor:
    """Mean of 1 - cos(pi a - h*) over the labelled rows (0 when none is labelled).

    Args:
        actions: (B, 1) SAC actions a in [-1, 1] (heading a * pi).
        headings: (B,) expert headings h* (rad); NaN marks a row without a label.
    Returns:
        A scalar tensor in [0, 2]; differentiable in ``actions``.
    """
    import torch as th

    mask = th.isfinite(headings)
    if not bool(mask.any()):
        return actions.sum() * 0.0
    a = actions.reshape(-1)[mask]
    return (1.0 - th.cos(math.pi * a - headings[mask])).mean()
