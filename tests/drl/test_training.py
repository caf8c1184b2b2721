"""Smoke training of CIG-RL: it trains, checkpoints, resumes after an interruption, loads and acts."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import torch as th

from ste_bench import check_planner
from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.profiles import get_profile
from ste_bench.agents.common.training import LOG_COLUMNS, train
from ste_bench.envs import load_env
from ste_bench.runner.episode import make_task, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

from .helpers import Interrupted, interrupt_after
from .smoke import smoke_checkpoint

SMOKE = get_profile("smoke")


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, "cig_rl")  # shared with the contract test: trained once


def test_smoke_training_writes_checkpoint_manifest_and_log(trained):
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    assert m["status"] == "complete" and m["profile"]["name"] == "smoke" and m["seed"] == 0
    assert m["env_steps"] == SMOKE.total_steps
    assert m["grad_steps"] == SMOKE.total_steps - SMOKE.learning_starts
    assert m["model_sha256"] == ckpt.sha256_file(trained / ckpt.MODEL_NAME)
    assert m["wall_time_s"] > 0 and m["git_commit"]
    assert not (trained / ckpt.BUFFER_NAME).exists(), "a finished run drops its replay buffer"
    lines = (trained / ckpt.LOG_NAME).read_text().splitlines()
    assert lines[0] == ",".join(LOG_COLUMNS)
    assert len(lines) - 1 == m["episodes"] >= 5
    r_a = [float(line.split(",")[LOG_COLUMNS.index("r_a_mean")]) for line in lines[1:]]
    assert any(math.isfinite(v) and v > 0 for v in r_a), "the auxiliary reward is logged once learning starts"


def test_training_changed_the_policy_and_the_loaded_planner_acts(trained):
    fresh = CIGRL()
    env = fresh.make_env(load_env("env1").replace(n_particles=SMOKE.n_particles, max_steps=SMOKE.max_steps), 0)
    from stable_baselines3.common.vec_env import DummyVecEnv

    init = fresh.build_model(DummyVecEnv([lambda: env]), SMOKE, seed=0)
    planner = CIGRL(checkpoint=str(trained))
    w0 = init.actor.latent_pi[0].weight.detach()
    w1 = planner.policy.actor.latent_pi[0].weight.detach()
    assert not th.allclose(w0, w1), "gradient steps must have moved the actor's weights"
    env1 = load_env("env1").replace(max_steps=20, n_particles=500)
    row = run_episode(planner, env1, frozen_eval_scenarios(env1)[0])
    assert row["planner"] == "cig_rl" and row["n_decisions"] >= 1
    check_planner(planner)


def test_loaded_planner_is_deterministic(trained):
    env1 = load_env("env1").replace(max_steps=15, n_particles=500)
    s = frozen_eval_scenarios(env1)[3]
    a = run_episode(CIGRL(checkpoint=str(trained)), env1, s)
    b = run_episode(CIGRL(checkpoint=str(trained / ckpt.MODEL_NAME)), env1, s)
    for key in ("steps", "reason", "est_x", "est_y", "error_m"):
        assert a[key] == b[key]


def test_training_resumes_from_its_last_checkpoint(tmp_path):
    profile = dataclasses.replace(SMOKE, total_steps=300, checkpoint_every=100, learning_starts=50)
    planner = CIGRL()
    interrupt_after(planner, 250)
    with pytest.raises(Interrupted, match="stand-in kill at training env step 251"):
        train(planner, load_env("env1"), profile, seed=3, out_root=tmp_path, progress=False)
    directory = next((tmp_path / "train").rglob(ckpt.MANIFEST_NAME)).parent
    m = json.loads((directory / ckpt.MANIFEST_NAME).read_text())
    assert m["status"] == "failed" and m["env_steps"] == 200  # the stand-in kill is an exception: stamped
    assert (directory / ckpt.BUFFER_NAME).exists()
    episodes_at_checkpoint = m["episodes"]

    again = train(CIGRL(), load_env("env1"), profile, seed=3, out_root=tmp_path, progress=False)
    assert again == directory
    m2 = json.loads((directory / ckpt.MANIFEST_NAME).read_text())
    assert m2["status"] == "complete" and m2["env_steps"] == 300 and m2["resumes"] == 1
    rows = (directory / ckpt.LOG_NAME).read_text().splitlines()[1:]
    episodes = [int(r.split(",")[0]) for r in rows]
    assert episodes == list(range(1, len(episodes) + 1)), "the log has each episode once, in order"
    sids = [int(r.split(",")[LOG_COLUMNS.index("scenario_id")]) for r in rows]
    assert sids[episodes_at_checkpoint] == episodes_at_checkpoint, "the stream restarts at the unfinished episode"
    assert sids == list(range(len(sids)))
    # A finished training is not redone; a different seed is a different folder, a different config refused.
    assert train(CIGRL(), load_env("env1"), profile, seed=3, out_root=tmp_path, progress=False) == directory
    other = dataclasses.replace(profile, batch_size=16)
    with pytest.raises(ckpt.CheckpointError, match="different"):
        train(CIGRL(), load_env("env1"), other, seed=3, out_root=tmp_path, progress=False)


def test_corrupt_or_foreign_checkpoints_get_clear_errors(trained, tmp_path):
    with pytest.raises(ckpt.CheckpointError, match="does not exist"):
        CIGRL(checkpoint=str(tmp_path / "nope"))
    bad = tmp_path / "bad"
    bad.mkdir()
    for name in (ckpt.MODEL_NAME, ckpt.MANIFEST_NAME):
        (bad / name).write_bytes((trained / name).read_bytes())
    (bad / ckpt.MODEL_NAME).write_bytes(b"not a zip")
    with pytest.raises(ckpt.CheckpointError, match="corrupt"):
        CIGRL(checkpoint=str(bad))
    # A broken zip whose manifest was edited to match still fails to load, with a one-line error.
    m = json.loads((bad / ckpt.MANIFEST_NAME).read_text())
    m["model_sha256"] = ckpt.sha256_file(bad / ckpt.MODEL_NAME)
    (bad / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    with pytest.raises(ckpt.CheckpointError, match="cannot be loaded"):
        CIGRL(checkpoint=str(bad))
    m["agent"] = "pc_dqn"
    (bad / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    with pytest.raises(ckpt.CheckpointError, match="pc_dqn"):
        CIGRL(checkpoint=str(bad))
    good = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    (bad / ckpt.MODEL_NAME).write_bytes((trained / ckpt.MODEL_NAME).read_bytes())
    (bad / ckpt.MANIFEST_NAME).write_text(json.dumps({**good, "agent_config": {"from_the_future": 1}}))
    with pytest.raises(ckpt.CheckpointError, match="incompatible"):
        CIGRL(checkpoint=str(bad))
    (bad / ckpt.MANIFEST_NAME).write_text("{trunc")
    with pytest.raises(ckpt.CheckpointError, match="not valid JSON"):
        CIGRL(checkpoint=str(bad))


def test_untrained_planner_refuses_to_act_with_a_clear_error():
    env1 = load_env("env1").replace(max_steps=5, n_particles=200)
    with pytest.raises(ValueError, match="--checkpoint"):  # the runner may wrap it in a PlannerError
        run_episode(CIGRL(), env1, frozen_eval_scenarios(env1)[0])
    with pytest.raises(ckpt.CheckpointError, match="--checkpoint"):
        CIGRL().reset(make_task(env1, frozen_eval_scenarios(env1)[0]), np.random.default_rng(0))


def test_actions_are_headings_in_radians(trained):
    planner = CIGRL(checkpoint=str(trained))
    env1 = load_env("env1").replace(max_steps=10, n_particles=300)
    from ste_bench.checker import run_probe_headings

    hs = run_probe_headings(planner, n_steps=5)
    assert all(-math.pi <= h <= math.pi for h in hs) and len(hs) >= 1
    assert np.isfinite(hs).all()
    del env1


@pytest.mark.slow
def test_evaluation_of_a_checkpoint_is_identical_for_one_and_two_workers(trained, tmp_path):
    from ste_bench.runner import records
    from ste_bench.runner.episode import TIMING_COLUMNS
    from ste_bench.runner.evaluate import evaluate

    env = load_env("env1").replace(n_particles=300, max_steps=12)
    scenarios = frozen_eval_scenarios(env)[:4]
    cfg = {"checkpoint": str(trained)}
    one = evaluate("cig_rl", cfg, env, scenarios, workers=1, out_dir=tmp_path / "a", progress=False)
    two = evaluate("cig_rl", cfg, env, scenarios, workers=2, out_dir=tmp_path / "b", progress=False)
    a = records.load_results(one.run_dir).drop(columns=list(TIMING_COLUMNS))
    b = records.load_results(two.run_dir).drop(columns=list(TIMING_COLUMNS))
    assert a.equals(b)


def test_training_env_is_deterministic_for_a_seed():
    spec = load_env("env2").replace(n_particles=300, max_steps=20)
    runs = []
    for _ in range(2):
        env = CIGRL().make_env(spec, seed=5)
        obs, _ = env.reset()
        trace = [obs.copy()]
        for a in np.linspace(-1, 1, 12, dtype=np.float32):
            obs, r, term, trunc, _ = env.step(np.array([a]))
            trace.append(np.append(obs, r))
            if term or trunc:
                break
        runs.append(np.concatenate(trace))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_folder_is_bound_to_its_config_before_the_first_checkpoint(tmp_path):
    planner = CIGRL()
    make_env = planner.make_env

    def failing_env(spec, seed):
        env = make_env(spec, seed)

        def step(action):
            raise KeyboardInterrupt("stand-in Ctrl-C in the first env step")

        env.step = step
        return env

    planner.make_env = failing_env
    with pytest.raises(KeyboardInterrupt, match="stand-in Ctrl-C in the first env step"):
        train(planner, load_env("env1"), SMOKE, seed=0, out_root=tmp_path, progress=False)
    other = dataclasses.replace(SMOKE, batch_size=16)
    with pytest.raises(ckpt.CheckpointError, match="different"):
        train(CIGRL(), load_env("env1"), other, seed=0, out_root=tmp_path, progress=False)
