"""The curiosity module's hyperparameters, importable without torch (configs, manifests, CLI)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar

from ...config_records import recorded_field

INVERSE_TARGETS = ("action", "cos_sin")


@dataclass(frozen=True)
class CuriosityConfig:
    """Hyperparameters of the curiosity module (Table II where the paper gives them).

    Attributes:
        enabled: False turns the module off (the "w/o curiosity" ablations).
        eta: weight of r_a in the critic's reward r_e + eta * r_a (Eq. 21; Table II: 5).
        eps: weight of the inverse loss in L_c (Table II: 0.8).
        lr: learning rate of the curiosity networks (Table II: 5e-5).
        decoupled: True (CIG-RL): r_a is computed at update time on the sampled batch and never
            stored; False (the "w/o decoupled sampling" ablation): r_a is computed when the
            transition is collected and stored in the replay buffer with r_e.
        feature_dim, hidden: latent size and hidden width of the three MLPs (not given in the paper).

    Fixes studied for CIG-RL (each off by default: the module as trained so far, bit for bit; all three
    on is the ``curiosity_fixed`` variant; recorded in manifests only when set):

        inverse_target: what the inverse model predicts.  ``"action"`` (default, Pathak's form): a,
            through a tanh.  ``"cos_sin"``: (cos(a pi), sin(a pi)) of the heading a pi, with a linear
            output and an MSE on those 2 values.  Why: a = -1 and a = +1 are the same heading, so
            regressing a is ill-posed near the back of the circle (two targets for one change of
            belief) and the tanh saturates right there; the unit-circle target is continuous.  Needs
            the 1-d heading action (CIG-RL's ``ContinuousHeading``).
        stop_gradient_target: detach phi(b_{t+1}), the forward model's target, in L_fwd.  Why:
            without it L_fwd also pulls phi(b_{t+1}) towards the prediction, and the cheapest way to
            lower L_fwd (and r_a) is to shrink the latent; then only the inverse loss holds phi up.
        normalise_reward: divide r_a by a running scale of L_fwd (an exponential moving average of
            the batch mean, decay ``REWARD_NORM_DECAY`` = 0.99, set to the first batch's mean; a buffer
            of the module, so it is saved with the model).  Why: r_a is a squared distance in a latent
            whose size drifts (it shrinks as phi trains), so a fixed eta means ever less; normalised,
            eta * r_a stays eta times "as surprising as usual".
    """

    enabled: bool = True
    eta: float = 5.0
    eps: float = 0.8
    lr: float = 5e-5
    decoupled: bool = True
    feature_dim: int = 32
    hidden: int = 64
    inverse_target: str = recorded_field("action", omit_at_default=True)
    stop_gradient_target: bool = recorded_field(False, omit_at_default=True)
    normalise_reward: bool = recorded_field(False, omit_at_default=True)

    #: Decay of ``normalise_reward``'s moving average of the batch-mean L_fwd.
    REWARD_NORM_DECAY: ClassVar[float] = 0.99

    def __post_init__(self) -> None:
        # Written so that NaN fails every check (NaN compares false); inf is refused explicitly.
        if not 0.0 <= self.eps <= 1.0:
            raise ValueError(f"curiosity eps={self.eps} must lie in [0, 1]")
        if not (self.eta >= 0 and math.isfinite(self.eta)):
            raise ValueError(f"curiosity eta={self.eta} must be a finite number >= 0")
        if not (self.lr > 0 and math.isfinite(self.lr)):
            raise ValueError(f"curiosity lr={self.lr} must be a finite number > 0")
        if self.feature_dim < 1 or self.hidden < 1:
            raise ValueError(f"curiosity feature_dim={self.feature_dim} and hidden={self.hidden} must be >= 1")
        if self.inverse_target not in INVERSE_TARGETS:
            raise ValueError(f"curiosity inverse_target={self.inverse_target!r}: "
                             f"choose one of {', '.join(INVERSE_TARGETS)}")

    def to_dict(self) -> dict:
        return asdict(self)
