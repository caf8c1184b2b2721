"""Recurrent DDPG on stable-baselines3's pieces: a sequence replay buffer, GRU actor and critic, the learner.

stable-baselines3 has no recurrent off-policy algorithm.  This module adds one for MVG-RDDPG
(``agents/mvg_rddpg/agent.py``), built on SB3's ``OffPolicyAlgorithm`` (the learn loop, ``num_timesteps``,
callbacks, ``save`` / ``load``, replay-buffer pickling, so ``training.train`` needs no change), its
``ReplayBuffer`` (storage, timeouts, pickling) and ``BasePolicy``, and on torch's ``nn.GRU``.

* **Networks** (``GRUActor``, ``GRUCritic``): FC ``net_arch`` (ReLU) -> GRU ``gru_hidden`` -> linear
  head; the actor squashes with tanh (a in [-1, 1]), the critic takes the action concatenated to the
  observation at its input (one branch, as Park's code) and outputs Q.  No activation after the GRU.
  ``recurrent=False`` replaces the GRU by a dense layer of the same width (ReLU), the hidden state then
  passing through unchanged (the "without GRU" ablation).  Shapes: sequences are batch-first,
  obs (B, L, D), action (B, L, A), hidden (1, B, H).
* **Sequence replay** (``SequenceReplayBuffer``): SB3's ``ReplayBuffer`` plus, per step, the actor's
  hidden state before (``hidden_in``, h_t) and after (``hidden_out``, h_{t+1}) the step and an episode
  id.  ``sample_sequences(B, L)`` draws B window starts uniformly over the stored steps and returns
  windows of L consecutive steps of ONE episode: a window is cut (masked) at the end of its episode,
  where the ring buffer wraps onto older data, and where nothing is stored yet, so no sequence ever
  crosses an episode boundary.  With L = 1 (Park's ``blength``) this is uniform transition sampling.
* **Learner** (``RecurrentDDPG``): DDPG (Lillicrap et al. 2016) on the windows, the stored-state way
  (Park's code with ``blength = 1``; R2D2's "stored state" for L > 1, without burn-in): the actor and
  the critic start each window from the stored actor state h_in of its first step, the target actor
  and target critic run on s_{t+1} from the stored h_out, and the losses are masked means over the
  window (DDPG's Algorithm 1, Lillicrap et al. 2016, on histories as in RDPG, Heess et al. 2015):

      y_t = r_t + gamma (1 - terminal_t) Q'(s_{t+1}, mu'(s_{t+1} | h_out) | h_out)      (target)
      L_Q = mean_mask (Q(s_t, a_t | h_in) - y_t)^2                                    (critic)
      L_mu = -mean_mask Q(s_t, mu(s_t | h_in) | h_in)                                 (actor)

  then both targets by Polyak averaging with ``tau``.  A step limit is not a terminal (SB3's timeout
  handling).  Exploration: a_t = wrap(mu(s_t | h_t) + sigma_k N(0, 1)) with sigma_k decaying linearly
  from ``exploration_initial_std`` to 0 over the first ``exploration_fraction`` of the training steps,
  wrapped back into [-1, 1] (a heading a pi is periodic), for every step including the warm-up
  (``learning_starts``: no gradient step before it).
* **Hidden state**: the rollout carries h_t across the steps of an episode and resets it to zeros when
  the episode ends (and whenever the rollout restarts, e.g. on resume); evaluation does the same through
  ``GRUActor.step`` (``MVGRDDPG.policy_action``).

Everything is deterministic under a seed: the exploration noise and the window draws come from one
``numpy.random.Generator`` seeded with the model's seed (saved with the model, so a resume continues it).
"""

from __future__ import annotations

import copy
from typing import Any, ClassVar, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.utils import polyak_update
from torch import nn

from ..common.learner_model import LearnerModel


# ------------------------------------------------------------------------------------------- networks
def _mlp(in_dim: int, net_arch) -> tuple[nn.Sequential, int]:
    layers: list[nn.Module] = []
    for width in net_arch:
        layers += [nn.Linear(in_dim, int(width)), nn.ReLU()]
        in_dim = int(width)
    return nn.Sequential(*layers), in_dim


class _GRUNet(nn.Module):
    """FC layers (ReLU) -> GRU (or a dense layer when ``recurrent`` is False) -> linear head.

    Args:
        in_dim: input width per step; out_dim: head width.
        net_arch: FC widths before the GRU (Park: 256, 64).
        gru_hidden: H, the GRU's (or the dense layer's) width (Park: 32).
        recurrent: False replaces the GRU by Linear(net_arch[-1], H) + ReLU (no memory).
        final_layer_init: the head's weights and biases are drawn from U(-x, x) (DDPG's 3e-3), so the
            initial outputs are near 0 (the actor's tanh unsaturated, the critic's Q small).
    """

    def __init__(self, in_dim: int, out_dim: int, net_arch, gru_hidden: int, recurrent: bool,
                 final_layer_init: float):
        super().__init__()
        self.body, width = _mlp(in_dim, net_arch)
        self.hidden_size = int(gru_hidden)
        self.recurrent = bool(recurrent)
        if self.recurrent:
            self.gru = nn.GRU(width, self.hidden_size, num_layers=1, batch_first=True)
        else:
            self.dense = nn.Sequential(nn.Linear(width, self.hidden_size), nn.ReLU())
        self.head = nn.Linear(self.hidden_size, out_dim)
        nn.init.uniform_(self.head.weight, -final_layer_init, final_layer_init)
        nn.init.uniform_(self.head.bias, -final_layer_init, final_layer_init)

    def zero_hidden(self, batch: int) -> th.Tensor:
        """(1, batch, H) zeros: the hidden state at the start of an episode."""
        return th.zeros(1, batch, self.hidden_size)

    def _run(self, x: th.Tensor, hidden: th.Tensor | None) -> tuple[th.Tensor, th.Tensor]:
        """x (B, L, in) -> head output (B, L, out) and the final hidden state (1, B, H)."""
        if hidden is None:
            hidden = self.zero_hidden(x.shape[0]).to(x.device)
        z = self.body(x)
        if self.recurrent:
            z, hidden = self.gru(z, hidden)
        else:
            z = self.dense(z)
        return self.head(z), hidden


class GRUActor(_GRUNet):
    """Deterministic policy mu(s_t | h_t) in [-1, 1]^A (tanh head)."""

    def __init__(self, obs_dim: int, action_dim: int, net_arch=(256, 64), gru_hidden: int = 32,
                 recurrent: bool = True, final_layer_init: float = 3e-3):
        super().__init__(obs_dim, action_dim, net_arch, gru_hidden, recurrent, final_layer_init)

    def forward(self, obs: th.Tensor, hidden: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """obs (B, L, D), hidden (1, B, H) or None (zeros) -> actions (B, L, A), final hidden (1, B, H)."""
        out, hidden = self._run(obs, hidden)
        return th.tanh(out), hidden

    def step(self, obs: th.Tensor, hidden: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """One step for n parallel episodes: obs (n, D), hidden (1, n, H) or None -> (n, A), (1, n, H)."""
        action, hidden = self.forward(obs.unsqueeze(1), hidden)
        return action[:, 0], hidden


class GRUCritic(_GRUNet):
    """Q(s_t, a_t | h_t): the action joins the observation at the input (one branch)."""

    def __init__(self, obs_dim: int, action_dim: int, net_arch=(256, 64), gru_hidden: int = 32,
                 recurrent: bool = True, final_layer_init: float = 3e-3):
        super().__init__(obs_dim + action_dim, 1, net_arch, gru_hidden, recurrent, final_layer_init)

    def forward(self, obs: th.Tensor, action: th.Tensor, hidden: th.Tensor | None = None
                ) -> tuple[th.Tensor, th.Tensor]:
        """obs (B, L, D), action (B, L, A), hidden (1, B, H) or None -> Q (B, L, 1), final hidden."""
        return self._run(th.cat([obs, action], dim=-1), hidden)


class RecurrentDDPGPolicy(BasePolicy):
    """SB3 policy holding the GRU actor and critic, their targets and optimisers.

    Args:
        lr_schedule: SB3's schedule; its value at the start is the critic's learning rate (constant).
        net_arch, gru_hidden, recurrent, final_layer_init: of both networks (``_GRUNet``).
        actor_learning_rate: the actor's Adam learning rate (constant).

    ``_predict`` (SB3's ``predict``) is one step from a zero hidden state, i.e. the first step of an
    episode; recurrent use goes through ``actor.step`` with the carried state.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box, lr_schedule,
                 net_arch=(256, 64), gru_hidden: int = 32, recurrent: bool = True,
                 final_layer_init: float = 3e-3, actor_learning_rate: float = 1e-5,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None):
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=True)
        self.net_args = {"net_arch": tuple(int(n) for n in net_arch), "gru_hidden": int(gru_hidden),
                         "recurrent": bool(recurrent), "final_layer_init": float(final_layer_init)}
        self.actor_learning_rate = float(actor_learning_rate)
        obs_dim = int(np.prod(observation_space.shape))
        action_dim = int(np.prod(action_space.shape))
        self.actor = GRUActor(obs_dim, action_dim, **self.net_args)
        self.critic = GRUCritic(obs_dim, action_dim, **self.net_args)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        for target in (self.actor_target, self.critic_target):
            target.requires_grad_(False)
            target.train(False)
        self.actor.optimizer = optimizer_class(self.actor.parameters(), lr=self.actor_learning_rate,
                                               **self.optimizer_kwargs)
        self.critic.optimizer = optimizer_class(self.critic.parameters(), lr=lr_schedule(1.0),
                                                **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(self.net_args, actor_learning_rate=self.actor_learning_rate,
                    optimizer_class=self.optimizer_class, optimizer_kwargs=self.optimizer_kwargs)
        return data

    def forward(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic)

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        action, _ = self.actor.step(observation.float(), None)
        return action

    def set_training_mode(self, mode: bool) -> None:
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode


# -------------------------------------------------------------------------------------- replay buffer
class SequenceSamples(NamedTuple):
    """A minibatch of B windows of L steps (torch tensors).

    Attributes:
        observations, next_observations: (B, L, D).
        actions: (B, L, A).
        rewards, terminals: (B, L, 1); terminal = done and not a timeout.
        mask: (B, L, 1), 1 for the steps that belong to the window's episode, 0 for the padding after it.
        hidden_in, hidden_out: (1, B, H), the stored actor state before / after the window's first step.
        starts, envs: (B,) buffer row and env column of each window's first step (numpy, for tests).
    """

    observations: th.Tensor
    actions: th.Tensor
    rewards: th.Tensor
    next_observations: th.Tensor
    terminals: th.Tensor
    mask: th.Tensor
    hidden_in: th.Tensor
    hidden_out: th.Tensor
    starts: np.ndarray
    envs: np.ndarray


class SequenceReplayBuffer(ReplayBuffer):
    """SB3's ``ReplayBuffer`` with the actor's hidden states and episode ids per step, sampled as windows
    that never cross an episode boundary (see the module docstring).

    Args:
        hidden_size: H of the stored hidden states.
        Every other argument is ``ReplayBuffer``'s (``optimize_memory_usage`` must be False: the next
        observation is stored with each step).

    Attributes:
        pending_hidden: (h_in, h_out), each (n_envs, H), of the transition the next ``add`` stores (set by
            ``RecurrentDDPG`` before each ``add``; zeros when None).
        episode_ids: (buffer_size, n_envs) int64; -1 where nothing is stored.
    """

    def __init__(self, buffer_size: int, observation_space: spaces.Space, action_space: spaces.Space,
                 device: th.device | str = "auto", n_envs: int = 1, optimize_memory_usage: bool = False,
                 handle_timeout_termination: bool = True, hidden_size: int = 32):
        if optimize_memory_usage:
            raise ValueError("SequenceReplayBuffer stores next observations: optimize_memory_usage must be False")
        super().__init__(buffer_size, observation_space, action_space, device=device, n_envs=n_envs,
                         optimize_memory_usage=False, handle_timeout_termination=handle_timeout_termination)
        self.hidden_size = int(hidden_size)
        self.hidden_in = np.zeros((self.buffer_size, self.n_envs, self.hidden_size), dtype=np.float32)
        self.hidden_out = np.zeros_like(self.hidden_in)
        self.episode_ids = np.full((self.buffer_size, self.n_envs), -1, dtype=np.int64)
        self._episode = np.arange(self.n_envs, dtype=np.int64)  # the id of each env's current episode
        self._next_id = self.n_envs
        self.pending_hidden: tuple[np.ndarray, np.ndarray] | None = None

    def add(self, obs, next_obs, action, reward, done, infos) -> None:
        if self.pending_hidden is None:
            h_in = h_out = np.zeros((self.n_envs, self.hidden_size), dtype=np.float32)
        else:
            h_in, h_out = self.pending_hidden
        self.hidden_in[self.pos] = np.asarray(h_in, dtype=np.float32).reshape(self.n_envs, self.hidden_size)
        self.hidden_out[self.pos] = np.asarray(h_out, dtype=np.float32).reshape(self.n_envs, self.hidden_size)
        self.episode_ids[self.pos] = self._episode
        self.pending_hidden = None
        super().add(obs, next_obs, action, reward, done, infos)
        for env in np.flatnonzero(np.asarray(done).reshape(self.n_envs)):
            self._new_episode(env)

    def _new_episode(self, env: int) -> None:
        self._episode[env] = self._next_id
        self._next_id += 1

    def end_episodes(self) -> None:
        """Start a new episode in every env column: the rollout restarted (a fresh ``learn``, a resume),
        so the steps stored last (an interrupted episode) are never joined to the next ones."""
        for env in range(self.n_envs):
            self._new_episode(env)

    def sample_sequences(self, batch_size: int, seq_len: int, rng: np.random.Generator) -> SequenceSamples:
        """B = ``batch_size`` windows of L = ``seq_len`` steps, starts uniform over the stored steps.

        Step k of a window starting at row t is row (t + k) mod buffer_size; it is kept (mask 1) while it
        has the episode id of row t and every step before it in the window was kept.  So a window ends at
        its episode's last step, never runs from the newest row into the oldest (a different episode) or
        into rows not written yet (id -1).

        Raises:
            ValueError: an empty buffer, or ``seq_len`` < 1.
        """
        upper = self.buffer_size if self.full else self.pos
        if upper == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        if seq_len < 1:
            raise ValueError(f"seq_len={seq_len} must be >= 1")
        starts = rng.integers(0, upper, size=batch_size)
        envs = rng.integers(0, self.n_envs, size=batch_size) if self.n_envs > 1 else np.zeros(batch_size, np.int64)
        rows = (starts[:, None] + np.arange(seq_len)[None, :]) % self.buffer_size  # (B, L)
        cols = envs[:, None]
        ids = self.episode_ids[rows, cols]
        mask = np.cumprod(ids == ids[:, :1], axis=1).astype(np.float32)  # (B, L)
        terminal = self.dones[rows, cols] * (1.0 - self.timeouts[rows, cols])

        def t(a: np.ndarray) -> th.Tensor:
            return th.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)

        return SequenceSamples(
            observations=t(self.observations[rows, cols]),
            actions=t(self.actions[rows, cols]),
            rewards=t(self.rewards[rows, cols])[..., None],
            next_observations=t(self.next_observations[rows, cols]),
            terminals=t(terminal)[..., None],
            mask=t(mask)[..., None],
            hidden_in=t(self.hidden_in[starts, envs])[None],
            hidden_out=t(self.hidden_out[starts, envs])[None],
            starts=starts,
            envs=envs,
        )


# -------------------------------------------------------------------------------------------- learner
def wrap_unit(a: np.ndarray) -> np.ndarray:
    """Wrap actions into [-1, 1] with period 2 (the heading a pi is periodic); values already in [-1, 1]
    are returned unchanged, bit for bit."""
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.abs(a) <= 1.0, a, np.mod(a + 1.0, 2.0) - 1.0)


def masked_mean(x: th.Tensor, mask: th.Tensor) -> th.Tensor:
    """sum(mask x) / sum(mask): the mean over the steps that belong to their window's episode."""
    return (x * mask).sum() / mask.sum().clamp_min(1.0)


class RecurrentDDPG(OffPolicyAlgorithm, LearnerModel):
    """Recurrent DDPG (see the module docstring) as an SB3 off-policy algorithm.

    Args:
        policy: ``"GRUPolicy"`` (``RecurrentDDPGPolicy``) or the class.
        env: a VecEnv (or None when loading).
        learning_rate: the critic's Adam learning rate (constant).
        actor_learning_rate: the actor's (constant).
        seq_len: L, steps per sampled window (Park: 1).
        exploration_fraction: share of the training steps over which the noise std decays to 0.
        exploration_initial_std: the noise std at the start (in units of a: 1 is a heading std of pi).
        exploration_steps: when > 0, the noise std decays linearly over this many env steps, whatever
            the budget (and ``exploration_fraction`` is unused); 0: over ``exploration_fraction``.
        exploration_final_std: the std's floor, reached at the end of the decay and kept (0: none).
        policy_kwargs: ``RecurrentDDPGPolicy``'s ``net_arch``, ``gru_hidden``, ``recurrent``, ``final_layer_init``.
        Every other argument is SB3's ``OffPolicyAlgorithm``'s.

    Attributes:
        actor, critic, actor_target, critic_target: the policy's networks.
        loss_stats: running sums of the critic and actor losses since the last ``pop_loss_stats``.
    """

    policy_aliases = {"GRUPolicy": RecurrentDDPGPolicy}  # noqa: RUF012 (SB3's class attribute)
    #: Classes a file of this model names by module path; loading takes them from here (SB3's
    #: ``custom_objects``, ``SB3Planner.checkpoint_objects``), so a checkpoint outlives a module move.
    checkpoint_classes: ClassVar[dict] = {"policy_class": RecurrentDDPGPolicy,
                                          "replay_buffer_class": SequenceReplayBuffer}
    #: Saved entries that loading leaves to ``_setup_model`` (``SB3Planner.checkpoint_objects`` passes None
    #: instead of unpickling them): the pickled generator of older checkpoints (now ``_rng_state``, JSON).
    checkpoint_rebuilt: ClassVar[tuple[str, ...]] = ("_rng",)

    def __init__(self, policy: str | type[RecurrentDDPGPolicy] = "GRUPolicy", env=None,
                 learning_rate: float = 1e-4, actor_learning_rate: float = 1e-5, buffer_size: int = 100_000,
                 learning_starts: int = 100, batch_size: int = 128, tau: float = 1e-4, gamma: float = 0.95,
                 train_freq: int = 1, gradient_steps: int = 1, seq_len: int = 1,
                 exploration_fraction: float = 0.1, exploration_initial_std: float = 1.0,
                 exploration_steps: int = 0, exploration_final_std: float = 0.0,
                 policy_kwargs: dict[str, Any] | None = None, seed: int | None = None,
                 device: th.device | str = "cpu", verbose: int = 0, _init_setup_model: bool = True):
        self.seq_len = int(seq_len)
        self.exploration_fraction = float(exploration_fraction)
        self.exploration_initial_std = float(exploration_initial_std)
        self.exploration_steps = int(exploration_steps)
        self.exploration_final_std = float(exploration_final_std)
        policy_kwargs = {**(policy_kwargs or {}), "actor_learning_rate": float(actor_learning_rate)}
        super().__init__(
            policy, env, learning_rate, buffer_size=buffer_size, learning_starts=learning_starts,
            batch_size=batch_size, tau=tau, gamma=gamma, train_freq=train_freq, gradient_steps=gradient_steps,
            action_noise=None, replay_buffer_class=SequenceReplayBuffer,
            replay_buffer_kwargs={"hidden_size": int(policy_kwargs.get("gru_hidden", 32))},
            policy_kwargs=policy_kwargs, verbose=verbose, device=device, seed=seed, sde_support=False,
            supported_action_spaces=(spaces.Box,), support_multi_env=True,
        )
        if _init_setup_model:
            self._setup_model()

    # ---- construction / persistence -------------------------------------------------------------
    def _setup_model(self) -> None:
        super()._setup_model()
        self._create_aliases()
        self._rollout_hidden = self.actor.zero_hidden(self.n_envs)
        self._pending_hidden = None
        if getattr(self, "_rng", None) is None:  # a loaded model keeps its saved generator
            self._rng = np.random.default_rng(self.seed)
            state = getattr(self, "_rng_state", None)
            if state is not None:  # saved as plain JSON (``save``), never as a pickled Generator
                self._rng.bit_generator.state = state
        self.loss_stats = {"critic": 0.0, "actor": 0.0, "batches": 0}

    def _create_aliases(self) -> None:
        self.actor = self.policy.actor
        self.critic = self.policy.critic
        self.actor_target = self.policy.actor_target
        self.critic_target = self.policy.critic_target

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "actor", "critic", "actor_target", "critic_target",
                "_rollout_hidden", "_pending_hidden", "_rng"]

    def save(self, path, exclude=None, include=None) -> None:
        """SB3's ``save``, the window generator's state kept as plain JSON (``_rng_state``: its name and
        integers) instead of a pickled ``Generator``, so loading it runs no code (``model_file``)."""
        self._rng_state = self._rng.bit_generator.state
        super().save(path, exclude, include)

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "actor.optimizer", "critic.optimizer"], []

    def pop_loss_stats(self) -> dict[str, float]:
        """Mean critic and actor losses since the last call (NaN when no gradient step was taken)."""
        s = self.loss_stats
        n = s["batches"]
        out = {"critic": s["critic"] / n if n else float("nan"), "actor": s["actor"] / n if n else float("nan")}
        self.loss_stats = {"critic": 0.0, "actor": 0.0, "batches": 0}
        return out

    # ---- rollouts ---------------------------------------------------------------------------------
    def _setup_learn(self, total_timesteps, callback=None, reset_num_timesteps=True, tb_log_name="run",
                     progress_bar=False):
        restarts = reset_num_timesteps or self._last_obs is None  # SB3 resets the env in these cases
        out = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        if restarts:
            self._rollout_hidden = self.actor.zero_hidden(self.n_envs)
            self.replay_buffer.end_episodes()
        return out

    def exploration_std(self) -> float:
        """With ``exploration_steps`` N > 0: sigma_k = sigma_f + (sigma_0 - sigma_f) max(1 - k / N, 0), a
        linear decay over N env steps to the floor sigma_f (k = ``num_timesteps``).  With N = 0 (models
        saved before it existed load so): sigma_k = sigma_0 max(1 - (k / K) / fraction, 0) over the first
        ``exploration_fraction`` of the K training steps (SB3's ``_total_timesteps``)."""
        steps = getattr(self, "exploration_steps", 0)
        if steps > 0:
            floor = getattr(self, "exploration_final_std", 0.0)
            return floor + (self.exploration_initial_std - floor) * max(1.0 - self.num_timesteps / steps, 0.0)
        total = max(int(self._total_timesteps), 1)
        progress = self.num_timesteps / total
        return self.exploration_initial_std * max(1.0 - progress / self.exploration_fraction, 0.0)

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        """a = wrap(mu(s | h) + sigma N(0, 1)) for every step (warm-up included); carries the hidden state."""
        obs = th.as_tensor(np.asarray(self._last_obs), dtype=th.float32)
        with th.no_grad():
            mu, hidden = self.actor.step(obs, self._rollout_hidden)
        noise = self._rng.standard_normal(mu.shape)
        action = wrap_unit(mu.cpu().numpy().astype(np.float64) + self.exploration_std() * noise).astype(np.float32)
        self._pending_hidden = (self._rollout_hidden[0].cpu().numpy(), hidden[0].cpu().numpy())
        self._rollout_hidden = hidden
        return action, action

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos) -> None:
        replay_buffer.pending_hidden = self._pending_hidden
        self._pending_hidden = None
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        done = np.asarray(dones, dtype=bool).reshape(-1)
        if done.any():  # a new episode starts from h = 0 (a fresh tensor: no in-place change)
            keep = th.as_tensor(~done, dtype=self._rollout_hidden.dtype).view(1, -1, 1)
            self._rollout_hidden = self._rollout_hidden * keep

    # ---- the learner ------------------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 128) -> None:
        self.policy.set_training_mode(True)
        critic_losses, actor_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            b = self.replay_buffer.sample_sequences(batch_size, self.seq_len, self._rng)
            with th.no_grad():
                next_a, _ = self.actor_target(b.next_observations, b.hidden_out)
                next_q, _ = self.critic_target(b.next_observations, next_a, b.hidden_out)
                target = b.rewards + (1.0 - b.terminals) * self.gamma * next_q
            q, _ = self.critic(b.observations, b.actions, b.hidden_in)
            critic_loss = masked_mean((q - target) ** 2, b.mask)
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            a, _ = self.actor(b.observations, b.hidden_in)
            q_pi, _ = self.critic(b.observations, a, b.hidden_in)
            actor_loss = -masked_mean(q_pi, b.mask)
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()

            polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
            polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
            critic_losses.append(critic_loss.item())
            actor_losses.append(actor_loss.item())
        self.policy.set_training_mode(False)
        s = self.loss_stats
        s["critic"] += sum(critic_losses)
        s["actor"] += sum(actor_losses)
        s["batches"] += len(critic_losses)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        self.logger.record("train/actor_loss", float(np.mean(actor_losses)))


__all__ = ["GRUActor", "GRUCritic", "RecurrentDDPG", "RecurrentDDPGPolicy", "SequenceReplayBuffer",
           "SequenceSamples", "masked_mean", "wrap_unit"]
