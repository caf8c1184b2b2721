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
draws, and the labelled imitation variant adds its term through a step pre-hook of the actor's
optimiser (``_imitation_pre_step``).  The rollout action skips ``policy.predict``'s mode switches
(``_sample_action``, the same draw bit for bit).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer

from .curiosity import CuriosityModule, CuriosityTrainer
from .curiosity_config import CuriosityConfig
from .imitation import expert_heading, heading_to_action, imitation_loss
from .lean_sac import lean_sac_train, lean_update_applies, use_fused_adam


class CuriosityReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with two hooks set by ``CuriositySAC``: ``on_add(obs, next_obs, action,
    reward) -> reward`` before a transition is stored, and ``on_sample(samples) -> samples`` after a
    minibatch is drawn.  Hooks are not pickled (``save_replay_buffer`` writes the data only).

    For the imitation arm (``cig_rl/imitation.py``; one env only) it also keeps an expert heading per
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
        self.last_samples = None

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
        if self.on_sample is not None:
            samples = self.on_sample(samples)
        self.last_samples = samples  # the minibatch SAC's update is on (the imitation term reads it)
        return samples

    def _get_samples(self, batch_inds, env=None):
        self.last_batch_inds = batch_inds
        return super()._get_samples(batch_inds, env=env)

    def __getstate__(self):
        state = self.__dict__.copy()
        state["on_add"] = state["on_sample"] = state["last_samples"] = None
        return state


class CuriositySAC(SAC):
    """SAC with CIG-RL's curiosity reward.  Extra arguments (all keyword, with defaults so SB3's
    ``load`` can rebuild the object before restoring its saved attributes):

    Args:
        curiosity: the module's config (default: CIG-RL's, Table II).
        belief_dim: length of the belief part of an observation (the last 2 values are the position).
        imitation_weight: w of the imitation arm (``cig_rl/imitation.py``); 0 (default) is plain CIG-RL.
        ent_coef_max: a cap on SAC's tuned entropy coefficient alpha (0, the default: none).  After
            every step of alpha's optimiser log alpha is clipped to log(ent_coef_max) (a projected
            gradient step), so alpha never exceeds it (``_cap_ent_coef``).
        Every other argument goes to ``stable_baselines3.SAC``.  (The imitation arm's DAgger control
        is ``BehaviourCloningSAC``, below.)

    Attributes:
        curiosity_stats: running sums since the last ``pop_curiosity_stats`` (r_a, L_fwd, L_inv, batches).
    """

    #: The imitation arm's weight w (``cig_rl/imitation.py``); 0 = off (plain CIG-RL).  A class
    #: attribute too, so a checkpoint saved before the arm existed loads with it off.
    imitation_weight: float = 0.0
    #: The cap on alpha (a class attribute for the same reason: off in a checkpoint saved before it
    #: existed; set on the instance only when on).
    ent_coef_max: float = 0.0
    #: Whether ``train`` takes the lean gradient step (``lean_sac.py``: SB3's losses by fewer operations)
    #: where it applies; set False on an instance for SB3's own ``SAC.train`` (the speed benchmark's
    #: reference).  A class attribute, so a saved model's data is what it was.
    lean_update: bool = True
    #: True in ``BehaviourCloningSAC`` only (the DAgger control: its actor has no critic to follow).
    behaviour_cloning: ClassVar[bool] = False
    #: Classes a file of this model names by module path; loading takes them from here (SB3's
    #: ``custom_objects``, ``SB3Planner.checkpoint_objects``), so a checkpoint outlives a module move.
    checkpoint_classes: ClassVar[dict] = {"replay_buffer_class": CuriosityReplayBuffer}

    def __init__(self, policy="MlpPolicy", env=None, *, curiosity: CuriosityConfig | None = None,
                 belief_dim: int | None = None, imitation_weight: float = 0.0, ent_coef_max: float = 0.0,
                 **kwargs):
        self.curiosity_cfg = curiosity or CuriosityConfig()
        self.belief_dim = belief_dim
        if not (math.isfinite(imitation_weight) and imitation_weight >= 0):
            raise ValueError(f"imitation_weight={imitation_weight!r} must be a finite number >= 0")
        if not (math.isfinite(ent_coef_max) and ent_coef_max >= 0):
            raise ValueError(f"ent_coef_max={ent_coef_max!r} must be a finite number >= 0 (0: no cap)")
        # Each set only when on: a default model's saved data is what it was.
        if imitation_weight > 0:
            self.imitation_weight = float(imitation_weight)
        if ent_coef_max > 0:
            self.ent_coef_max = float(ent_coef_max)
        self._expert = None
        kwargs.setdefault("replay_buffer_class", CuriosityReplayBuffer)
        super().__init__(policy, env, **kwargs)

    # ---- construction / persistence -------------------------------------------------------------
    def _setup_model(self) -> None:
        # Checked here, not in __init__: SB3's ``load`` builds the object with the default arguments and
        # restores the saved attributes (imitation_weight among them) before it calls this.
        if self.behaviour_cloning and not self.imitation_weight > 0:
            raise ValueError("behaviour cloning needs the Infotaxis labels: set imitation_weight > 0")
        super()._setup_model()
        if self.belief_dim is None:
            self.belief_dim = int(self.observation_space.shape[0]) - 2
        action_dim = int(self.action_space.shape[0])
        self.curiosity = CuriosityModule(self.belief_dim, action_dim, self.curiosity_cfg).to(self.device)
        self._curiosity_trainer = CuriosityTrainer(self.curiosity, self.curiosity_cfg)
        self.curiosity_optimizer = self._curiosity_trainer.optimizer
        self.curiosity_stats = {"r_a": 0.0, "fwd": 0.0, "inv": 0.0, "batches": 0}
        self._imitation_hook = self.actor.optimizer.register_step_pre_hook(self._imitation_pre_step)
        self._ent_coef_cap_hook = None
        if getattr(self, "ent_coef_optimizer", None) is not None:  # alpha is tuned ("auto")
            self._ent_coef_cap_hook = self.ent_coef_optimizer.register_step_post_hook(self._cap_ent_coef)
            self._cap_ent_coef(None, (), {})  # an initial alpha above the cap starts at the cap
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
        return [*super()._excluded_save_params(), "_curiosity_trainer", "_imitation_hook", "_ent_coef_cap_hook",
                "_lean_cache", "_expert"]

    def _cap_ent_coef(self, optimizer, args, kwargs) -> None:
        """``ent_coef_optimizer``'s step post-hook: log alpha clipped to log(``ent_coef_max``) when a cap
        is set, so the alpha of every later loss is at most the cap.  Why a cap: with the imitation
        term on, the actor's entropy stays below SAC's target, so the tuning raises alpha without
        bound (2e4-5e4 after 50k steps, 6e7-9.6e7 after 150k in the uncapped runs), the entropy bonus
        swamps the per-step rewards in Q, and the term's weight (w mean|Q|) grows with it."""
        if self.ent_coef_max > 0:
            with th.no_grad():
                self.log_ent_coef.clamp_(max=math.log(self.ent_coef_max))

    def q_range(self) -> tuple[float, float]:
        """(min, max) over the last minibatch SAC trained on of min_k Q_k(s, a) (the twin critics' lower
        value of the stored actions): the training log's ``q_min``, ``q_max``; NaN before the first
        update (or in the DAgger control, whose critic is never trained)."""
        samples = getattr(self.replay_buffer, "last_samples", None) if self.replay_buffer is not None else None
        if samples is None or self.behaviour_cloning:
            return float("nan"), float("nan")
        with th.no_grad():
            q = th.min(th.cat(self.critic(samples.observations, samples.actions), dim=1), dim=1).values
        return float(q.min()), float(q.max())

    # ---- the gradient step ----------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SAC's gradient steps: the lean step (``lean_sac.py``; the curiosity optimiser fused too) when
        ``lean_update`` is on and the policy is one it covers (``_lean_paths``), else
        SB3's ``SAC.train``.  Both draw the minibatch through the buffer's hook and step the actor's
        optimiser with its hooks, so curiosity and the imitation term enter either the same way."""
        if not (self.lean_update and self._lean_paths()[1]):
            return super().train(gradient_steps, batch_size)
        use_fused_adam([self.curiosity_optimizer])
        return lean_sac_train(self, gradient_steps, batch_size)

    # ---- the imitation arm's term in the actor's update ----------------------------------------
    def _imitation_pre_step(self, optimizer, args, kwargs) -> None:
        """``actor.optimizer``'s step pre-hook (torch's ``register_step_pre_hook``): with the imitation
        arm on, adds the gradient of ``w * mean|Q(s, pi(s))| * L_imit`` (``imitation.py``; Q's scale
        detached) on the minibatch SAC's ``train`` just drew, to the actor's gradients of SAC's own
        loss, before the one Adam step takes both.  SB3's ``SAC.train`` runs unchanged: this is the one
        place the arm enters the update.  a is a fresh reparameterised draw of the actor on s_t (SB3
        keeps its own draw local to ``train``).  Off (w = 0, the default) it does nothing."""
        if self.imitation_weight <= 0 or self.behaviour_cloning:  # the DAgger control's loss is its own
            return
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
        through SB3's own code.  With the imitation arm on, every call
        first labels the state with Infotaxis's heading, and a warm-up step takes that heading."""
        use_policy = not (self.num_timesteps < learning_starts and not (self.use_sde and self.use_sde_at_warmup))
        if self.imitation_weight > 0:
            heading = self._label_expert_heading()
            if not use_policy:  # expert warm-up: the Infotaxis action instead of a uniform one
                action = np.array([[heading_to_action(heading)]], dtype=np.float32)
                return action, action
        if not (use_policy and action_noise is None and isinstance(self._last_obs, np.ndarray)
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
        as the buffer's pending label of the transition about to be stored (``cig_rl/imitation.py``).
        One training env only: the buffer's ``enable_expert_labels`` refuses more when the model is set up."""
        if getattr(self, "_expert", None) is None:  # built lazily: a loaded model has none yet
            from ...registry import make_planner  # another planner: through the registry, never imported

            seq = np.random.SeedSequence(self.seed or 0, spawn_key=(0x1417,))
            self._expert = (make_planner("infotaxis"), np.random.default_rng(seq))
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


class BehaviourCloningSAC(CuriositySAC):
    """The imitation arm's DAgger control (``cig_rl/imitation.py``; variant ``dagger``): the same
    rollout as ``CuriositySAC`` with ``imitation_weight`` > 0 (the Infotaxis label of every state the
    learner visits, the expert warm-up, the actor's own stochastic actions after it), but the update
    is behaviour cloning of those labels alone: no critic, no entropy tuning, no curiosity.  Its actor
    is what a supervised clone of Infotaxis learns from the same data, beside which the arm's SAC
    update is judged.  The critics exist (SB3 builds them) but are never trained."""

    behaviour_cloning: ClassVar[bool] = True

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """The DAgger control: ``gradient_steps`` Adam steps of the actor on ``imitation_loss`` of its
        reparameterised draw on minibatches of the learner's own states, against the Infotaxis labels
        stored with them (``imitation.py``).  No critic, entropy or curiosity update: the buffer is
        sampled without its hooks, and the actor's imitation pre-hook stays off in this mode."""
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
