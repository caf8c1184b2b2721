"""The boundary rule (``EnvSpec.boundary``): "suite" (default: a move that would leave the area ends the
episode as a failure) and "clip" (the position is clipped to the area's edge and the move counts), in
the spec, its TOML key and fingerprint, and the runner."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from ste_bench.envs import BOUNDARY_RULES, EnvSpecError, load_env
from ste_bench.runner.episode import make_task, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios
from tests.planners_for_tests import ConstantHeading

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def env():
    # convergence never fires, so an episode ends only at the edge (suite) or at the step limit
    return load_env("env1").replace(n_particles=200, max_steps=12, convergence_threshold=1e-9)


@pytest.fixture(scope="module")
def near_west_edge(env):
    return dataclasses.replace(frozen_eval_scenarios(env)[0], start_x=env.x_range[0] + 3.0, start_y=30.0)


def test_the_rules_and_the_default():
    assert BOUNDARY_RULES == ("suite", "clip")
    assert load_env("env1").boundary == "suite" and load_env("env2").boundary == "suite"


def test_the_default_rule_stays_out_of_the_spec_so_committed_fingerprints_hold():
    for name in ("env1", "env2"):
        spec = load_env(name)
        assert "boundary" not in spec.to_dict()
        committed = json.loads((ROOT / "results" / name / "infotaxis" / "manifest.json").read_text())
        assert spec.fingerprint() == committed["config"]["env"]["fingerprint"]
        clipped = spec.replace(boundary="clip")
        assert clipped.to_dict()["boundary"] == "clip" and clipped.fingerprint() != spec.fingerprint()


@pytest.mark.parametrize("bad", ["wrap", "", "Clip", 1, None])
def test_an_unknown_rule_is_refused_in_one_line(bad):
    with pytest.raises(EnvSpecError, match="boundary") as info:
        load_env("env1").replace(boundary=bad)
    assert "\n" not in str(info.value) and "suite, clip" in str(info.value)


def test_the_toml_key_sets_the_rule(tmp_path):
    text = (ROOT / "ste_bench" / "envs" / "env1.toml").read_text()
    text = text.replace("[episode]\n", '[episode]\nboundary = "clip"\n').replace('name = "env1"', 'name = "env1_clip"')
    path = tmp_path / "env1_clip.toml"
    path.write_text(text)
    spec = load_env(path)
    assert spec.boundary == "clip"
    assert spec.replace(boundary="suite").to_dict() == {**load_env("env1").to_dict(), "name": "env1_clip"}
    path.write_text(text.replace('boundary = "clip"', 'boundary = "bounce"'))
    with pytest.raises(ValueError, match="boundary") as info:
        load_env(path)
    assert "\n" not in str(info.value)


def test_clip_to_area_clips_each_coordinate(env, near_west_edge):
    task = make_task(env.replace(boundary="clip"), near_west_edge)
    assert task.boundary == "clip"
    assert task.clip_to_area(-1.0, 30.0) == (0.0, 30.0)
    assert task.clip_to_area(61.5, -0.5) == (60.0, 0.0)
    assert task.clip_to_area(12.0, 34.0) == (12.0, 34.0)


def test_under_the_suite_rule_the_episode_ends_at_the_edge(env, near_west_edge):
    row = run_episode(ConstantHeading(), env, near_west_edge)
    assert (row["reason"], row["steps"]) == ("out_of_area", 1)


def test_under_clip_the_moves_count_and_the_agent_stays_on_the_edge(env, near_west_edge):
    positions = []
    row = run_episode(ConstantHeading(), env.replace(boundary="clip"), near_west_edge,
                      observer=lambda step, pos, z, belief: positions.append(pos))
    # 3 m from x_min with 2 m steps: the first move lands at 1 m, every later one is clipped to 0 m
    assert row["reason"] == "max_steps" and row["steps"] == env.max_steps
    assert row["n_decisions"] == env.max_steps and row["distance_m"] == env.max_steps * env.step_length
    assert [p[0] for p in positions[:3]] == [3.0, 1.0, 0.0]
    assert all(p == (0.0, 30.0) for p in positions[2:])


def test_under_clip_a_diagonal_heading_slides_along_the_edge(env, near_west_edge):
    positions = []
    heading = 3 * math.pi / 4  # toward -x and +y
    run_episode(ConstantHeading(heading=heading), env.replace(boundary="clip", max_steps=4), near_west_edge,
                observer=lambda step, pos, z, belief: positions.append(pos))
    dx, dy = env.step_length * math.cos(heading), env.step_length * math.sin(heading)
    # x: 3 -> 1.59 -> 0.17 -> clipped to 0 from the third move on; y keeps every move's full step
    assert [x for x, _ in positions[:3]] == pytest.approx([3.0, 3.0 + dx, 3.0 + 2 * dx])
    assert all(x == 0.0 for x, _ in positions[3:])
    assert [y for _, y in positions] == pytest.approx([30.0 + k * dy for k in range(5)])


def test_a_move_that_stays_inside_is_the_same_under_both_rules(env):
    s = frozen_eval_scenarios(env)[1]
    inside = dataclasses.replace(s, start_x=30.0, start_y=30.0)
    rows = [run_episode(ConstantHeading(heading=0.0), env.replace(max_steps=5, boundary=rule), inside)
            for rule in BOUNDARY_RULES]
    keep = ("reason", "steps", "error_m", "est_x", "est_y", "final_stat", "n_resamples")
    assert {k: rows[0][k] for k in keep} == {k: rows[1][k] for k in keep}
