"""One episode: the training env and the evaluation loop drive the same ``runner.stepper.EpisodeStepper``.

* The training env follows the runner's episode: driven with the headings a planner took in
  ``run_episode``, it visits the same positions, takes the same readings and ends for the same reason.
* A training of a fixed seed gives the train_log.csv it gave before the env drove the stepper
  (``tests/data/smoke_train_logs.json``: smoke trainings on env1, the wall-clock column left out),
  on the CPU kind those logs were made on (the kernels round differently in the last bits elsewhere).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from ste_bench import make_planner, provenance
from ste_bench.agents.common.env import STEEnv
from ste_bench.agents.common.env_rules import EnvRules
from ste_bench.agents.common.rewards import RewardConfig
from ste_bench.envs import load_env
from ste_bench.registry import planner_class
from ste_bench.runner.episode import _loop, make_task
from ste_bench.sim.mismatch import TruePlume
from ste_bench.sim.scenario import sample_scenarios

GOLDEN = Path(__file__).resolve().parent.parent / "data" / "smoke_train_logs.json"


class _HeadingAsIs:
    """An action set whose action is the heading itself (rad), so the env takes the runner's exact headings."""

    def space(self):
        import gymnasium as gym

        return gym.spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float64)

    def heading(self, action) -> float:
        return float(np.asarray(action).reshape(-1)[0])


class _Recorder:
    """Wraps a planner: records the observations it was shown."""

    def __init__(self, planner):
        self.inner, self.positions, self.readings = planner, [], []
        self.name = planner.name

    def reset(self, task, rng):
        self.inner.reset(task, rng)

    def act(self, obs):
        self.positions.append(tuple(obs.position))
        self.readings.append(obs.reading)
        return self.inner.act(obs)


@pytest.mark.parametrize("boundary", ["clip", "suite"])
def test_the_training_env_follows_the_runners_episode(boundary):
    env = load_env("env1").replace(n_particles=300, max_steps=40, boundary=boundary)
    for scenario in sample_scenarios(env, 3, seed=11):
        rec, headings = _Recorder(make_planner("random_heading")), []
        out = _loop(rec, make_task(env, scenario), scenario, headings=headings, truth=TruePlume(scenario, env))
        reward = RewardConfig(out_of_area_ends_episode=True)  # the evaluation rule under "suite"
        gym = STEEnv(env, reward=reward, actions=_HeadingAsIs())
        gym.reset(options={"scenario": scenario})
        seen = []
        for h in headings:
            seen.append(((gym.x, gym.y), float(gym.pf.readings[-1])))
            _, _, terminated, truncated, info = gym.step(np.array([h]))
            if terminated or truncated:
                break
        assert [p for p, _ in seen] == [tuple(map(float, p)) for p in rec.positions[:len(seen)]]
        assert [z for _, z in seen] == rec.readings[:len(seen)]
        assert gym.steps == out["steps"] and info["reason"] == out["reason"]


def _train(name: str, variant: str, suite: bool, seed: int, out: Path) -> str:
    planner = planner_class(name)(variant=variant)
    if suite:  # the suite's rule in training: refused moves (and no heading mask, so some are refused)
        planner.cfg = dataclasses.replace(planner.cfg, env_rules=EnvRules())
        if hasattr(planner.cfg, "mask_infeasible"):
            planner.cfg = dataclasses.replace(planner.cfg, mask_infeasible=False)
    log = (planner.learn("env1", "smoke", out, seed=seed, progress=False) / "train_log.csv").read_text()
    return "\n".join(",".join(r.split(",")[:3] + r.split(",")[4:]) for r in log.splitlines()) + "\n"


CASES = [("pc_dqn", "default", False, 0), ("cig_rl", "default", False, 0), ("mvg_rddpg", "default", False, 0),
         ("pc_dqn", "suite", True, 1)]
SLOW_CASES = [("agdc", "default", False, 0), ("gmm_ig_rl", "default", False, 0), ("aid_rl", "default", False, 0),
              ("pc_dqn", "info_obs", False, 0), ("agdc", "shi_env", False, 0), ("cig_rl", "suite", True, 1)]


def _check(case, tmp_path):
    golden = json.loads(GOLDEN.read_text())
    if golden["cpu"] != provenance.cpu_kind():
        pytest.skip(f"the logs were made on {golden['cpu']}, this is {provenance.cpu_kind()}")
    name, variant, suite, seed = case
    assert _train(name, "default" if suite else variant, suite, seed, tmp_path) == golden["logs"][f"{name}/{variant}"]


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_a_fixed_seed_trains_as_before(case, tmp_path):
    _check(case, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW_CASES, ids=[f"{c[0]}-{c[1]}" for c in SLOW_CASES])
def test_a_fixed_seed_trains_as_before_every_agent(case, tmp_path):
    _check(case, tmp_path)
