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

The update is SB3's ``SAC.train`` computed by fewer operations (``lean_sac.py``: the same losses on
the same batch and random draws, fused Adam; ``lean_update = False`` restores SB3's own ``train``).
The curiosity hook computes r_a and the curiosity update from one forward pass on the batch SAC
draws.  The rollout action skips ``policy.predict``'s mode switches (``_sample_action``, the same draw
bit for bit).  The labelled imitation arm and its DAgger control are subclasses of ``CuriositySAC``
(``imitation_sac.py``).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer

from ..common.learner_model import EpisodeLogValues, LearnerModel
from .curiosity import CuriosityModule, CuriosityTrainer
from .curiosity_config import CuriosityConfig
from .lean_sac import lean_sac_train, lean_update_applies, use_fused_adam


class CuriosityReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with two hooks set by ``CuriositySAC``: ``on_add(obs, next_obs, action,
    reward) -> reward`` before a transition is stored, and ``on_sample(samples) -> samples`` after a
    minibatch is drawn.  ``last_samples`` is the last minibatch drawn (the one SAC's update is on).
    Hooks are not pickled (``save_replay_buffer`` writes the data only)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.on_add = None
        self.on_sample = None
        self.last_samples = None

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        if self.on_add is not None:
            reward = self.on_add(obs, next_obs, action, reward)
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(self, batch_size: int, env=None):
        samples = super().sample(batch_size, env=env)
        if self.on_sample is not None:
            samples = self.on_sample(samples)
        self.last_samples = samples
        return samples

    def __getstate__(self):
        state = self.__dict__.copy()
        state["on_add"] = state["on_sample"] = state["last_samples"] = None
        return state


class CuriositySAC(SAC, LearnerModel):
    """SAC with CIG-RL's curiosity reward.  Extra arguments (all keyword, with defaults so SB3's
    ``load`` can rebuild the object before restoring its saved attributes):

    Args:
        curiosity: the module's config (default: CIG-RL's, Table II).
        belief_dim: length of the belief part of an observation (the last 2 values are the position).
        ent_coef_max: a cap on SAC's tuned entropy coefficient alpha (0, the default: none).  After
            every step of alpha's optimiser log alpha is clipped to log(ent_coef_max) (a projected
            gradient step), so alpha never exceeds it (``_cap_ent_coef``).
        Every other argument goes to ``stable_baselines3.SAC``.

    Attributes:
        curiosity_stats: running sums since the last ``pop_curiosity_stats`` (r_a, L_fwd, L_inv, batches).
    """

    #: Whether ``train`` takes the lean gradient step (``lean_sac.py``: SB3's losses by fewer operations)
    #: where it applies; set False on an instance for SB3's own ``SAC.train`` (the speed benchmark's
    #: reference).  A class attribute, so a saved model's data is what it was.
    lean_update: bool = True
    #: Classes a file of this model names by module path; loading takes them from here (SB3's
    #: ``custom_objects``, ``SB3Planner.checkpoint_objects``), so a checkpoint outlives a module move.
    checkpoint_classes: ClassVar[dict] = {"replay_buffer_class": CuriosityReplayBuffer}
    #: The cap on alpha: a class attribute, set on the instance only when on, so a model without a cap
    #: saves no ``ent_coef_max``.
    ent_coef_max: float = 0.0

    def __init__(self, policy="MlpPolicy", env=None, *, curiosity: CuriosityConfig | None = None,
                 belief_dim: int | None = None, ent_coef_max: float = 0.0, **kwargs):
        if not (math.isfinite(ent_coef_max) and ent_coef_max >= 0):
            raise ValueError(f"ent_coef_max={ent_coef_max!r} must be a finite number >= 0 (0: no cap)")
        if ent_coef_max > 0:
            self.ent_coef_max = float(ent_coef_max)
        self.curiosity_cfg = curiosity or CuriosityConfig()
        self.belief_dim = belief_dim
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
        self._ent_coef_cap_hook = None
        if getattr(self, "ent_coef_optimizer", None) is not None:  # alpha is tuned ("auto")
            self._ent_coef_cap_hook = self.ent_coef_optimizer.register_step_post_hook(self._cap_ent_coef)
            self._cap_ent_coef(None, (), {})  # an initial alpha above the cap starts at the cap

    def attach_curiosity(self) -> None:
        """(Re)connect the buffer hooks; call after replacing ``replay_buffer`` (e.g. after loading one)."""
        buf = self.replay_buffer
        if buf is None or not isinstance(buf, CuriosityReplayBuffer):
            return
        buf.on_add = buf.on_sample = None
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
        return [*super()._excluded_save_params(), "_curiosity_trainer", "_lean_cache", "_ent_coef_cap_hook"]

    def _cap_ent_coef(self, optimizer, args, kwargs) -> None:
        """``ent_coef_optimizer``'s step post-hook: log alpha clipped to log(``ent_coef_max``) when a cap
        is set, so the alpha of every later loss is at most the cap.  Why a cap: with the imitation
        term on (``imitation_sac``), the actor's entropy stays below SAC's target, so the tuning raises
        alpha without bound (2e4-5e4 after 50k steps, 6e7-9.6e7 after 150k in the uncapped runs), the
        entropy bonus swamps the per-step rewards in Q, and the term's weight (w mean|Q|) grows with it."""
        if self.ent_coef_max > 0:
            with th.no_grad():
                self.log_ent_coef.clamp_(max=math.log(self.ent_coef_max))

    def q_range(self) -> tuple[float, float]:
        """(min, max) over the last minibatch SAC trained on of min_k Q_k(s, a) (the twin critics' lower
        value of the stored actions): the training log's ``q_min``, ``q_max``; NaN before the first
        update."""
        samples = getattr(self.replay_buffer, "last_samples", None) if self.replay_buffer is not None else None
        if samples is None:
            return float("nan"), float("nan")
        with th.no_grad():
            q = th.min(th.cat(self.critic(samples.observations, samples.actions), dim=1), dim=1).values
        return float(q.min()), float(q.max())

    # ---- the gradient step ----------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SAC's gradient steps: the lean step (``lean_sac.py``; the curiosity optimiser fused too) when
        ``lean_update`` is on and the policy is one it covers (``_lean_paths``), else
        SB3's ``SAC.train``.  Both draw the minibatch through the buffer's hook and step the actor's
        optimiser with its hooks, so curiosity (and a subclass's optimiser hook) enter either the same way."""
        if not (self.lean_update and self._lean_paths()[1]):
            return super().train(gradient_steps, batch_size)
        use_fused_adam([self.curiosity_optimizer])
        return lean_sac_train(self, gradient_steps, batch_size)

    # ---- acting during training ----------------------------------------------------------------
    def _lean_paths(self) -> tuple[bool, bool]:
        """(rollout, update): whether the rollout action may skip ``policy.predict`` (a squashed Box
        action space and no module that behaves differently in train and eval mode, so skipping the
        mode switch changes nothing) and whether the gradient step may be the lean one
        (``lean_sac.lean_update_applies``).  Worked out once per policy object (cached with it; a
        loaded or replaced policy is checked again)."""
        cached = getattr(self, "_lean_cache", None)
        if cached is None or cached[0] is not self.policy:
            from gymnasium import spaces

            mode_dependent = (th.nn.Dropout, th.nn.modules.batchnorm._BatchNorm, th.nn.LayerNorm)
            rollout = (isinstance(self.action_space, spaces.Box) and bool(self.policy.squash_output)
                       and not any(isinstance(m, mode_dependent) for m in self.policy.modules()))
            cached = self._lean_cache = (self.policy, rollout, lean_update_applies(self))
        return cached[1], cached[2]

    @property
    def _lean_rollout(self) -> bool:
        """True when the rollout action may skip ``policy.predict`` (``_lean_paths``)."""
        return self._lean_paths()[0]

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        """SB3's ``_sample_action`` (the exploration action of a rollout step) with ``policy.predict``
        replaced by the same actor call minus its overheads: ``predict`` switches every module to eval
        mode and ``train`` switches them back, twice per env step (a recursive walk each time), and
        re-checks the observation.  For a policy without mode-dependent layers the actor's output is
        the same in either mode, so the sampled action is the same, bit for bit, with the same random
        draw (tested).  Anything else (random warm-up steps, action noise, other policies) goes
        through SB3's own code."""
        use_policy = not (self.num_timesteps < learning_starts and not (self.use_sde and self.use_sde_at_warmup))
        if not (use_policy and action_noise is None and isinstance(self._last_obs, np.ndarray)
                and self._lean_rollout):
            return super()._sample_action(learning_starts, action_noise, n_envs)
        obs = th.as_tensor(self._last_obs, device=self.device).float()
        with th.no_grad():
            actions = self.actor(obs, deterministic=False)
        unscaled = self.policy.unscale_action(actions.cpu().numpy().reshape((-1, *self.action_space.shape)))
        buffer_action = self.policy.scale_action(unscaled)
        return self.policy.unscale_action(buffer_action), buffer_action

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

    def episode_log_values(self) -> EpisodeLogValues:
        """The curiosity means since the last episode (``pop_curiosity_stats``), alpha when it is tuned
        (NaN for a fixed one, which SB3 keeps as ``ent_coef_tensor``) and ``q_range``."""
        stats = self.pop_curiosity_stats()
        q_min, q_max = self.q_range()
        ent_coef = float(self.log_ent_coef.detach().exp()) if self.log_ent_coef is not None else math.nan
        return EpisodeLogValues(r_a=stats["r_a"], fwd=stats["fwd"], inv=stats["inv"], ent_coef=ent_coef,
                                q_min=q_min, q_max=q_max)

