"""The curiosity module (Sec. IV-B) and decoupled sampling (Sec. IV-D)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench.agents.cig_rl.agent import CIGRL, ETA_GRID
from ste_bench.agents.cig_rl.curiosity import CuriosityModule, CuriosityTrainer
from ste_bench.agents.cig_rl.curiosity_config import CuriosityConfig
from ste_bench.agents.common.profiles import get_profile
from ste_bench.envs import load_env

BELIEF_DIM = 24


def fixed_transitions(n=256, seed=0):
    g = th.Generator().manual_seed(seed)
    obs = th.rand(n, BELIEF_DIM + 2, generator=g)
    act = th.rand(n, 1, generator=g) * 2 - 1
    nxt = (obs + 0.1 * act).clamp(0, 1)  # a deterministic, learnable transition
    return obs, act, nxt


def test_curiosity_reward_falls_as_the_forward_network_learns_a_fixed_transition_set():
    th.manual_seed(0)
    cfg = CuriosityConfig(lr=1e-3)
    module = CuriosityModule(BELIEF_DIM, 1, cfg)
    trainer = CuriosityTrainer(module, cfg)
    obs, act, nxt = fixed_transitions()
    before = float(module.intrinsic_reward(obs, act, nxt).mean())
    for _ in range(300):
        trainer.update(obs, act, nxt)
    after = float(module.intrinsic_reward(obs, act, nxt).mean())
    assert after < 0.3 * before, (before, after)
    _, inv = module.losses(obs, act, nxt)
    assert inv.shape == (256,) and th.isfinite(inv).all()


def test_curiosity_loss_weights_forward_and_inverse_as_eq_12():
    th.manual_seed(1)
    cfg = CuriosityConfig(eps=0.8)
    module = CuriosityModule(BELIEF_DIM, 1, cfg)
    obs, act, nxt = fixed_transitions(32)
    fwd, inv = module.losses(obs, act, nxt)
    trainer = CuriosityTrainer(module, cfg)
    module.zero_grad()
    ((1 - 0.8) * fwd.mean() + 0.8 * inv.mean()).backward()
    expected = [p.grad.clone() for p in module.parameters()]
    trainer.optimizer.zero_grad()
    fwd, inv = module.losses(obs, act, nxt)
    loss = (1.0 - cfg.eps) * fwd.mean() + cfg.eps * inv.mean()
    loss.backward()
    for p, e in zip(module.parameters(), expected, strict=True):
        th.testing.assert_close(p.grad, e)


def _model(decoupled: bool, seed=0):
    planner = CIGRL()
    planner.cfg = CIGRL.variant_config("default" if decoupled else "wo_decoupled")
    prof = get_profile("smoke")
    spec = load_env("env1").replace(n_particles=200, max_steps=25)
    env = planner.make_env(spec, seed)
    rewards = []
    step = env.step

    def recording_step(action):
        out = step(action)
        rewards.append(out[1])
        return out

    env.step = recording_step
    model = planner.build_model(DummyVecEnv([lambda: env]), prof, seed)
    return model, rewards


def test_decoupled_sampling_never_writes_the_auxiliary_reward_into_the_buffer():
    model, rewards = _model(decoupled=True)
    model.learn(250)
    buf = model.replay_buffer
    stored = buf.rewards[: buf.pos, 0]
    np.testing.assert_array_equal(stored, np.asarray(rewards, dtype=np.float32))
    assert model._n_updates > 0


def test_coupled_ablation_stores_the_auxiliary_reward():
    model, rewards = _model(decoupled=False)
    model.learn(250)
    buf = model.replay_buffer
    extra = buf.rewards[: buf.pos, 0] - np.asarray(rewards, dtype=np.float32)
    assert np.all(extra >= -1e-6) and extra.max() > 0, "r_e + eta r_a with r_a = L_fwd >= 0"


def test_sampled_batches_carry_eta_times_the_current_auxiliary_reward():
    model, _ = _model(decoupled=True)
    model.learn(150)
    obs, act, nxt = fixed_transitions(16)
    r_e = th.zeros(16, 1)
    batch = ReplayBufferSamples(obs, act, nxt, th.zeros(16, 1), r_e)
    expected = model.curiosity_cfg.eta * model.curiosity.intrinsic_reward(obs, act, nxt)
    out = model._on_sample(batch)
    th.testing.assert_close(out.rewards, r_e + expected)
    # The hook also trained the curiosity networks on that batch: the same batch now scores lower.
    after = float(model.curiosity.intrinsic_reward(obs, act, nxt).mean())
    assert after < float(expected.mean()) / model.curiosity_cfg.eta


def test_curiosity_off_is_plain_sac():
    planner = CIGRL(variant="wo_curiosity")
    spec = load_env("env1").replace(n_particles=200, max_steps=25)
    model = planner.build_model(DummyVecEnv([lambda: planner.make_env(spec, 0)]), get_profile("smoke"), 0)
    assert model.replay_buffer.on_sample is None and model.replay_buffer.on_add is None


def test_variants_of_tables_iv_and_v():
    assert CIGRL.variant_config("default").curiosity.eta == 5.0
    assert not CIGRL.variant_config("wo_curiosity").curiosity.enabled
    woca = CIGRL.variant_config("wo_curiosity_active")
    assert not woca.curiosity.enabled and not woca.reward.distance and woca.reward.information
    assert not CIGRL.variant_config("wo_active_reward").reward.distance
    assert not CIGRL.variant_config("wo_pf_variance").reward.variance_adaptive
    assert not CIGRL.variant_config("wo_decoupled").curiosity.decoupled
    for eta in ETA_GRID:
        assert CIGRL.variant_config(f"eta_{eta:g}").curiosity.eta == eta
    assert set(CIGRL.VARIANTS) >= {"default", "wo_curiosity", "wo_decoupled"}
    with pytest.raises(ValueError, match="unknown cig_rl variant"):
        CIGRL.variant_config("wo_everything")
    with pytest.raises(ValueError, match="eta_<x>"):
        CIGRL.variant_config("eta_big")


def test_the_papers_variants_and_the_study_arms_are_two_lists_and_table_iv_uses_the_first():
    from ste_bench.agents.cig_rl.agent import PAPER_VARIANTS, STUDY_ARMS
    from ste_bench.sweep.spec import load_spec

    assert not set(PAPER_VARIANTS) & set(STUDY_ARMS) and CIGRL.VARIANTS == {**PAPER_VARIANTS, **STUDY_ARMS}
    spec = load_spec(Path(__file__).resolve().parents[2] / "paper_tables" / "specs" / "paper.toml")
    table_iv = {c.variant for c in spec.cells if c.planner == "cig_rl" and c.table == "IV"}
    assert table_iv and table_iv <= set(PAPER_VARIANTS) - {"default"}
    assert set(PAPER_VARIANTS) - {"default"} == table_iv
