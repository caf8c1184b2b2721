"""CIG-RL's learner: stable-baselines3's SAC plus the curiosity reward of Sec. IV-B/IV-D.

SAC itself (Eq. 22-25: twin critics with target networks, squashed-Gaussian actor, automatic entropy
tuning) is SB3's, unchanged.  What CIG-RL adds enters through the replay buffer, the one place every
SAC gradient step passes through (``SAC.train`` draws each minibatch with ``replay_buffer.sample``):

* **Decoupled sampling (Sec. IV-D, CIG-RL's default).**  The buffer stores (s_t, a_t, r^e_t, s_{t+1})
  only.  When SAC samples a minibatch, ``CuriositySAC._on_sample`` computes r^a = L_fwd for those
  transitions with the *current* curiosity networks, hands SAC the rewards r^e + eta r^a (Eq. 21) for
  its target (Eq. 22), then takes one curiosity update step on the same batch.  r^a is never written
  to the buffer (tested).
* **Coupled ("w/o decoupled sampling" ablation).**  r^a is computed when a transition is collected
  and stored with it (r^e + eta r^a goes into the buffer and is replayed as is); the curiosity
  networks still train on every sampled batch.

Curiosity off (``CuriosityConfig(enabled=False)``) leaves plain SAC.

``CuriositySAC.train`` is a leaner copy of ``SAC.train`` that computes the same numbers (bit-identical
losses and parameters on fixed batches, ``.zip`` files interchangeable: tests/drl/test_fast_learner.py);
``fast_learner = False`` on a model (never saved) runs SB3's own.  The hook computes r_a and the
curiosity update from one forward pass.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional as F

from .curiosity import CuriosityModule, CuriosityTrainer
from .curiosity_config import CuriosityConfig
from .imitation import expert_heading, heading_to_action, imitation_loss


class CuriosityReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with two hooks set by ``CuriositySAC``: ``on_add(obs, next_obs, action,
    reward) -> reward`` before a transition is stored, and ``on_sample(samples) -> samples`` after a
    minibatch is drawn.  Hooks are not pickled (``save_replay_buffer`` writes the data only).

    For the imitation arm (``common/imitation.py``; one env only) it also keeps an expert heading per
    stored transition: ``enable_expert_labels()`` allocates ``expert_headings`` (buffer_size,) float32,
    NaN where none; ``add`` stores ``pending_expert_heading`` beside the transition; every ``sample``
    remembers its rows in ``last_batch_inds`` (``expert_headings[last_batch_inds]`` are the batch's
    labels).  Both are saved with the buffer's data."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.on_add = None
        self.on_sample = None
        self.expert_headings: np.ndarray | None = None
        self.pending_expert_heading = float("nan")
        self.last_batch_inds: np.ndarray | None = None

    def enable_expert_labels(self) -> None:
        """Allocate the expert-heading column (kept when it exists already, e.g. a loaded buffer)."""
        if self.n_envs != 1:
            raise ValueError(f"expert labels need one training env, not {self.n_envs}")
        if getattr(self, "expert_headings", None) is None:
            self.expert_headings = np.full(self.buffer_size, np.nan, dtype=np.float32)
            self.pending_expert_heading = float("nan")

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        if self.on_add is not None:
            reward = self.on_add(obs, next_obs, action, reward)
        if getattr(self, "expert_headings", None) is not None:
            self.expert_headings[self.pos] = self.pending_expert_heading  # pos: the row super().add fills
            self.pending_expert_heading = float("nan")
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(self, batch_size: int, env=None):
        samples = super().sample(batch_size, env=env)
        return self.on_sample(samples) if self.on_sample is not None else samples

    def _get_samples(self, batch_inds, env=None):
        self.last_batch_inds = batch_inds
        return super()._get_samples(batch_inds, env=env)

    def __getstate__(self):
        state = self.__dict__.copy()
        state["on_add"] = state["on_sample"] = None
        return state


class CuriositySAC(SAC):
    """SAC with CIG-RL's curiosity reward.  Extra arguments (all keyword, with defaults so SB3's
    ``load`` can rebuild the object before restoring its saved attributes):

    Args:
        curiosity: the module's config (default: CIG-RL's, Table II).
        belief_dim: length of the belief part of an observation (the last 2 values are the position).
        imitation_weight: w of the imitation arm (``common/imitation.py``); 0 (default) is plain CIG-RL.
        Every other argument goes to ``stable_baselines3.SAC``.

    Attributes:
        curiosity_stats: running sums since the last ``pop_curiosity_stats`` (r_a, L_fwd, L_inv, batches).
    """

    #: True: ``train`` is this class's leaner copy of ``SAC.train`` (same losses, same order, same
    #: random draws, same parameters after every step; tests/drl/test_fast_learner.py); False: SB3's.
    #: Never written into ``.zip`` files (excluded from saving): they stay interchangeable.
    fast_learner: bool = True
    #: The imitation arm's weight w (``common/imitation.py``); 0 = off (plain CIG-RL).  A class
    #: attribute too, so a checkpoint saved before the arm existed loads with it off.
    imitation_weight: float = 0.0

    def __init__(self, policy="MlpPolicy", env=None, *, curiosity: CuriosityConfig | None = None,
                 belief_dim: int | None = None, imitation_weight: float = 0.0, **kwargs):
        self.curiosity_cfg = curiosity or CuriosityConfig()
        self.belief_dim = belief_dim
        if not (math.isfinite(imitation_weight) and imitation_weight >= 0):
            raise ValueError(f"imitation_weight={imitation_weight!r} must be a finite number >= 0")
        if imitation_weight > 0:  # set only when on: a default model's saved data is what it was
            self.imitation_weight = float(imitation_weight)
        self._expert = None
        self._fast_cache = None
        kwargs.setdefault("replay_buffer_class", CuriosityReplayBuffer)
        super().__init__(policy, env, **kwargs)

    # ---- construction / persistence -------------------------------------------------------------
    def _setup_model(self) -> None:
        super()._setup_model()
        if self.belief_dim is None:
            self.belief_dim = int(self.observation_space.shape[0]) - 2
        action_dim = int(self.action_space.shape[0])
        self.curiosity = CuriosityModule(self.belief_dim, action_dim, self.curiosity_cfg).to(self.device)
        self._curiosity_trainer = CuriosityTrainer(self.curiosity, self.curiosity_cfg)
        self.curiosity_optimizer = self._curiosity_trainer.optimizer
        self.curiosity_stats = {"r_a": 0.0, "fwd": 0.0, "inv": 0.0, "batches": 0}
        self.attach_curiosity()

    def attach_curiosity(self) -> None:
        """(Re)connect the buffer hooks; call after replacing ``replay_buffer`` (e.g. after loading one)."""
        buf = self.replay_buffer
        if buf is None or not isinstance(buf, CuriosityReplayBuffer):
            return
        buf.on_add = buf.on_sample = None
        if self.imitation_weight > 0:
            buf.enable_expert_labels()
        if self.curiosity_cfg.enabled:
            buf.on_sample = self._on_sample
            if not self.curiosity_cfg.decoupled:
                buf.on_add = self._on_add

    def load_replay_buffer(self, path, truncate_last_traj: bool = True) -> None:
        super().load_replay_buffer(path, truncate_last_traj)
        self.attach_curiosity()

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "curiosity", "curiosity_optimizer"], variables

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_curiosity_trainer", "_fast_cache", "fast_learner",
                "_lean_cache", "_expert"]

    # ---- the learner ----------------------------------------------------------------------------
    def _learner_lists(self):
        """Parameter lists the fast learner reuses across steps (rebuilt when the networks change)."""
        c = self._fast_cache
        if c is None or c[0] is not self.critic or c[1] is not self.actor or c[2] is not self.critic_target:
            critic, target = list(self.critic.parameters()), list(self.critic_target.parameters())
            if len(critic) != len(target) or any(a.shape != b.shape for a, b in zip(critic, target, strict=True)):
                raise ValueError("critic and critic_target parameters do not match")
            c = self._fast_cache = (self.critic, self.actor, self.critic_target,
                                    list(self.actor.parameters()), critic, target)
        return c[3:]

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """``SAC.train`` (stable-baselines3 2.x) with the same computation and fewer overheads.

        Same losses (entropy coefficient, critic, actor), in the same order, with the same random
        draws (one ``rsample`` on s_t, then one on s_{t+1}) and the same optimiser steps.  What differs:
        the actor's backward stops at the actor's parameters (``backward(inputs=...)``: SB3 also fills
        the critics' ``.grad``, which its next ``zero_grad`` discards); the Polyak update runs as two
        ``_foreach`` ops over parameter lists built once; ``zero_grad`` is a plain loop setting
        ``.grad = None`` (what torch's does, without its profiler/dynamo wrappers); Adam runs its
        multi-tensor kernels; ``set_training_mode(True)`` is skipped when already in training mode;
        the losses are read (``.item()``) once per call instead of once per step.
        ``fast_learner = False`` falls back to SB3's ``train``.
        """
        if not self.fast_learner:
            if self.imitation_weight > 0:
                raise ValueError("the imitation arm needs the fast learner (SB3's SAC.train has no imitation loss)")
            return super().train(gradient_steps, batch_size)
        if not (self.policy.training and self.actor.training and self.critic.training):
            self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers += [self.ent_coef_optimizer]
        self._update_learning_rate(optimizers)
        # Adam's multi-tensor ("foreach") kernels for this call only: the same arithmetic as the
        # per-tensor loop torch picks on CPU (bit-identical, tested), fewer dispatches.  Restored
        # afterwards, so saved optimiser states are unchanged.
        groups = [g for o in (*optimizers, getattr(self, "curiosity_optimizer", None)) if o is not None
                  for g in o.param_groups if g.get("foreach") is None and not g.get("fused")]
        for g in groups:
            g["foreach"] = True
        try:
            self._fast_train(gradient_steps, batch_size)
        finally:
            for g in groups:
                g["foreach"] = None

    def _fast_train(self, gradient_steps: int, batch_size: int) -> None:
        actor_params, critic_params, target_params = self._learner_lists()
        learn_ent = self.ent_coef_optimizer is not None and self.log_ent_coef is not None
        ent_coef_losses, ent_coefs, actor_losses, critic_losses, imitation_losses = [], [], [], [], []

        for gradient_step in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
            if self.use_sde:
                self.actor.reset_noise()
            actions_pi, log_prob = self.actor.action_log_prob(replay_data.observations)
            log_prob = log_prob.reshape(-1, 1)

            if learn_ent:
                ent_coef = th.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                ent_coef_losses.append(ent_coef_loss.detach())
                self.log_ent_coef.grad = None  # = ent_coef_optimizer.zero_grad() (set_to_none)
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
            else:
                ent_coef = self.ent_coef_tensor
            ent_coefs.append(ent_coef)

            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(replay_data.next_observations)
                next_q_values = th.cat(self.critic_target(replay_data.next_observations, next_actions), dim=1)
                next_q_values, _ = th.min(next_q_values, dim=1, keepdim=True)
                next_q_values = next_q_values - ent_coef * next_log_prob.reshape(-1, 1)
                target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values

            current_q_values = self.critic(replay_data.observations, replay_data.actions)
            critic_loss = 0.5 * sum(F.mse_loss(current_q, target_q_values) for current_q in current_q_values)
            critic_losses.append(critic_loss.detach())
            for p in critic_params:  # = critic.optimizer.zero_grad() (set_to_none), without its wrappers
                p.grad = None
            critic_loss.backward()
            self.critic.optimizer.step()

            q_values_pi = th.cat(self.critic(replay_data.observations, actions_pi), dim=1)
            min_qf_pi, _ = th.min(q_values_pi, dim=1, keepdim=True)
            actor_loss = (ent_coef * log_prob - min_qf_pi).mean()
            actor_losses.append(actor_loss.detach())
            if self.imitation_weight > 0:  # common/imitation.py: w * mean|Q| * L_imit, Q's scale detached
                buf = self.replay_buffer
                labels = th.as_tensor(buf.expert_headings[buf.last_batch_inds], device=self.device)
                l_imit = imitation_loss(actions_pi, labels)
                imitation_losses.append(l_imit.detach())
                actor_loss = actor_loss + self.imitation_weight * min_qf_pi.detach().abs().mean() * l_imit
            for p in actor_params:
                p.grad = None
            actor_loss.backward(inputs=actor_params)
            self.actor.optimizer.step()

            if gradient_step % self.target_update_interval == 0:
                with th.no_grad():
                    th._foreach_mul_(target_params, 1 - self.tau)
                    th._foreach_add_(target_params, critic_params, alpha=self.tau)
                if self.batch_norm_stats:
                    polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

        self._n_updates += gradient_steps
        mean = lambda xs: np.mean([x.item() for x in xs])  # noqa: E731  (SB3 logs means of floats)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", mean(ent_coefs))
        self.logger.record("train/actor_loss", mean(actor_losses))
        self.logger.record("train/critic_loss", mean(critic_losses))
        if ent_coef_losses:
            self.logger.record("train/ent_coef_loss", mean(ent_coef_losses))
        if imitation_losses:
            self.logger.record("train/imitation_loss", mean(imitation_losses))

    # ---- acting during training ----------------------------------------------------------------
    @property
    def _lean_rollout(self) -> bool:
        """True when the rollout action may skip ``policy.predict``: a squashed Box action space and no
        module of the policy that behaves differently in train and eval mode (SB3's MLP policies:
        Linear and activations only), so skipping the mode switch changes nothing.  Worked out once
        per policy object (cached with it; a loaded or replaced policy is checked again)."""
        cached = getattr(self, "_lean_cache", None)
        if cached is None or cached[0] is not self.policy:
            from gymnasium import spaces

            mode_dependent = (th.nn.Dropout, th.nn.modules.batchnorm._BatchNorm, th.nn.LayerNorm)
            ok = (isinstance(self.action_space, spaces.Box) and bool(self.policy.squash_output)
                  and not any(isinstance(m, mode_dependent) for m in self.policy.modules()))
            cached = self._lean_cache = (self.policy, ok)
        return cached[1]

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        """SB3's ``_sample_action`` (the exploration action of a rollout step) with ``policy.predict``
        replaced by the same actor call minus its overheads: ``predict`` switches every module to eval
        mode and ``train`` switches them back, twice per env step (a recursive walk each time), and
        re-checks the observation.  For a policy without mode-dependent layers the actor's output is
        the same in either mode, so the sampled action is the same, bit for bit, with the same random
        draw (tested).  Anything else (random warm-up steps, action noise, other policies, or
        ``fast_learner = False``) goes through SB3's own code.  With the imitation arm on, every call
        first labels the state with Infotaxis's heading, and a warm-up step takes that heading."""
        use_policy = not (self.num_timesteps < learning_starts and not (self.use_sde and self.use_sde_at_warmup))
        if self.imitation_weight > 0:
            heading = self._label_expert_heading()
            if not use_policy:  # expert warm-up: the Infotaxis action instead of a uniform one
                action = np.array([[heading_to_action(heading)]], dtype=np.float32)
                return action, action
        if not (self.fast_learner and use_policy and action_noise is None and isinstance(self._last_obs, np.ndarray)
                and self._lean_rollout):
            return super()._sample_action(learning_starts, action_noise, n_envs)
        obs = th.as_tensor(self._last_obs, device=self.device).float()
        with th.no_grad():
            actions = self.actor(obs, deterministic=False)
        unscaled = self.policy.unscale_action(actions.cpu().numpy().reshape((-1, *self.action_space.shape)))
        buffer_action = self.policy.scale_action(unscaled)
        return self.policy.unscale_action(buffer_action), buffer_action

    def _label_expert_heading(self) -> float:
        """The Infotaxis heading on the training env's current state (the state of ``_last_obs``), set
        as the buffer's pending label of the transition about to be stored (``common/imitation.py``).
        One training env only: the buffer's ``enable_expert_labels`` refuses more when the model is set up."""
        if getattr(self, "_expert", None) is None:  # built lazily: a loaded model has none yet
            from ...baselines.infotaxis import Infotaxis

            seq = np.random.SeedSequence(self.seed or 0, spawn_key=(0x1417,))
            self._expert = (Infotaxis(), np.random.default_rng(seq))
        expert, rng = self._expert
        heading = expert_heading(self.env.get_attr("unwrapped")[0], expert, rng)
        self.replay_buffer.pending_expert_heading = heading
        return heading

    # ---- the two hooks --------------------------------------------------------------------------
    def _on_sample(self, samples):
        """Decoupled sampling (Sec. IV-D): r_a by the current networks on this batch, then one
        curiosity update on it.  Returns the batch with rewards r_e + eta r_a (decoupled) or as
        stored (coupled: the buffer already holds r_e + eta r_a)."""
        obs, act, nxt = samples.observations, samples.actions, samples.next_observations
        # One forward pass gives both r_a (before the step) and the update's losses.
        r_a, fwd, inv = self._curiosity_trainer.reward_and_update(obs, act, nxt)
        s = self.curiosity_stats
        s["r_a"] += float(r_a.mean())
        s["fwd"] += fwd
        s["inv"] += inv
        s["batches"] += 1
        if not self.curiosity_cfg.decoupled:
            return samples
        return samples._replace(rewards=samples.rewards + self.curiosity_cfg.eta * r_a)

    def _on_add(self, obs, next_obs, action, reward):
        """Coupled ablation: r_a of the incoming transitions (n_envs,) stored with r_e."""
        to = lambda a: th.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)  # noqa: E731
        act = np.asarray(action, dtype=np.float32).reshape(len(reward), -1)
        r_a = self.curiosity.intrinsic_reward(to(obs).reshape(len(reward), -1), to(act),
                                              to(next_obs).reshape(len(reward), -1))
        return np.asarray(reward, dtype=np.float32) + self.curiosity_cfg.eta * r_a.cpu().numpy().reshape(-1)

    def pop_curiosity_stats(self) -> dict:
        """Means of r_a, L_fwd, L_inv over the batches since the last call (NaN when none); resets."""
        s = self.curiosity_stats
        n = s["batches"]
        out = {k: (s[k] / n if n else float("nan")) for k in ("r_a", "fwd", "inv")}
        out["batches"] = n
        self.curiosity_stats = {"r_a": 0.0, "fwd": 0.0, "inv": 0.0, "batches": 0}
        return out
