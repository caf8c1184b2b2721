"""The episode loop of Sec. V-A: stop rules, row fields, determinism, planner errors."""

import dataclasses
import math

import numpy as np
import pytest

from ste_bench import load_env, make_planner
from ste_bench.checker import run_probe_headings
from ste_bench.runner.episode import (
    REASONS,
    ROW_COLUMNS,
    TIMING_COLUMNS,
    PlannerError,
    make_task,
    run_episode,
)
from ste_bench.sim.scenario import frozen_eval_scenarios
from tests.planners_for_tests import Circler, ConstantHeading, ReturnsNaNLater, ReturnsText


@pytest.fixture(scope="module")
def env():
    return load_env("env1").replace(n_particles=200, max_steps=15)


@pytest.fixture(scope="module")
def scenarios(env):
    return frozen_eval_scenarios(env)[:4]


def _non_timing(row):
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def test_row_has_every_column_and_consistent_fields(env, scenarios):
    row = run_episode(Circler(), env, scenarios[0], variant="v1")
    assert tuple(row) == ROW_COLUMNS
    assert row["reason"] in REASONS
    assert row["variant"] == "v1" and row["env"] == "env1" and row["planner"] == "circler"
    assert row["distance_m"] == row["steps"] * env.step_length
    s = scenarios[0]
    assert row["error_m"] == pytest.approx(math.hypot(row["est_x"] - s.xs, row["est_y"] - s.ys))
    assert row["success"] == (row["converged"] and row["error_m"] <= env.success_radius)
    assert row["converged"] == (row["reason"] == "converged")
    assert row["n_decisions"] >= row["steps"]
    assert row["decision_time_max_s"] >= row["decision_time_p95_s"] > 0


def test_episode_is_deterministic_given_the_scenario(env, scenarios):
    for s in scenarios[:2]:
        a = run_episode(Circler(), env, s)
        b = run_episode(Circler(), env, s)
        assert _non_timing(a) == _non_timing(b)


def test_max_steps_stop(env, scenarios):
    short = env.replace(max_steps=3, convergence_threshold=1e-9)
    row = run_episode(Circler(), short, scenarios[1])  # seeded: this circler stays inside for its 3 moves
    assert row["reason"] == "max_steps"
    assert row["steps"] == 3 and row["n_decisions"] == 3


def test_out_of_area_is_recorded_and_the_agent_does_not_move(env, scenarios):
    near_edge = dataclasses.replace(scenarios[0], start_x=env.x_range[0] + 3.0, start_y=30.0)
    row = run_episode(ConstantHeading(), env.replace(convergence_threshold=1e-9), near_edge)
    # 3 m from x_min with 2 m steps: one move lands at 1 m, the next would reach -1 m.
    assert row["reason"] == "out_of_area"
    assert row["steps"] == 1 and row["n_decisions"] == 2
    assert row["distance_m"] == env.step_length
    assert not row["success"] and not row["converged"]


def test_convergence_on_first_reading_gives_nan_decision_times(env, scenarios):
    row = run_episode(Circler(), env.replace(convergence_threshold=1e9), scenarios[0])
    assert row["reason"] == "converged" and row["steps"] == 0 and row["n_decisions"] == 0
    assert math.isnan(row["decision_time_mean_s"])


@pytest.mark.parametrize("planner", [ReturnsNaNLater(), ReturnsText()])
def test_bad_heading_raises_naming_the_planner(env, scenarios, planner):
    with pytest.raises(PlannerError, match=planner.name):
        run_episode(planner, env.replace(convergence_threshold=1e-9), scenarios[0])


def test_make_task_carries_the_scenario_plume_and_start(env, scenarios):
    task = make_task(env, scenarios[2])
    assert task.plume == scenarios[2].plume
    assert task.start == (scenarios[2].start_x, scenarios[2].start_y)
    assert task.area == env.area and task.n_particles == env.n_particles


def test_observation_is_read_only():
    seen = []

    class Grabber(Circler):
        name = "grabber"

        def act(self, obs):
            seen.append(obs)
            return super().act(obs)

    run_probe_headings(Grabber(), n_steps=2)
    obs = seen[-1]
    for arr in (obs.position, obs.positions, obs.readings, obs.belief.x, obs.belief.weights):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    assert obs.positions.shape[1] == 2 and obs.positions.shape[0] == obs.readings.shape[0]


def test_probe_headings_are_repeatable_and_seeded():
    a = run_probe_headings(make_planner("random_heading"), n_steps=4, seed=1)
    b = run_probe_headings(make_planner("random_heading"), n_steps=4, seed=1)
    c = run_probe_headings(make_planner("random_heading"), n_steps=4, seed=2)
    assert a == b and a != c and len(a) == 4
    assert all(isinstance(h, float) and np.isfinite(h) for h in a)


def test_probe_headings_with_a_given_task(env, scenarios):
    task = make_task(env, scenarios[0])
    h = run_probe_headings(Circler(), n_steps=3, seed=5, task=task)
    assert h == run_probe_headings(Circler(), n_steps=3, seed=5, task=task)
    assert 1 <= len(h) <= 3


def test_warm_up_leaves_the_planner_untouched():
    from ste_bench.baselines.reference import RandomHeading
    from ste_bench.envs import load_env
    from ste_bench.runner.episode import warm_up
    from ste_bench.sim.scenario import frozen_eval_scenarios

    env = load_env("env1").replace(n_particles=200)
    planner = RandomHeading()
    warm_up(planner, env, frozen_eval_scenarios(env)[0])
    assert not hasattr(planner, "task"), "warm_up must drive a copy, never the planner itself"
