"""CIG-RL's imitation arm and its DAgger control (``imitation.py``): labelled variants, NOT the paper's method.

* ``ImitationSAC`` (variant ``imitate<w>``): ``CuriositySAC`` whose every stored transition carries the
  Infotaxis heading of its state (``ExpertReplayBuffer``), whose warm-up acts with Infotaxis, and whose
  actor's update gains the term ``w * mean|Q(s, pi(s))| * L_imit`` through a step pre-hook of the
  actor's optimiser (``_imitation_pre_step``; SB3's ``SAC.train`` and the lean step run unchanged).
  ``ent_coef_max`` (variant ``alpha_max<x>``; ``CuriositySAC``'s) caps SAC's tuned entropy coefficient alpha.
* ``BehaviourCloningSAC`` (variant ``dagger``): the same rollout and labels, the actor trained by
  behaviour cloning of the labels alone (no critic, no entropy tuning, no curiosity).

Curiosity and decoupled sampling are ``CuriositySAC``'s (``sac.py``), unchanged.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import torch as th

from .imitation import expert_heading, heading_to_action, imitation_loss
from .sac import CuriosityReplayBuffer, CuriositySAC


class ExpertReplayBuffer(CuriosityReplayBuffer):
    """``CuriosityReplayBuffer`` with an expert heading per stored transition (one env only):
    ``expert_headings`` (buffer_size,) float32, NaN where none; ``add`` stores ``pending_expert_heading``
    beside the transition; every ``sample`` remembers its rows in ``last_batch_inds``
    (``expert_headings[last_batch_inds]`` are the batch's labels).  Both are saved with the buffer's data.

    Raises:
        ValueError: more than one env (``n_envs`` > 1).
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if self.n_envs != 1:
            raise ValueError(f"expert labels need one training env, not {self.n_envs}")
        self.expert_headings = np.full(self.buffer_size, np.nan, dtype=np.float32)
        self.pending_expert_heading = float("nan")
        self.last_batch_inds: np.ndarray | None = None

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        self.expert_headings[self.pos] = self.pending_expert_heading  # pos: the row super().add fills
        self.pending_expert_heading = float("nan")
        super().add(obs, next_obs, action, reward, done, infos)

    def _get_samples(self, batch_inds, env=None):
        self.last_batch_inds = batch_inds
        return super()._get_samples(batch_inds, env=env)


class ImitationSAC(CuriositySAC):
    """``CuriositySAC`` plus imitation of Infotaxis (``imitation.py``).  Extra arguments (keyword, with
    defaults so SB3's ``load`` can rebuild the object before restoring its saved attributes):

    Args:
        imitation_weight: w of the imitation term; > 0 (checked in ``_setup_model``, which loading runs
            after restoring the saved value).
        Every other argument (``ent_coef_max``, the cap on alpha this arm needs, among them) goes to
        ``CuriositySAC``.
    """

    checkpoint_classes: ClassVar[dict] = {"replay_buffer_class": ExpertReplayBuffer}

    def __init__(self, policy="MlpPolicy", env=None, *, imitation_weight: float = 0.0, **kwargs):
        if not (math.isfinite(imitation_weight) and imitation_weight >= 0):
            raise ValueError(f"imitation_weight={imitation_weight!r} must be a finite number > 0")
        self.imitation_weight = float(imitation_weight)
        self._expert = None
        kwargs.setdefault("replay_buffer_class", ExpertReplayBuffer)
        super().__init__(policy, env, **kwargs)

    # ---- construction / persistence -------------------------------------------------------------
    def _setup_model(self) -> None:
        # Checked here, not in __init__: SB3's ``load`` builds the object with the default arguments and
        # restores the saved attributes (imitation_weight among them) before it calls this.
        if not self.imitation_weight > 0:
            raise ValueError(f"{type(self).__name__} needs the Infotaxis labels: set imitation_weight > 0")
        super()._setup_model()
        self._imitation_hook = self.actor.optimizer.register_step_pre_hook(self._imitation_pre_step)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_imitation_hook", "_expert"]

    # ---- the imitation term in the actor's update -----------------------------------------------
    def _imitation_pre_step(self, optimizer, args, kwargs) -> None:
        """``actor.optimizer``'s step pre-hook (torch's ``register_step_pre_hook``): adds the gradient of
        ``w * mean|Q(s, pi(s))| * L_imit`` (``imitation.py``; Q's scale detached) on the minibatch SAC's
        ``train`` just drew, to the actor's gradients of SAC's own loss, before the one Adam step takes
        both.  SB3's ``SAC.train`` (or the lean step) runs unchanged: this is the one place the term
        enters the update.  a is a fresh reparameterised draw of the actor on s_t (SB3 keeps its own
        draw local to ``train``)."""
        buf = self.replay_buffer
        obs = buf.last_samples.observations
        labels = th.as_tensor(buf.expert_headings[buf.last_batch_inds], device=self.device)
        actions_pi, _ = self.actor.action_log_prob(obs)
        l_imit = imitation_loss(actions_pi, labels)
        with th.no_grad():
            q_scale = th.min(th.cat(self.critic(obs, actions_pi), dim=1), dim=1).values.abs().mean()
        (self.imitation_weight * q_scale * l_imit).backward(inputs=list(self.actor.parameters()))
        self.logger.record("train/imitation_loss", float(l_imit.detach()))

    # ---- acting during training ----------------------------------------------------------------
    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        """``CuriositySAC._sample_action`` after labelling the state with Infotaxis's heading
        (``_label_expert_heading``); a warm-up step takes that heading instead of a uniform action."""
        heading = self._label_expert_heading()
        if self.num_timesteps < learning_starts and not (self.use_sde and self.use_sde_at_warmup):
            action = np.array([[heading_to_action(heading)]], dtype=np.float32)
            return action, action
        return super()._sample_action(learning_starts, action_noise, n_envs)

    def _label_expert_heading(self) -> float:
        """The Infotaxis heading on the training env's current state (the state of ``_last_obs``), set
        as the buffer's pending label of the transition about to be stored (``imitation.py``).  One
        training env only: ``ExpertReplayBuffer`` refuses more when the model is set up."""
        if getattr(self, "_expert", None) is None:  # built lazily: a loaded model has none yet
            from ...registry import make_planner  # another planner: through the registry, never imported

            seq = np.random.SeedSequence(self.seed or 0, spawn_key=(0x1417,))
            self._expert = (make_planner("infotaxis"), np.random.default_rng(seq))
        expert, rng = self._expert
        heading = expert_heading(self.env.get_attr("unwrapped")[0], expert, rng)
        self.replay_buffer.pending_expert_heading = heading
        return heading


class BehaviourCloningSAC(ImitationSAC):
    """The imitation arm's DAgger control (``imitation.py``; variant ``dagger``): the same rollout as
    ``ImitationSAC`` (the Infotaxis label of every state the learner visits, the expert warm-up, the
    actor's own stochastic actions after it), but the update is behaviour cloning of those labels
    alone: no critic, no entropy tuning, no curiosity.  Its actor is what a supervised clone of
    Infotaxis learns from the same data, beside which the arm's SAC update is judged.  The critics
    exist (SB3 builds them) but are never trained."""

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """``gradient_steps`` Adam steps of the actor on ``imitation_loss`` of its reparameterised draw
        on minibatches of the learner's own states, against the Infotaxis labels stored with them
        (``imitation.py``).  No critic, entropy or curiosity update: the buffer is sampled without its
        hooks, and the actor's imitation pre-hook does nothing here."""
        buf = self.replay_buffer
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer])
        hook, buf.on_sample = buf.on_sample, None  # curiosity is not trained here
        try:
            losses = []
            for _ in range(gradient_steps):
                data = buf.sample(batch_size, env=self._vec_normalize_env)
                labels = th.as_tensor(buf.expert_headings[buf.last_batch_inds], device=self.device)
                actions_pi, _ = self.actor.action_log_prob(data.observations)
                loss = imitation_loss(actions_pi, labels)
                self.actor.optimizer.zero_grad()
                loss.backward()
                self.actor.optimizer.step()
                losses.append(float(loss.detach()))
        finally:
            buf.on_sample = hook
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/imitation_loss", float(np.mean(losses)))

    def _imitation_pre_step(self, optimizer, args, kwargs) -> None:
        """Nothing: the control's actor loss is the imitation loss alone (``train``), not a term added
        to SAC's."""

    def q_range(self) -> tuple[float, float]:
        """NaN, NaN: the control's critic is never trained."""
        return float("nan"), float("nan")
