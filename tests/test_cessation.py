"""Cessation: a planner may return ``planner.STOP`` to end its own episode (AGDC's goal detection is one
user).  The runner makes no move, scores the estimate of the belief it showed the planner and records
the reason ``stopped``; the checker accepts it; the training env has the same rule (a cessation
action, or the agent's stop rule after a step).  Planners that never stop are unaffected (the
committed rows reproduce: ``scripts/check_reproduces.py``)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from ste_bench import Planner, check_planner, load_env
from ste_bench.checker import run_probe_headings
from ste_bench.planner import STOP, Stop
from ste_bench.runner.episode import DECLARED_REASONS, REASONS, TIMING_COLUMNS, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

ENV = load_env("env1").replace(n_particles=200, max_steps=15, convergence_threshold=1e-9)


class StopAfter(Planner):
    """Heads toward the area's centre for ``moves`` decisions, then returns STOP."""

    name = "stop_after"

    def __init__(self, moves: int):
        self.moves = moves

    def act(self, obs):
        if obs.step >= self.moves:
            return STOP
        x0, x1, y0, y1 = self.task.area
        return math.atan2(0.5 * (y0 + y1) - obs.position[1], 0.5 * (x0 + x1) - obs.position[0])


def _non_timing(row):
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def test_stop_is_one_picklable_non_number():
    assert Stop() is STOP and repr(STOP) == "STOP"
    assert pickle.loads(pickle.dumps(STOP)) is STOP
    with pytest.raises(TypeError, match="not 'Stop'"):
        float(STOP)
    assert "stopped" in REASONS and DECLARED_REASONS == ("converged", "stopped")


def test_a_stop_scores_the_belief_of_that_decision_and_makes_no_move():
    scenario = frozen_eval_scenarios(ENV)[0]
    stopped = run_episode(StopAfter(3), ENV, scenario)
    # The same three moves ended by the step limit: the same belief, so the same estimate, bit for bit.
    limited = run_episode(StopAfter(99), ENV.replace(max_steps=3), scenario)
    assert stopped["reason"] == "stopped" and limited["reason"] == "max_steps"
    assert stopped["steps"] == 3 and stopped["distance_m"] == 3 * ENV.step_length
    assert stopped["n_decisions"] == 4 and limited["n_decisions"] == 3  # the stop is a timed decision
    same = ("est_x", "est_y", "error_m", "final_stat", "n_resamples", "steps")
    assert all(stopped[k] == limited[k] for k in same)
    assert not stopped["converged"] and not stopped["success"]  # 3 m from the source is no success at 1 m
    assert _non_timing(run_episode(StopAfter(3), ENV, scenario)) == _non_timing(stopped)  # deterministic


def test_a_stop_declares_the_estimate_so_it_can_succeed():
    scenario = frozen_eval_scenarios(ENV)[1]
    wide = ENV.replace(success_radius=1e3)
    row = run_episode(StopAfter(0), wide, scenario)
    assert row["reason"] == "stopped" and row["steps"] == 0 and row["n_decisions"] == 1
    assert row["success"] and not row["converged"]
    assert not run_episode(StopAfter(99), wide.replace(max_steps=1), scenario)["success"]  # max_steps: none


def test_the_runner_rules_come_before_the_planner():
    row = run_episode(StopAfter(0), ENV.replace(convergence_threshold=1e9), frozen_eval_scenarios(ENV)[0])
    assert row["reason"] == "converged" and row["n_decisions"] == 0


def test_the_checker_accepts_a_stop_as_the_last_value():
    check_planner(StopAfter(2))
    headings = run_probe_headings(StopAfter(2), n_steps=5)
    assert len(headings) == 3 and headings[-1] is STOP and all(isinstance(h, float) for h in headings[:2])


def test_the_training_env_has_a_cessation_action_and_a_stop_rule():
    from ste_bench.agents.common.encoders import MeanStdEncoder
    from ste_bench.agents.common.env import STEEnv
    from ste_bench.agents.common.rewards import RewardConfig

    cheap = RewardConfig(information=False)  # no I(p): nothing here needs it (and it saves a JIT compile)

    class HeadingsOrStop:  # action 0: STOP, action 1: heading 0
        def space(self):
            import gymnasium as gym

            return gym.spaces.Discrete(2)

        def heading(self, action):
            return STOP if int(action) == 0 else 0.0

    small = ENV.replace(max_steps=30)
    env = STEEnv(small, MeanStdEncoder(), cheap, seed=0, actions=HeadingsOrStop())
    env.reset()
    n = env.pf.readings.shape[0]
    obs, reward, terminated, truncated, info = env.step(0)
    assert (terminated, truncated, info["reason"]) == (True, False, "stopped")
    assert env.pf.readings.shape[0] == n and reward == (10.0 if info["is_success"] else 0.0)  # no reading
    assert obs.shape == (8,) and math.isfinite(info["error_m"])
    # The stop rule: asked after each step's update; here it fires on the second one.
    calls = []
    env = STEEnv(small, MeanStdEncoder(), cheap, seed=0, actions=HeadingsOrStop(),
                 cessation=lambda belief: calls.append(belief) or len(calls) >= 2)
    env.reset()
    assert env.step(1)[2:4] == (False, False)
    _, _, terminated, _, info = env.step(1)
    assert terminated and info["reason"] == "stopped" and len(calls) == 2
    # Without either, the env is the default env: the same rewards and observations.
    a = STEEnv(small, MeanStdEncoder(), cheap, seed=3)
    b = STEEnv(small, MeanStdEncoder(), cheap, seed=3, cessation=None)
    a.reset(), b.reset()
    for action in ([0.5], [-0.25], [1.0]):
        ra, rb = a.step(np.array(action, np.float32)), b.step(np.array(action, np.float32))
        assert ra[1] == rb[1] and np.array_equal(ra[0], rb[0])


def test_the_planner_observation_of_the_training_env_is_the_runner_view():
    from ste_bench.agents.common.encoders import MeanStdEncoder
    from ste_bench.agents.common.env import STEEnv
    from ste_bench.agents.common.rewards import RewardConfig

    env = STEEnv(ENV.replace(max_steps=30), MeanStdEncoder(), RewardConfig(information=False), seed=0)
    env.reset()
    env.step(np.array([0.5], np.float32))
    obs = env.planner_observation()
    assert obs.step == 1 and obs.belief is env.belief and obs.reading == env.pf.readings[-1]
    assert tuple(obs.position) == (env.x, env.y) and obs.readings.shape == (2,) and not obs.positions.flags.writeable
