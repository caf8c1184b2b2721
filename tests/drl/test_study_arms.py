"""CIG-RL's study arms (reward scale, GMM state features, curiosity fixes, entropy settings, gradient
steps, composed variants): each is off by default and then changes nothing (same observations, rewards,
manifests and SB3 arguments as before the arms existed); each on does what its docstring says."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

from ste_bench import provenance
from ste_bench.agents.cig_rl import CIGRL, CIGRLConfig
from ste_bench.agents.cig_rl.curiosity import CuriosityModule, CuriosityTrainer
from ste_bench.agents.cig_rl.curiosity_config import CuriosityConfig
from ste_bench.agents.common.binding import training_dir
from ste_bench.agents.common.checkpoint import results_label
from ste_bench.agents.common.configs import config_from_dict, merge_overrides
from ste_bench.agents.common.encoders import GMMBeliefEncoder, GMMFeatures
from ste_bench.agents.common.env import STEEnv
from ste_bench.agents.common.env_rules import EnvRules
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.rewards import RewardConfig
from ste_bench.belief.gmm import gmm_state_vector
from ste_bench.cli import main
from ste_bench.envs import load_env
from ste_bench.runner.episode import _loop, make_task
from ste_bench.sim.scenario import frozen_eval_scenarios

SPEC = load_env("env1").replace(n_particles=150, max_steps=12)
ACTIONS = (0.3, -0.7, 1.0, -1.0, 0.05, 0.5, -0.25, 0.9, -0.9, 0.0, 0.6, -0.4)
#: A committed checkpoint trained before the training protocol (the default's, archived when it was retrained).
COMMITTED = Path(__file__).resolve().parents[2] / "results/pre_protocol/train/env1/cig_rl/short-seed0"
# The default episode (train seed 3, scenario 0, ACTIONS) as the code computed it before the arms
# existed (commit a589cc9): the step rewards and the sum of each observation.
REWARDS_BEFORE = (-0.9413818389262472, -1.3935036451668017, -1.0762928667512948, -0.7981727359611308,
                  -1.017699460198147, -1.0425731973956633, -1.1812202491265245, -1.6520552139146862,
                  -1.9723749651349158, -1.8197360237055658, -1.6743855504479626, -1.8313931804563184)
OBS_SUMS_BEFORE = (9.232708688825369, 9.184278681874275, 9.142563024535775, 9.439920894801617, 9.110797650180757,
                   9.176849818322808, 9.25927991536446, 9.285243339720182, 9.636884918319993, 9.56615793472156,
                   9.149818323203363, 9.177164487889968, 9.152994032134302)


class _OldGMMEncoder(GMMBeliefEncoder):
    """The GMM encoder's code before the arms (linear stds, no extra features), for comparison."""

    def belief_part(self, belief):
        from ste_bench.belief.gmm import fit_weighted_gmm

        fit = fit_weighted_gmm(belief.x, belief.y, belief.q, belief.weights, self.n_components,
                               scales=self._scales, offsets=self._offsets, init=self._fit, n_iter=self.n_iter)
        self._fit = fit
        state = gmm_state_vector(fit).copy()
        for l in range(self.n_components):
            s = 7 * l + 3
            state[s:s + 3] = np.sqrt(np.maximum(state[s:s + 3], 0.0))
        return np.concatenate([state, (np.asarray(belief.mean) - self._offsets) / self._scales])

    def encode(self, belief, position, last_heading=None):
        b = np.clip(self.belief_part(belief), 0.0, 1.0)
        return np.concatenate([b, self.position_part(position)]).astype(np.float32)


def _episode(env):
    obs, _ = env.reset()
    observations, rewards, infos = [obs], [], []
    for a in ACTIONS:
        obs, r, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        observations.append(obs)
        rewards.append(r)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), infos


@pytest.fixture(scope="module")
def default_episode():
    return _episode(CIGRL().make_env(SPEC, seed=3))


# ---- defaults unchanged ----------------------------------------------------------------------------
def test_the_default_observation_and_reward_are_those_of_before(default_episode):
    obs, rewards, _ = default_episode
    np.testing.assert_allclose(rewards, REWARDS_BEFORE, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(obs.astype(np.float64).sum(axis=1), OBS_SUMS_BEFORE, rtol=1e-6)
    old = _episode(STEEnv(SPEC, _OldGMMEncoder(), RewardConfig(), seed=3))
    np.testing.assert_array_equal(obs, old[0])
    np.testing.assert_array_equal(rewards, old[1])


def test_a_default_config_records_exactly_the_keys_of_the_committed_manifests():
    cfg = provenance.jsonable(CIGRL().config_dict())
    assert not {"gmm_features", "target_entropy", "ent_coef_init"} & set(cfg)
    assert "scale" not in cfg["reward"] and "inverse_target" not in cfg["curiosity"]
    # The committed checkpoint predates the training protocol: its keys are today's less env_rules (the
    # one field recorded since, its when_absent), and it rebuilds the suite's boundary rule.
    committed = json.loads((COMMITTED / "manifest.json").read_text())["agent_config"]  # committed: must exist
    assert {k: v for k, v in cfg.items() if k != "env_rules"} == committed
    assert config_from_dict(CIGRLConfig, committed) == CIGRLConfig(env_rules=EnvRules())
    # A manifest without the new keys rebuilds the default config; one with them rebuilds the arm.
    assert config_from_dict(CIGRLConfig, cfg) == CIGRLConfig()
    for variant in ("log_std+prev_move", "curiosity_fixed+reward_x0.1", "target_ent_-2+ent_init0.1"):
        recorded = provenance.jsonable(CIGRL(variant=variant).config_dict())
        assert config_from_dict(CIGRLConfig, recorded) == CIGRL.variant_config(variant)


def test_default_sb3_arguments_are_those_of_before():
    assert CIGRLConfig().sb3_entropy_args() == {"ent_coef": "auto", "target_entropy": "auto"}
    assert CIGRL.variant_config("ent_init0.1").sb3_entropy_args() == {"ent_coef": "auto_0.1", "target_entropy": "auto"}
    assert CIGRL.variant_config("target_ent_-2").sb3_entropy_args()["target_entropy"] == -2.0
    keys = set(CuriosityModule(24, 1, CuriosityConfig()).state_dict())
    layers = [f"{i}.{p}" for i in (0, 2) for p in ("weight", "bias")]
    assert keys == {f"{net}.{layer}" for net in ("features", "forward_model", "inverse_model.0") for layer in layers}


def test_a_committed_checkpoint_still_loads_and_acts():
    planner = CIGRL(checkpoint=COMMITTED)
    assert planner.cfg == CIGRLConfig(env_rules=EnvRules()) and planner.make_encoder().dim == 26
    headings: list[float] = []
    scenario = frozen_eval_scenarios(SPEC)[0]
    _loop(planner, make_task(SPEC, scenario), scenario, headings=headings, move_limit=2)
    assert len(headings) == 2 and all(math.isfinite(h) for h in headings)


# ---- reward scale ----------------------------------------------------------------------------------
def test_reward_scale_multiplies_every_extrinsic_reward(default_episode):
    obs, rewards, _ = default_episode
    scaled_obs, scaled, _ = _episode(CIGRL(variant="reward_x0.1").make_env(SPEC, seed=3))
    np.testing.assert_array_equal(scaled_obs, obs)
    np.testing.assert_array_equal(scaled, rewards * 0.1)
    env = STEEnv(SPEC.replace(start=(1.0, 30.0)), reward=RewardConfig(scale=0.5), seed=0)
    env.reset()
    _, r, *_ = env.step(np.array([1.0], dtype=np.float32))  # heading pi: leaves the area, refused
    assert r == -2.5
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ValueError, match="scale"):
            RewardConfig(scale=bad)


def test_information_weight_multiplies_the_information_term_only(default_episode):
    obs, rewards, infos = default_episode
    w_obs, weighted, w_infos = _episode(CIGRL(variant="mi_x10").make_env(SPEC, seed=3))
    np.testing.assert_array_equal(w_obs, obs)  # the same episode: only the reward changes
    mi = np.array([i["mi"] for i in infos])
    stepping = np.array([i["reason"] == "" for i in infos])  # steps without a terminal reward
    np.testing.assert_allclose(weighted[stepping], rewards[stepping] + 9.0 * mi[stepping], rtol=1e-12, atol=1e-12)
    assert CIGRL(variant="mi_x10").cfg.reward.information_weight == 10.0
    assert "information_weight" not in CIGRL().config_dict()["reward"]  # recorded only when set
    with pytest.raises(ValueError, match="information_weight"):
        RewardConfig(information_weight=-1.0)


# ---- observation features ----------------------------------------------------------------------------
def test_features_log_std_relative_prev_move(default_episode):
    obs, _, _ = default_episode
    env = CIGRL(variant="log_std+relative+prev_move").make_env(SPEC, seed=3)
    assert env.observation_space.shape == (30,) and env.encoder.belief_dim == 28
    new, _, _ = _episode(env)
    assert new.shape == (len(obs), 30) and np.all((new >= 0) & (new <= 1))
    stds = [7 * l + i for l in range(3) for i in (3, 4, 5)]
    others = [i for i in range(24) if i not in stds]
    np.testing.assert_array_equal(new[:, others], obs[:, others])  # everything else as before
    log_map = np.clip((np.log10(np.maximum(obs[:, stds].astype(np.float64), 1e-4)) + 4) / 4, 0, 1)
    np.testing.assert_allclose(new[:, stds], log_map, atol=2e-6)
    np.testing.assert_allclose(new[:, 24:26], (obs[:, 21:23] - obs[:, 24:26] + 1) / 2, atol=2e-6)
    headings = np.array(ACTIONS[: len(obs) - 1]) * math.pi
    prev = np.vstack([[0.5, 0.5], (np.c_[np.cos(headings), np.sin(headings)] + 1) / 2])
    np.testing.assert_allclose(new[:, 26:28], prev, atol=1e-6)
    np.testing.assert_array_equal(new[:, 28:], obs[:, 24:])  # the position stays last


def test_prev_move_is_the_heading_taken_even_when_the_move_is_refused():
    enc = GMMBeliefEncoder(features=GMMFeatures(prev_move=True))
    env = STEEnv(SPEC.replace(start=(1.0, 30.0)), enc, seed=0)
    first, _ = env.reset()
    obs, _, _, _, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["refused_move"]
    np.testing.assert_allclose(first[-4:-2], [0.5, 0.5])
    np.testing.assert_allclose(obs[-4:-2], [0.0, 0.5], atol=1e-6)  # cos pi = -1, sin pi = 0


def test_the_planner_feeds_the_heading_it_returned_last_and_forgets_it_at_reset():
    class Stub(CIGRL):
        def policy_action(self, state):
            self.states.append(state)
            return np.array([0.5], dtype=np.float32)

    planner = Stub(variant="prev_move", feasible=True)
    planner.policy, planner.states = object(), []
    scenario = frozen_eval_scenarios(SPEC)[0]
    for _ in range(2):
        headings: list[float] = []
        planner.states.clear()
        _loop(planner, make_task(SPEC, scenario), scenario, headings=headings, move_limit=3)
        states = np.array(planner.states)
        assert states.shape[1] == 28
        np.testing.assert_allclose(states[0, -4:-2], [0.5, 0.5])
        returned = np.array(headings[:-1])
        np.testing.assert_allclose(states[1:, -4:-2], (np.c_[np.cos(returned), np.sin(returned)] + 1) / 2, atol=1e-6)


def test_gmm_features_need_the_gmm_encoder():
    with pytest.raises(ValueError, match="gmm_features"):
        CIGRLConfig(encoder="mean_std", gmm_features=GMMFeatures(relative=True))


# ---- curiosity fixes ----------------------------------------------------------------------------
def _batch(n=64, seed=0):
    g = th.Generator().manual_seed(seed)
    obs = th.rand(n, 26, generator=g)
    act = th.rand(n, 1, generator=g) * 2 - 1
    return obs, act, (obs + 0.1 * act).clamp(0, 1)


OPTIONS = [dict(zip(("inverse_target", "stop_gradient_target", "normalise_reward"), combo, strict=True))
           for combo in itertools.product(("action", "cos_sin"), (False, True), (False, True))]


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: "-".join(str(v) for v in o.values()))
def test_reward_and_update_is_intrinsic_reward_then_update(options):
    cfg = CuriosityConfig(lr=1e-3, **options)
    th.manual_seed(0)
    one = CuriosityModule(24, 1, cfg)
    two = CuriosityModule(24, 1, cfg)
    two.load_state_dict(one.state_dict())
    t_one, t_two = CuriosityTrainer(one, cfg), CuriosityTrainer(two, cfg)
    for seed in range(3):
        obs, act, nxt = _batch(seed=seed)
        r_a, fwd, inv = t_one.reward_and_update(obs, act, nxt)
        expected = two.intrinsic_reward(obs, act, nxt)
        assert (fwd, inv) == t_two.update(obs, act, nxt)
        th.testing.assert_close(r_a, expected, rtol=0, atol=0)
    for (k, a), (_, b) in zip(one.state_dict().items(), two.state_dict().items(), strict=True):
        th.testing.assert_close(a, b, rtol=0, atol=0, msg=k)


def test_cos_sin_inverse_target_treats_both_ends_of_the_action_range_as_one_heading():
    th.manual_seed(0)
    module = CuriosityModule(24, 1, CuriosityConfig(inverse_target="cos_sin"))
    obs, _, nxt = _batch(8)
    _, inv_minus = module.losses(obs, -th.ones(8, 1), nxt)
    _, inv_plus = module.losses(obs, th.ones(8, 1), nxt)
    th.testing.assert_close(inv_minus, inv_plus, rtol=0, atol=1e-6)
    a_hat = module.inverse_model(th.cat([module.features(obs[:, :24]), module.features(nxt[:, :24])], dim=1))
    assert a_hat.shape == (8, 2)


def test_stop_gradient_target_detaches_the_forward_target_only():
    obs, act, nxt = _batch(8)
    for stop in (False, True):
        th.manual_seed(0)
        module = CuriosityModule(24, 1, CuriosityConfig(stop_gradient_target=stop))
        target = nxt.clone().requires_grad_()
        fwd, inv = module.losses(obs, act, target)
        fwd.sum().backward(retain_graph=True)
        assert (target.grad is None or not target.grad.any()) == stop
        target.grad = None
        inv.sum().backward()
        assert target.grad.abs().sum() > 0  # the inverse loss still trains phi(b_{t+1})


def test_normalised_reward_divides_by_a_running_mean_saved_with_the_module():
    cfg = CuriosityConfig(normalise_reward=True)
    th.manual_seed(0)
    module = CuriosityModule(24, 1, cfg)
    trainer = CuriosityTrainer(module, cfg)
    assert "fwd_scale" in module.state_dict() and float(module.fwd_scale) == 0.0
    obs, act, nxt = _batch()
    raw, _ = module.losses(obs, act, nxt)
    r_a, first, _ = trainer.reward_and_update(obs, act, nxt)
    th.testing.assert_close(r_a[:, 0], raw.detach() / raw.detach().mean())
    assert float(module.fwd_scale) == pytest.approx(first)
    obs2, act2, nxt2 = _batch(seed=1)
    raw2, _ = module.losses(obs2, act2, nxt2)
    r_a2, second, _ = trainer.reward_and_update(obs2, act2, nxt2)
    th.testing.assert_close(r_a2[:, 0], raw2.detach() / first)
    assert float(module.fwd_scale) == pytest.approx(0.99 * first + 0.01 * second)


# ---- entropy, gradient steps, models ------------------------------------------------------------------
def _model(variant):
    planner = CIGRL(variant=variant)
    env = DummyVecEnv([lambda: planner.make_env(SPEC, 0)])
    return planner.build_model(env, get_profile("smoke"), 0)


def test_models_of_the_entropy_and_gradient_step_arms():
    default = _model("default")
    assert default.ent_coef == "auto" and default.target_entropy == -1.0
    assert float(default.log_ent_coef.detach().exp()) == 1.0
    arm = _model("ent_init0.1+target_ent_-2+grad_every2+curiosity_fixed+relative")
    assert float(arm.log_ent_coef.detach().exp()) == pytest.approx(0.1) and arm.target_entropy == -2.0
    assert arm.train_freq.frequency == 2 and arm.gradient_steps == 1
    assert arm.curiosity.inverse_target == "cos_sin" and arm.belief_dim == 26
    assert _model("grad2").gradient_steps == 2


# ---- variants: names, composition, folders --------------------------------------------------------------
def test_composed_variants_merge_in_order_and_name_folders_and_labels():
    cfg = CIGRL.variant_config("wo_curiosity+eta_2.5+reward_x0.1+log_std")
    assert not cfg.curiosity.enabled and cfg.curiosity.eta == 2.5 and cfg.reward.scale == 0.1
    assert cfg.gmm_features == GMMFeatures(log_std=True)
    assert CIGRL.variant_config("grad2+grad_every2").gradient_steps == 1  # the later part wins
    assert CIGRL.variant_config("reward_x2+reward_x0.5").reward.scale == 0.5
    assert merge_overrides({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}}) == {"a": {"b": 1, "c": 3}}
    for name in ("reward_x<x>", "ent_init<x>", "target_ent_<x>", "log_std", "curiosity_fixed", "grad2"):
        assert name in CIGRL.variant_choices()
    fixed = CIGRL.variant_config("curiosity_fixed").curiosity
    alone = [CIGRL.variant_config(v).curiosity for v in ("inverse_cos_sin", "stop_gradient_target", "normalised_r_a")]
    default = CIGRL.variant_config("default").curiosity
    assert [c.inverse_target for c in alone] == [fixed.inverse_target, default.inverse_target, default.inverse_target]
    assert [c.stop_gradient_target for c in alone] == [False, True, False] and fixed.stop_gradient_target
    assert [c.normalise_reward for c in alone] == [False, False, True] and fixed.normalise_reward
    variant = "log_std+relative+reward_x0.1"
    folder = training_dir("out", "env1", "cig_rl", variant, "smoke", 0)
    assert folder == Path(f"out/train/env1/cig_rl__{variant}/smoke-seed0")
    manifest = {"profile": {"name": "smoke"}, "variant": variant, "env": {"name": "env1"}}
    assert results_label(manifest, "env1") == f"{variant}-smoke"


@pytest.mark.parametrize("variant", ["log_std+nope", "log_std++relative", "reward_xabc", "target_ent_nan", "ent_init0"])
def test_a_bad_composed_or_parametric_variant_is_one_line_and_makes_no_folder(variant, tmp_path, capsys):
    with pytest.raises(ValueError, match="cig_rl variant .*choose one of default, ") as info:
        CIGRL(variant=variant)
    msg = str(info.value)
    assert repr(variant) in msg and "choose one of default, " in msg and "reward_x<x>" in msg and "\n" not in msg
    assert main(["train", "--agent", "cig_rl", "--env", "1", "--profile", "smoke", "--variant", variant,
                 "--out", str(tmp_path), "--no-progress"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
