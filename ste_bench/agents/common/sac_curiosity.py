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
"""

from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer

from .curiosity import CuriosityModule, CuriosityTrainer
from .curiosity_config import CuriosityConfig


class CuriosityReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with two hooks set by ``CuriositySAC``: ``on_add(obs, next_obs, action,
    reward) -> reward`` before a transition is stored, and ``on_sample(samples) -> samples`` after a
    minibatch is drawn.  Hooks are not pickled (``save_replay_buffer`` writes the data only)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.on_add = None
        self.on_sample = None

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        if self.on_add is not None:
            reward = self.on_add(obs, next_obs, action, reward)
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(self, batch_size: int, env=None):
        samples = super().sample(batch_size, env=env)
        return self.on_sample(samples) if self.on_sample is not None else samples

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
        Every other argument goes to ``stable_baselines3.SAC``.

    Attributes:
        curiosity_stats: running sums since the last ``pop_curiosity_stats`` (r_a, L_fwd, L_inv, batches).
    """

    def __init__(self, policy="MlpPolicy", env=None, *, curiosity: CuriosityConfig | None = None,
                 belief_dim: int | None = None, **kwargs):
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
        return [*super()._excluded_save_params(), "_curiosity_trainer"]

    # ---- the two hooks --------------------------------------------------------------------------
    def _on_sample(self, samples):
        """Decoupled sampling (Sec. IV-D): r_a by the current networks on this batch, then one
        curiosity update on it.  Returns the batch with rewards r_e + eta r_a (decoupled) or as
        stored (coupled: the buffer already holds r_e + eta r_a)."""
        obs, act, nxt = samples.observations, samples.actions, samples.next_observations
        r_a = self.curiosity.intrinsic_reward(obs, act, nxt)
        fwd, inv = self._curiosity_trainer.update(obs, act, nxt)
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
