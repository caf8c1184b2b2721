"""MVG-RDDPG (ste_bench.agents.mvg_rddpg): its 28-value state and Park's reward, a smoke training (small
networks: the test is about mechanics) that is saved, loaded through ``checkpoint=``, acts with its GRU
state carried across an episode and reset at the next, passes the planner contract and resumes after an
interruption; bad variants, foreign, corrupt and other-env checkpoints are refused in one line."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest

from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common import env as env_module
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.training import train
from ste_bench.agents.mvg_rddpg import agent as mvg_rddpg
from ste_bench.agents.mvg_rddpg.agent import MVGRDDPG, MVGEncoder, MVGRDDPGConfig
from ste_bench.belief.view import BeliefView
from ste_bench.envs import load_env
from ste_bench.runner.episode import make_task, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

from .helpers import Interrupted, assert_contract_and_round_trip, interrupt_after

ENV = load_env("env1")  # 60 m x 60 m, 300 steps
SMOKE = get_profile("smoke")
SMALL = {"net_arch": (16,), "gru_hidden": 8, "train_freq": 4}  # mechanics: small nets, a gradient step per 4 env steps


def _small() -> MVGRDDPG:
    planner = MVGRDDPG()
    planner.cfg = dataclasses.replace(planner.cfg, **SMALL)  # recorded in the manifest, rebuilt on loading
    return planner


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return _small().learn("env1", "smoke", tmp_path_factory.mktemp("mvg_rddpg"), seed=0, progress=False)


def _task():
    return make_task(ENV, frozen_eval_scenarios(ENV)[0])


def _belief(x, y, w=None) -> BeliefView:
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = np.full(x.shape, 1.0 / x.size) if w is None else np.asarray(w, float) / np.sum(w)
    return BeliefView(x, y, np.full(x.shape, 1000.0), w, np.array([60.0, 60.0, 5000.0]))


def test_the_state_layout_and_the_gmm_refit_after_a_resampling_only(monkeypatch):
    rng = np.random.default_rng(0)
    xy = np.vstack([np.array([15.0, 45.0]) + 1.0 * rng.standard_normal((1000, 2)),
                    np.array([40.0, 20.0]) + 1.0 * rng.standard_normal((600, 2)),
                    np.array([50.0, 50.0]) + 1.0 * rng.standard_normal((400, 2))])
    task = _task()
    enc = MVGEncoder()
    enc.reset(task)
    fits = []
    real = mvg_rddpg.fit_belief_gmm
    monkeypatch.setattr(mvg_rddpg, "fit_belief_gmm", lambda *a, **k: fits.append(1) or real(*a, **k))
    enc.readings = np.array([0.5, 3.0, 1.0])
    obs = enc.encode(_belief(xy[:, 0], xy[:, 1]), (30.0, 6.0), last_heading=math.pi / 2)
    assert enc.dim == 28 and obs.shape == (28,) and obs.dtype == np.float32 and ((obs >= 0) & (obs <= 1)).all()
    p = task.plume
    np.testing.assert_allclose(obs[:2], [((p.chi + math.pi) % (2 * math.pi) - math.pi) / (2 * math.pi) + 0.5,
                                         p.V / 20], atol=1e-6)
    np.testing.assert_allclose(obs[2:7], [1 / 300, 0.75, 0.03, 0.01, 0.03], atol=1e-6)  # max 1 step ago
    heavy, middle, light = obs[7:12], obs[12:17], obs[17:22]  # weight descending
    for comp, (x, y, w) in zip((heavy, middle, light), ((15, 45, 0.5), (40, 20, 0.3), (50, 50, 0.2)), strict=True):
        np.testing.assert_allclose(comp[:2], [x / 60, y / 60], atol=0.01)
        np.testing.assert_allclose(comp[2:4], [(1 / 60) ** 2] * 2, rtol=0.15)  # var of 1 m over the area^2
        assert comp[4] == pytest.approx(w, abs=0.01)
    np.testing.assert_allclose(obs[22:24], xy.mean(axis=0) / 60, atol=1e-6)
    np.testing.assert_allclose(obs[24:26], xy.var(axis=0) / 3600, rtol=1e-5)
    np.testing.assert_allclose(obs[26:], [0.5, 0.1], atol=1e-6)
    # New weights on the same particles (a filter update): the GMM features are held; moved particles
    # (a resampling): refitted.  A new maximum: 0 steps since it.
    enc.readings = np.array([0.5, 3.0, 1.0, 4.0])
    again = enc.encode(_belief(xy[:, 0], xy[:, 1], rng.random(2000)), (30.0, 6.0))
    np.testing.assert_array_equal(again[7:22], obs[7:22])
    assert len(fits) == 1 and again[2] == 0 and again[3] == 0.5  # no heading yet: a = 0
    enc.readings = np.array([0.5])
    moved = enc.encode(_belief(xy[:, 0] + 1.0, xy[:, 1]), (30.0, 6.0))
    assert len(fits) == 2 and moved[7] == pytest.approx(heavy[0] + 1 / 60, abs=2e-3)
    with pytest.raises(RuntimeError, match="readings"):  # encode consumed them
        enc.encode(_belief(xy[:, 0], xy[:, 1]), (30.0, 6.0))


def test_the_training_env_pays_parks_reward_and_computes_no_mutual_information(monkeypatch):
    def no_mi(*args, **kwargs):
        raise AssertionError("MVG-RDDPG's reward has no information term")

    monkeypatch.setattr(env_module, "information_term", no_mi)
    env = MVGRDDPG().make_env(ENV.replace(n_particles=300, max_steps=25), seed=2)
    obs, _ = env.reset()
    assert obs.shape == (28,) and env.observation_space.shape == (28,)
    cfg = MVGRDDPGConfig().reward
    rewards = []
    for a in np.linspace(-1, 1, 25, dtype=np.float32):
        obs, r, term, trunc, info = env.step(np.array([a]))
        z = env.pf.readings
        if info["reason"] == "converged":
            expected = cfg.success_bonus if info["is_success"] else 0.0
        else:
            expected = (cfg.out_of_area_penalty if info["refused_move"] else 0.0) + (
                cfg.new_max_bonus if z[-1] > max(z[:-1].max(), 0) else 0.0)
        assert r == pytest.approx(expected) and obs[5] == pytest.approx(np.clip(z[-1] / 100, 0, 1), abs=1e-6)
        rewards.append(r)
        if term or trunc:
            break
    assert 0.1 in [round(r, 6) for r in rewards]


def test_mvg_rddpg_trains_saves_loads_acts_and_passes_the_contract(trained, tmp_path):
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    assert m["agent"] == "mvg_rddpg" and m["status"] == "complete" and m["env_steps"] == SMOKE.total_steps
    assert m["grad_steps"] == (SMOKE.total_steps - SMOKE.learning_starts) // 4 and m["agent_config"]["gru_hidden"] == 8
    planner = MVGRDDPG(checkpoint=trained)
    from ste_bench.agents.mvg_rddpg.recurrent import RecurrentDDPG

    assert planner.model_class is RecurrentDDPG and planner.policy.observation_space.shape == (28,)
    assert planner.cfg.net_arch == (16,) and planner.policy.actor.hidden_size == 8
    headings = assert_contract_and_round_trip(planner, trained, tmp_path)
    assert len(headings) >= 2 and all(-math.pi <= h <= math.pi for h in headings)


def test_the_hidden_state_is_carried_across_an_episode_and_reset_at_the_next(trained):
    planner = MVGRDDPG(checkpoint=trained)
    task = _task()
    state = np.full(28, 0.5, np.float32)
    planner.reset(task, np.random.default_rng(0))
    first, second = planner.policy_action(state), planner.policy_action(state)
    assert not np.array_equal(first, second), "the second step sees the first one through h"
    planner.reset(task, np.random.default_rng(0))
    np.testing.assert_array_equal(planner.policy_action(state), first)
    # Same seeds, same episode, bit for bit; a deep copy (the runner's warm-up) shares the policy and acts alike.
    env = ENV.replace(n_particles=300, max_steps=8)
    s = frozen_eval_scenarios(env)[2]
    twin = copy.deepcopy(planner)
    assert twin.policy is planner.policy and twin._hidden is None
    rows = [run_episode(p, env, s) for p in (planner, twin, planner)]
    for key in ("steps", "reason", "est_x", "est_y", "error_m"):
        assert rows[0][key] == rows[1][key] == rows[2][key]


def test_refusals_are_one_line_and_touch_nothing(trained, tmp_path):
    for variant, needle in [("wide", "unknown mvg_rddpg variant"), ("seq_0", "seq_len=0"),
                            ("seq_abc", "needs a number"), ("wo_gru+seq_4", "needs the GRU")]:
        with pytest.raises(ValueError, match=needle) as info:
            MVGRDDPG(variant=variant)
        assert "\n" not in str(info.value)
        assert "choose one of default, wo_gru, park_env, info_obs, seq_<x>" in str(info.value)
    assert MVGRDDPG.variant_config("wo_gru+seq_1").recurrent is False
    assert MVGRDDPG.variant_config("seq_8").seq_len == 8
    with pytest.raises(ckpt.CheckpointError, match="mvg_rddpg") as info:
        CIGRL(checkpoint=trained)
    errors = [info.value]
    other = tmp_path / "other"
    other.mkdir()
    for name in (ckpt.MODEL_NAME, ckpt.MANIFEST_NAME):
        (other / name).write_bytes((trained / name).read_bytes())
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    (other / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, "agent": "pc_dqn"}))
    with pytest.raises(ckpt.CheckpointError, match="pc_dqn") as info:
        MVGRDDPG(checkpoint=other)
    errors.append(info.value)
    (other / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    (other / ckpt.MODEL_NAME).write_bytes((trained / ckpt.MODEL_NAME).read_bytes()[:-100])
    with pytest.raises(ckpt.CheckpointError, match="corrupt") as info:
        MVGRDDPG(checkpoint=other)
    errors.append(info.value)
    with pytest.raises(ckpt.CheckpointError, match="trained on env1, not env2") as info:
        ckpt.results_label(m, "env2")
    errors.append(info.value)
    assert ckpt.results_label(m, "env1") == "smoke"
    with pytest.raises(ValueError, match="Gaussian actor") as info:
        MVGRDDPG(checkpoint=trained, action="stochastic")
    errors.append(info.value)
    assert all("\n" not in str(e) for e in errors)


def test_training_resumes_and_a_folder_bound_to_another_config_is_refused_untouched(tmp_path):
    profile = dataclasses.replace(SMOKE, total_steps=88, checkpoint_every=40, learning_starts=20, max_steps=15,
                                  n_particles=150, batch_size=8)
    planner = _small()
    interrupt_after(planner, 60)
    with pytest.raises(Interrupted, match="stand-in kill at training env step 61"):
        train(planner, ENV, profile, seed=1, out_root=tmp_path, progress=False)
    directory = next((tmp_path / "train").rglob(ckpt.MANIFEST_NAME)).parent
    m = json.loads((directory / ckpt.MANIFEST_NAME).read_text())
    assert m["status"] == "failed" and m["env_steps"] == 40 and (directory / ckpt.BUFFER_NAME).exists()
    assert train(_small(), ENV, profile, seed=1, out_root=tmp_path, progress=False) == directory
    m2 = json.loads((directory / ckpt.MANIFEST_NAME).read_text())
    assert m2["status"] == "complete" and m2["env_steps"] == 88 and m2["resumes"] == 1
    sids = [int(r.split(",")[4]) for r in (directory / ckpt.LOG_NAME).read_text().splitlines()[1:]]
    assert sids == list(range(len(sids))), "the scenario stream restarts at the unfinished episode"
    before = {p.name: p.read_bytes() for p in directory.iterdir()}
    with pytest.raises(ckpt.CheckpointError, match="different") as info:
        train(MVGRDDPG(), ENV, profile, seed=1, out_root=tmp_path, progress=False)  # the default nets
    assert "\n" not in str(info.value)
    assert {p.name: p.read_bytes() for p in directory.iterdir()} == before, "nothing was overwritten"
