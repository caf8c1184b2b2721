"""What ste-bench reads from an agent's SB3 model class beyond SB3's own API, declared once with its defaults.

An agent's model class (``MaskedDQN``, ``RecurrentDDPG``, ``CuriositySAC``, ...) derives from
``LearnerModel`` next to its SB3 base and overrides what it provides; a plain SB3 class (an agent whose
``model_path`` is ``stable_baselines3:DQN``) gets these defaults.  Nothing is found by probing for
attributes: ``SB3Planner.checkpoint_objects`` and the training log (``training.py``) call
``declared_by(model_class)`` and ``episode_log_values(model)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class EpisodeLogValues:
    """The model's own columns of one ``train_log.csv`` row (NaN: the model has no such quantity).

    Attributes:
        r_a, fwd, inv: CIG-RL's curiosity reward and its forward / inverse model losses, means over the
            minibatches since the previous episode ended (paper Eqs. 20-22).
        ent_coef: SAC's entropy coefficient alpha.
        q_min, q_max: min / max over the last minibatch of the twin critics' lower value.
    """

    r_a: float = math.nan
    fwd: float = math.nan
    inv: float = math.nan
    ent_coef: float = math.nan
    q_min: float = math.nan
    q_max: float = math.nan


class LearnerModel:
    """Mixin of an agent's SB3 model class: the model-side surface ste-bench reads, with defaults."""

    #: Classes a file of this model names by module path (SB3's ``custom_objects`` keys, e.g.
    #: ``"policy_class"``, ``"replay_buffer_class"``); loading takes them from here, so a checkpoint
    #: outlives a module move.
    checkpoint_classes: ClassVar[dict[str, type]] = {}
    #: Saved entries that loading leaves to the model to rebuild (passed as None, never unpickled).
    checkpoint_rebuilt: ClassVar[tuple[str, ...]] = ()

    def episode_log_values(self) -> EpisodeLogValues:
        """The model's columns of the training log at the end of an episode (called once per episode;
        a model that keeps running sums resets them here)."""
        return EpisodeLogValues()


def declared_by(model_class: type) -> tuple[dict[str, type], tuple[str, ...]]:
    """(``checkpoint_classes``, ``checkpoint_rebuilt``) of ``model_class``; empty for a plain SB3 class."""
    if isinstance(model_class, type) and issubclass(model_class, LearnerModel):
        return dict(model_class.checkpoint_classes), tuple(model_class.checkpoint_rebuilt)
    return {}, ()


def episode_log_values(model) -> EpisodeLogValues:
    """``model.episode_log_values()`` for a ``LearnerModel``; all NaN for a plain SB3 model."""
    return model.episode_log_values() if isinstance(model, LearnerModel) else EpisodeLogValues()
