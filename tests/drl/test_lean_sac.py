"""The lean SAC step (``cig_rl/lean_sac.py``) against SB3's ``SAC.train`` on the same replay contents
and random draws: the same losses (to 1e-5) and, after several steps, the same parameters and
optimiser states (to 1e-5 of each tensor's scale); its pieces bit for bit; its checkpoints SB3's ``.zip`` both ways;
and SB3's own step wherever the lean one does not apply."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC

from ste_bench.agents.cig_rl.lean_sac import lean_update_applies, squashed_gaussian_action, twin_q
from tests.drl.test_sac_learner import BATCH, LOSSES, OBS, _state, _steps, build

TOL = 1e-5


def _max_scaled_diff(a, b):
    """Max over tensors of max|a - b| / max|b|: rounding differences (fused Adam, lerp) are ~1 ulp of
    a tensor's scale, while an element near 0 would make an element-wise relative error meaningless."""
    return max(float((a[k] - b[k]).abs().max() / b[k].abs().max().clamp_min(1e-12)) for k in b)


def _pair(**overrides):
    ref, lean = build(), build()
    ref.lean_update = False
    for m in (ref, lean):
        for k, v in overrides.items():
            setattr(m, k, v)
    return ref, lean


@pytest.mark.parametrize("ent", ["auto", "fixed"])
def test_lean_step_gives_sb3s_losses_and_parameters(ent):
    th.set_num_threads(1)
    ref, lean = _pair()
    if ent == "fixed":  # alpha not tuned: SB3's other branch
        for m in (ref, lean):
            m.ent_coef_optimizer, m.ent_coef_tensor = None, th.tensor(0.2)
    assert lean_update_applies(lean)
    losses_ref, losses_lean = _steps(ref, 6), _steps(lean, 6)
    assert np.all(np.isfinite(losses_lean[:, :2]))
    np.testing.assert_allclose(losses_lean, losses_ref, rtol=TOL, atol=TOL)
    sr, sl = _state(ref), _state(lean)
    if ent == "fixed":
        sr = {k: v for k, v in sr.items() if not k.startswith("ent.")}
        sl = {k: v for k, v in sl.items() if not k.startswith("ent.")}
    assert sr.keys() == sl.keys()
    assert _max_scaled_diff(sl, sr) <= TOL
    assert ref.curiosity_stats["batches"] == lean.curiosity_stats["batches"] == 6
    # the comparison is between trained models, not two untouched ones
    assert float((sl["policy.actor.mu.weight"] - _state(build())["policy.actor.mu.weight"]).abs().max()) > 0


def test_several_gradient_steps_in_one_call_match_sb3():
    th.set_num_threads(1)
    ref, lean = _pair()
    for m in (ref, lean):
        th.manual_seed(7)
        np.random.seed(7)
        m.train(3, BATCH)
    assert ref._n_updates == lean._n_updates == 3
    assert ref.logger.name_to_value["train/n_updates"] == lean.logger.name_to_value["train/n_updates"]
    for k in LOSSES:
        r, ours = ref.logger.name_to_value[k], lean.logger.name_to_value[k]
        assert abs(r - ours) <= TOL * (1 + abs(r))
    assert _max_scaled_diff(_state(lean), _state(ref)) <= TOL


def test_pieces_are_sb3s_bit_for_bit():
    th.set_num_threads(1)
    model = build(n=300)
    obs = th.as_tensor(np.random.default_rng(3).random((64, OBS), dtype=np.float32))
    act = th.as_tensor(np.random.default_rng(4).uniform(-1, 1, (64, 1)).astype(np.float32))
    th.manual_seed(11)
    a_ref, lp_ref = model.actor.action_log_prob(obs)
    th.manual_seed(11)
    a, lp = squashed_gaussian_action(model.actor, obs)
    assert th.equal(a, a_ref) and th.equal(lp, lp_ref)
    assert th.equal(twin_q(model.critic, obs, act), th.cat(model.critic(obs, act), dim=1))
    assert th.equal(twin_q(model.critic_target, obs, act), th.cat(model.critic_target(obs, act), dim=1))


@pytest.mark.parametrize("change", ["tanh", "sde", "target_interval"])
def test_sb3s_step_where_the_lean_one_does_not_apply(change, monkeypatch):
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ste_bench.agents.cig_rl.sac import CuriositySAC
    from tests.drl.test_sac_learner import _Box

    kwargs = {"policy_kwargs": {"net_arch": [32, 16]}}
    if change == "tanh":
        kwargs["policy_kwargs"]["activation_fn"] = th.nn.Tanh
    elif change == "sde":
        kwargs["use_sde"] = True
    else:
        kwargs["target_update_interval"] = 2
    model = CuriositySAC("MlpPolicy", DummyVecEnv([_Box]), buffer_size=100, learning_starts=0, device="cpu",
                         seed=0, verbose=0, **kwargs)
    model.set_logger(configure(None, [""]))
    assert not lean_update_applies(model)
    calls = []
    monkeypatch.setattr(SAC, "train", lambda self, g, b=64: calls.append(g))
    model.train(1, 8)
    assert calls == [1]


def test_lean_trained_policy_is_plain_sb3s_both_ways(tmp_path):
    """The policy is SB3's ``SACPolicy``: plain SB3 reads it from our ``.zip`` (``load_from_zip_file``,
    a ``SAC`` built from the file's own policy kwargs) and acts the same; a plain SB3 policy's state
    loads here, and the lean step trains on from it, its optimiser states fused."""
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.common.vec_env import DummyVecEnv

    from tests.drl.test_sac_learner import _Box

    th.set_num_threads(1)
    model = build()
    _steps(model, 3)
    assert all(g["fused"] for g in model.critic.optimizer.param_groups)
    model.save(tmp_path / "lean.zip")
    data, params, _ = load_from_zip_file(tmp_path / "lean.zip", device="cpu")
    plain = SAC("MlpPolicy", DummyVecEnv([_Box]), policy_kwargs=data["policy_kwargs"], device="cpu", seed=1)
    plain.policy.load_state_dict(params["policy"])
    plain.actor.optimizer.load_state_dict(params["actor.optimizer"])
    obs = np.random.default_rng(0).random((4, OBS), dtype=np.float32)
    np.testing.assert_array_equal(plain.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    # plain SB3 -> ours
    back = build(seed=2)
    back.policy.load_state_dict(plain.policy.state_dict())
    np.testing.assert_array_equal(back.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    before = back.actor.mu.weight.detach().clone()
    back.train(1, BATCH)
    assert back.lean_update and float((back.actor.mu.weight.detach() - before).abs().max()) > 0
