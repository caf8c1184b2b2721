"""SB3's SAC gradient step (``SAC.train``, Eq. 22-25 of the paper) with fewer operations per step.

Why: at CIG-RL's sizes (batch 256, FC 256 -> 64, a 26-value observation) one SB3 gradient step costs
8-14 ms on one core, 84-88 % of a training env step, and about half of it is not matrix arithmetic
(``torch.profiler``: docs/performance.md): SB3 builds
a ``torch.distributions.Normal`` (with its argument checks) for every actor call, walks every module
twice per step to set the train mode, steps four Adam optimisers one parameter tensor at a time, back-
propagates the actor's loss into the critics' weights (gradients it then throws away), and updates the
target critics one tensor at a time.  This module computes the same losses from the same parameters,
the same minibatch and the same random draws:

* the actor's squashed-Gaussian draw and log-probability (SB3's ``SquashedDiagGaussianDistribution``,
  the same operations in the same order, so the same numbers bit for bit) without the distribution
  objects (``squashed_gaussian_action``);
* the twin critics by ``F.linear`` on their own parameters (``twin_q``), no module dispatch;
* no train-mode walk over the modules: the policies this step covers have no layer that behaves
  differently in train and eval mode (``lean_update_applies``);
* the actor's loss back-propagated into the actor's parameters only (``backward(inputs=...)``): the
  critics' gradients of that loss are never used by SB3 either (its next critic step zeroes them);
* every optimiser stepped with torch's fused Adam kernel (``fused=True`` on the param groups: the same
  Adam update, one kernel over all tensors; rounding differs from the per-tensor loop by ~1 ulp);
* the Polyak update of the target critics as one ``torch._foreach_lerp_`` (theta' + tau (theta - theta'),
  SB3's (1 - tau) theta' + tau theta up to rounding).

What it does not change: the policy classes (SB3's ``SACPolicy``: a checkpoint is SB3's ``.zip`` and loads
in plain SB3, and a plain SB3 checkpoint trains on here), the replay buffer and its curiosity hook, the
optimisers' state, the entropy tuning, the logged values.  The losses equal SB3's on the same batch to
1e-5, and the parameters and optimiser states after several steps agree to 1e-5 of each tensor's
scale (``tests/drl/test_lean_sac.py``).  Measured against SB3's step: 1.24x the training env steps/s
(``scripts/training_rates.py``, interleaved rounds; ``benchmarks/test_bench_training.py``).

``lean_update_applies(model)`` says when the step is this one; anything it does not cover (gSDE, a
target-update interval above 1, batch-norm statistics, mode-dependent layers, a feature extractor that
is not a flatten) goes through SB3's ``SAC.train``.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F

# SB3's clamp of the actor's log std (stable_baselines3/sac/policies.py) and its squashing epsilon.
LOG_STD_MIN, LOG_STD_MAX = -20, 2
SQUASH_EPSILON = 1e-6
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


def _forward_mlp(layers: nn.Sequential, x: th.Tensor) -> th.Tensor:
    """An SB3 MLP (``create_mlp``: Linear and ReLU modules) applied by ``F.linear``/``F.relu``."""
    for layer in layers:
        x = F.linear(x, layer.weight, layer.bias) if isinstance(layer, nn.Linear) else F.relu(x)
    return x


def squashed_gaussian_action(actor, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """SB3's ``Actor.action_log_prob``: a reparameterised draw a = tanh(mu + sigma eps) and its log-
    probability log N(u; mu, sigma) - sum log(1 - a^2 + 1e-6), by the same operations (one
    ``normal_`` draw of the global generator, as ``Normal.rsample``).

    obs: (B, obs_dim) float32.  Returns the action (B, action_dim) in (-1, 1) and log pi (B,).
    """
    latent = _forward_mlp(actor.latent_pi, obs)
    mean = F.linear(latent, actor.mu.weight, actor.mu.bias)
    log_std = th.clamp(F.linear(latent, actor.log_std.weight, actor.log_std.bias), LOG_STD_MIN, LOG_STD_MAX)
    std = th.ones_like(mean) * log_std.exp()
    gaussian = mean + th.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_() * std
    action = th.tanh(gaussian)
    log_prob = (-((gaussian - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI).sum(dim=1)
    log_prob = log_prob - th.sum(th.log(1 - action**2 + SQUASH_EPSILON), dim=1)
    return action, log_prob


def twin_q(critic, obs: th.Tensor, action: th.Tensor) -> th.Tensor:
    """Both critics' Q(s, a) of SB3's ``ContinuousCritic`` (flatten features), (B, n_critics)."""
    x = th.cat([obs, action], dim=1)
    return th.cat([_forward_mlp(q_net, x) for q_net in critic.q_networks], dim=1)


def lean_update_applies(model) -> bool:
    """True when ``lean_sac_train`` computes what SB3's ``SAC.train`` does for this model: no gSDE, the
    target critics updated every step, no batch-norm statistics, and SB3's MLP policy with ReLU
    activations (Linear and ReLU layers only, flatten feature extractors not shared with the critics)."""
    from stable_baselines3.common.policies import ContinuousCritic
    from stable_baselines3.common.torch_layers import FlattenExtractor
    from stable_baselines3.sac.policies import Actor

    policy = model.policy
    allowed = (nn.Linear, nn.ReLU, nn.Sequential, nn.Flatten, nn.ModuleList, FlattenExtractor, Actor,
               ContinuousCritic)
    return (not model.use_sde and model.target_update_interval == 1 and not model.batch_norm_stats
            and not policy.share_features_extractor
            and all(isinstance(m, allowed) for m in policy.modules() if m is not policy)
            and isinstance(policy.actor.features_extractor, FlattenExtractor)
            and isinstance(policy.critic.features_extractor, FlattenExtractor))


def use_fused_adam(optimizers) -> None:
    """Switch torch Adam optimisers to the fused kernel (the same update, one kernel for all tensors).
    Called on every ``lean_sac_train``: loading a checkpoint restores its saved param groups."""
    for opt in optimizers:
        for group in opt.param_groups:
            if not group.get("fused"):
                group["fused"], group["foreach"] = True, None


def lean_sac_train(model, gradient_steps: int, batch_size: int) -> None:
    """``gradient_steps`` SAC gradient steps on ``model`` (an SB3 ``SAC``), what ``SAC.train`` does
    (same order of updates and random draws, same logger records) by the lean operations above.
    The replay buffer's ``sample`` (and so CIG-RL's curiosity hook) and the actor optimiser's step
    hooks (the imitation arm's term) run as they do under SB3's step."""
    actor, critic, critic_target = model.actor, model.critic, model.critic_target
    optimizers = [actor.optimizer, critic.optimizer]
    if model.ent_coef_optimizer is not None:
        optimizers.append(model.ent_coef_optimizer)
    use_fused_adam(optimizers)
    model._update_learning_rate(optimizers)
    actor_params = list(actor.parameters())
    critic_params, target_params = list(critic.parameters()), list(critic_target.parameters())

    ent_coef_losses, ent_coefs, actor_losses, critic_losses = [], [], [], []
    for _ in range(gradient_steps):
        data = model.replay_buffer.sample(batch_size, env=model._vec_normalize_env)
        discounts = data.discounts if getattr(data, "discounts", None) is not None else model.gamma
        actions_pi, log_prob = squashed_gaussian_action(actor, data.observations)
        log_prob = log_prob.reshape(-1, 1)

        # Entropy coefficient (Eq. 25): alpha's loss on the detached log pi, one step of its optimiser.
        if model.ent_coef_optimizer is not None and model.log_ent_coef is not None:
            ent_coef = th.exp(model.log_ent_coef.detach())
            ent_coef_loss = -(model.log_ent_coef * (log_prob + model.target_entropy).detach()).mean()
            ent_coef_losses.append(ent_coef_loss.item())
            model.ent_coef_optimizer.zero_grad()
            ent_coef_loss.backward()
            model.ent_coef_optimizer.step()
        else:
            ent_coef = model.ent_coef_tensor
        ent_coefs.append(ent_coef.item())

        # Critics (Eq. 22-23): the soft TD target from the target critics, then one step.
        with th.no_grad():
            next_actions, next_log_prob = squashed_gaussian_action(actor, data.next_observations)
            next_q, _ = th.min(twin_q(critic_target, data.next_observations, next_actions), dim=1, keepdim=True)
            next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
            target_q = data.rewards + (1 - data.dones) * discounts * next_q
        current_q = twin_q(critic, data.observations, data.actions)
        critic_loss = 0.5 * sum(F.mse_loss(current_q[:, k : k + 1], target_q) for k in range(current_q.shape[1]))
        critic_losses.append(critic_loss.item())
        critic.optimizer.zero_grad()
        critic_loss.backward()
        critic.optimizer.step()

        # Actor (Eq. 24) against the updated critics; its gradient reaches the actor's parameters only.
        min_q_pi, _ = th.min(twin_q(critic, data.observations, actions_pi), dim=1, keepdim=True)
        actor_loss = (ent_coef * log_prob - min_q_pi).mean()
        actor_losses.append(actor_loss.item())
        actor.optimizer.zero_grad()
        actor_loss.backward(inputs=actor_params)
        actor.optimizer.step()

        with th.no_grad():  # Polyak: theta' <- theta' + tau (theta - theta')
            th._foreach_lerp_(target_params, critic_params, model.tau)

    model._n_updates += gradient_steps
    model.logger.record("train/n_updates", model._n_updates, exclude="tensorboard")
    model.logger.record("train/ent_coef", np.mean(ent_coefs))
    model.logger.record("train/actor_loss", np.mean(actor_losses))
    model.logger.record("train/critic_loss", np.mean(critic_losses))
    if ent_coef_losses:
        model.logger.record("train/ent_coef_loss", np.mean(ent_coef_losses))
