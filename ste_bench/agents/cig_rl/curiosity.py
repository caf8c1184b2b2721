"""The curiosity module of CIG-RL (paper Sec. IV-B, after Pathak et al. 2017), in belief space.

Three networks (parameters xi_feat, xi_fwd, xi_inv of the paper):

* feature extractor phi: belief part b_t of the state -> latent belief representation (``feature_dim``);
* forward network: (phi(b_t), p_t, a_t) -> predicted phi(b_{t+1});
* inverse network: (phi(b_t), phi(b_{t+1})) -> predicted a_t (tanh, actions live in [-1, 1]), or
  (cos, sin) of the heading with ``inverse_target="cos_sin"``.

Losses (Eq. 10-12): L_fwd = ||phi(b_{t+1}) - phi_hat(b_{t+1})||^2, L_inv = MSE(a_t, a_hat_t),
L_c = (1 - eps) L_fwd + eps L_inv with eps = 0.8.  Auxiliary reward (Eq. 13): r_a = L_fwd per
transition, the squared norm summed over the latent dimensions as the paper writes it (so the scale
of r_a, and the meaning of eta, depend on ``feature_dim``, which the paper does not state; with 32
dimensions r_a starts near 0.4 and eta r_a is then comparable to one step's extrinsic reward).  As in
Pathak's reference, the forward loss also trains phi (no stop-gradient on the target);
the inverse loss, weighted 0.8, keeps phi from collapsing to a constant.

Observations follow the encoder layout ``[b_t (belief_dim), p_t (2)]`` (``encoders.py``).

Study fixes (``CuriosityConfig``, each off by default, where the docstrings say why):
``inverse_target="cos_sin"`` (the inverse network predicts (cos(a pi), sin(a pi)), linear output, MSE
over the 2 values), ``stop_gradient_target`` (phi(b_{t+1}) detached in L_fwd) and ``normalise_reward``
(r_a = L_fwd / s with s a moving average of the batch-mean L_fwd, the module's buffer ``fwd_scale``,
present only then so a default module's state dict keeps its keys).
"""

from __future__ import annotations

import math

import torch as th
from torch import nn

from .curiosity_config import CuriosityConfig


def _mlp(n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, n_out))


class CuriosityModule(nn.Module):
    """Feature extractor + forward + inverse networks over ``[b_t, p_t]`` observations.

    Args:
        belief_dim: length of the belief part of an observation (the position's 2 values follow it).
        action_dim: action length (1: the heading).
        cfg: sizes and the study fixes.
    """

    def __init__(self, belief_dim: int, action_dim: int, cfg: CuriosityConfig):
        super().__init__()
        self.belief_dim = int(belief_dim)
        self.inverse_target = cfg.inverse_target
        self.stop_gradient_target = bool(cfg.stop_gradient_target)
        self.normalise_reward = bool(cfg.normalise_reward)
        self.features = _mlp(belief_dim, cfg.hidden, cfg.feature_dim)
        self.forward_model = _mlp(cfg.feature_dim + 2 + action_dim, cfg.hidden, cfg.feature_dim)
        if self.inverse_target == "cos_sin":
            if action_dim != 1:
                raise ValueError(f"curiosity inverse_target='cos_sin' needs the 1-d heading action, not {action_dim}-d")
            self.inverse_model = _mlp(2 * cfg.feature_dim, cfg.hidden, 2)
        else:
            self.inverse_model = nn.Sequential(_mlp(2 * cfg.feature_dim, cfg.hidden, action_dim), nn.Tanh())
        self.feature_dim = cfg.feature_dim
        if self.normalise_reward:
            # The running scale of L_fwd (0: not set yet; the first tracked batch sets it).
            self.register_buffer("fwd_scale", th.zeros(()))
        self.reward_norm_decay = float(cfg.REWARD_NORM_DECAY)

    def losses(self, obs: th.Tensor, action: th.Tensor, next_obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Per-transition losses, each (B,): L_fwd (= r_a, Eq. 10/13) and L_inv (Eq. 11).

        obs, next_obs: (B, belief_dim + 2) float32; action: (B, action_dim) in [-1, 1].
        """
        b, p = obs[:, : self.belief_dim], obs[:, self.belief_dim : self.belief_dim + 2]
        phi = self.features(b)
        phi_next = self.features(next_obs[:, : self.belief_dim])
        phi_hat = self.forward_model(th.cat([phi, p, action], dim=1))
        target = phi_next.detach() if self.stop_gradient_target else phi_next
        fwd = ((target - phi_hat) ** 2).sum(dim=1)
        a_hat = self.inverse_model(th.cat([phi, phi_next], dim=1))
        if self.inverse_target == "cos_sin":
            angle = action * math.pi
            inv = ((a_hat - th.cat([th.cos(angle), th.sin(angle)], dim=1)) ** 2).mean(dim=1)
        else:
            inv = ((a_hat - action) ** 2).mean(dim=1)
        return fwd, inv

    def reward_of(self, fwd: th.Tensor) -> th.Tensor:
        """r_a (B, 1) from the per-transition L_fwd (B,) (no gradient): L_fwd itself, or with
        ``normalise_reward`` L_fwd / ``fwd_scale`` (the batch's own mean before any batch was tracked)."""
        fwd = fwd.detach()
        if self.normalise_reward:
            scale = self.fwd_scale if float(self.fwd_scale) > 0 else fwd.mean()
            fwd = fwd / scale.clamp_min(1e-12)
        return fwd.unsqueeze(1)

    @th.no_grad()
    def track_reward_scale(self, fwd_mean: th.Tensor) -> None:
        """``normalise_reward``: fold one batch's mean L_fwd into ``fwd_scale`` (EMA, decay 0.99; the
        first batch sets it).  A no-op otherwise."""
        if not self.normalise_reward:
            return
        fwd_mean = fwd_mean.detach().to(self.fwd_scale.dtype)
        if float(self.fwd_scale) > 0:
            self.fwd_scale.mul_(self.reward_norm_decay).add_((1.0 - self.reward_norm_decay) * fwd_mean)
        else:
            self.fwd_scale.copy_(fwd_mean)

    @th.no_grad()
    def intrinsic_reward(self, obs: th.Tensor, action: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        """r_a of each transition under the current networks, (B, 1), no gradient: L_fwd (``reward_of``)."""
        fwd, _ = self.losses(obs, action, next_obs)
        return self.reward_of(fwd)


class CuriosityTrainer:
    """Owns the module's optimiser and one update step of L_c = (1 - eps) L_fwd + eps L_inv (Eq. 12)."""

    def __init__(self, module: CuriosityModule, cfg: CuriosityConfig):
        self.module, self.cfg = module, cfg
        self.optimizer = th.optim.Adam(module.parameters(), lr=cfg.lr)

    def reward_and_update(self, obs: th.Tensor, action: th.Tensor,
                          next_obs: th.Tensor) -> tuple[th.Tensor, float, float]:
        """r_a (B, 1) of the batch under the networks *before* the step, then one gradient step, from
        one forward pass: the same values as ``module.intrinsic_reward`` followed by ``update`` (the
        update's forward is the reward's forward with the graph kept; tested), one pass fewer."""
        fwd, inv = self.module.losses(obs, action, next_obs)
        r_a = self.module.reward_of(fwd)
        return (r_a, *self._step(fwd, inv))

    def update(self, obs: th.Tensor, action: th.Tensor, next_obs: th.Tensor) -> tuple[float, float]:
        """One gradient step on a batch; returns the batch means of (L_fwd, L_inv) before the step (and
        folds the batch's L_fwd into the reward scale with ``normalise_reward``)."""
        return self._step(*self.module.losses(obs, action, next_obs))

    def _step(self, fwd: th.Tensor, inv: th.Tensor) -> tuple[float, float]:
        """One gradient step on the batch's per-sample losses (B,) L_fwd and L_inv (L_c of Eq. 12, weighted by
        eps); returns their batch means before the step and folds L_fwd into the reward scale."""
        loss = (1.0 - self.cfg.eps) * fwd.mean() + self.cfg.eps * inv.mean()
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        if self.module.normalise_reward:
            self.module.track_reward_scale(fwd.mean())
        return float(fwd.mean().detach()), float(inv.mean().detach())
