"""Action sets of learned planners: what the policy outputs and which heading (rad) it means.

One object serves the training env (``STEEnv``: its ``action_space`` and the move of ``step``) and the
evaluation planner (``SB3Planner.heading_of``), so both turn an action into the same heading.  Headings
follow the planner interface: radians, 0 = +x, pi/2 = +y; every move has the env's fixed step length.

* ``ContinuousHeading``: one value a in [-1, 1], heading a * pi (CIG-RL, paper Eq. 9; SAC, DDPG).
* ``DiscreteHeadings(n)``: action k in {0, ..., n-1}, heading 2 pi k / n (DQN-style agents; n = 4 is
  +x, +y, -x, -y, n = 8 adds the diagonals).

``nearest_feasible_heading`` (the evaluation option ``feasible``) turns a heading whose move would
leave the area into the closest heading in angle that stays inside.
``circular_mean_heading_action`` (the evaluation option ``action=circular_mean``) reads a squashed
Gaussian policy over ``ContinuousHeading`` by its mean heading on the circle.

Importable without gymnasium: the space is built only when ``space()`` is called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import TYPE_CHECKING, Protocol

import numpy as np

# Defined with the Task it tests (the planner layer), so a training-free planner can use it too.
from ...planner import FEASIBLE_GRID, FEASIBLE_TIE, FEASIBLE_TOL, nearest_feasible_heading  # noqa: F401

if TYPE_CHECKING:
    import gymnasium as gym


class HeadingActions(Protocol):
    """What an action set provides."""

    def space(self) -> gym.Space:
        """The gymnasium action space of the training env."""
        ...

    def heading(self, action) -> float:
        """The heading (rad) of one action (an array, tensor or number as the policy gives it)."""
        ...


@dataclass(frozen=True)
class ContinuousHeading:
    """a in [-1, 1] (clipped), heading a * pi."""

    def space(self) -> gym.Space:
        import gymnasium as gym

        return gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def heading(self, action) -> float:
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        return a * math.pi


@dataclass(frozen=True)
class DiscreteHeadings:
    """``n`` evenly spaced headings: action k means 2 pi k / n."""

    n: int = 8

    def __post_init__(self) -> None:
        if not (isinstance(self.n, int) and self.n >= 2):
            raise ValueError(f"DiscreteHeadings n={self.n!r} must be an integer >= 2")

    def space(self) -> gym.Space:
        import gymnasium as gym

        return gym.spaces.Discrete(self.n)

    def heading(self, action) -> float:
        k = int(np.asarray(action).reshape(-1)[0])
        if not 0 <= k < self.n:
            raise ValueError(f"action {k} is not one of the {self.n} headings (0..{self.n - 1})")
        return 2.0 * math.pi * k / self.n


#: Standard-normal quantiles at the midpoints of ``CIRCULAR_NODES`` equal-probability bins: the
#: expectations of ``circular_mean_heading_action`` are means over them.  Chosen over Gauss-Hermite
#: quadrature because the integrand saturates (tanh) and wraps (a = +-1): Gauss-Hermite with 64 nodes
#: was off by up to 0.14 rad at std = 5 against 8e6-sample Monte Carlo, these within 1e-3 rad.
CIRCULAR_NODES = 512
_QUANTILES = np.array([NormalDist().inv_cdf((k + 0.5) / CIRCULAR_NODES) for k in range(CIRCULAR_NODES)])


def circular_mean_heading_action(mean: float, std: float) -> float:
    """The ``ContinuousHeading`` action whose heading is the circular mean of pi * tanh(mean + std z),
    z ~ N(0, 1): atan2(E sin theta, E cos theta) / pi, in (-1, 1].

    Why: a = -1 and a = +1 are the same heading (-x), so a policy that puts its mass near both ends
    has its mode tanh(mean) near 0, the opposite heading (+x); the circular mean points where the
    mass is.  The expectations are means over ``_QUANTILES``.  When the mean resultant length is
    below 1e-6 (no preferred heading) it returns the mode tanh(mean).

    Args:
        mean, std: the pre-squash Gaussian's mean and standard deviation (std >= 0).
    """
    if not (math.isfinite(mean) and math.isfinite(std) and std >= 0):
        raise ValueError(f"circular mean of a Gaussian with mean={mean!r}, std={std!r}: need finite mean, std >= 0")
    theta = math.pi * np.tanh(mean + std * _QUANTILES)
    c, s = float(np.cos(theta).mean()), float(np.sin(theta).mean())
    if math.hypot(c, s) < 1e-6:
        return math.tanh(mean)
    a = math.atan2(s, c) / math.pi
    return 1.0 if a <= -1.0 else a  # atan2 gives (-pi, pi]; -1 and +1 are one heading
