"""AGDC (ste_bench.agents.agdc): its goal detector ends the episode through the runner's cessation
(``planner.STOP``) and the training env's stop rule, with Shi's reward; a smoke training that is saved,
loaded through ``checkpoint=``, acts and passes the planner contract; an unknown variant, another
agent's or env's checkpoint and a corrupt one are refused in one line, with nothing written."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from ste_bench.agents.agdc import AGDC, AGDCConfig, GoalDetector
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.profiles import get_profile
from ste_bench.belief.view import BeliefView
from ste_bench.checker import run_probe_headings
from ste_bench.cli import main
from ste_bench.envs import load_env
from ste_bench.planner import STOP
from ste_bench.runner.episode import run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

from .helpers import assert_contract_and_round_trip, assert_run_refuses, copy_checkpoint
from .smoke import smoke_checkpoint

ENV = load_env("env1")
SMALL = ENV.replace(n_particles=200, max_steps=20)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, "agdc")  # shared with test_planner_contract


def _belief(spread: float) -> BeliefView:
    rng = np.random.default_rng(0)
    x, y = 30.0 + spread * rng.standard_normal(500), 20.0 + spread * rng.standard_normal(500)
    return BeliefView(x, y, np.full(500, 1000.0), np.full(500, 1 / 500), np.array([60.0, 60.0, 5000.0]))


def test_the_goal_detector_is_the_position_spread_below_zeta():
    tight, wide = _belief(0.05), _belief(3.0)
    assert tight.position_std < 0.2 < wide.position_std
    assert GoalDetector(0.2)(tight) and not GoalDetector(0.2)(wide)
    assert not GoalDetector(0.0)(tight)  # zeta 0: no cessation


def test_agdc_trains_saves_loads_acts_and_passes_the_contract(trained, tmp_path):
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    assert m["agent"] == "agdc" and m["status"] == "complete" and m["env_steps"] == get_profile("smoke").total_steps
    assert m["agent_config"]["zeta"] == 0.2 and m["agent_config"]["encoder"] == "mean_std"
    planner = AGDC(checkpoint=trained)
    from stable_baselines3 import DQN

    from ste_bench.agents.common.masking import masked_dqn_class

    assert planner.model_class is masked_dqn_class() and issubclass(planner.model_class, DQN)
    assert planner.policy.observation_space.shape == (8,)
    headings = assert_contract_and_round_trip(planner, trained, tmp_path)
    assert headings and all(math.isclose((h / (2 * math.pi / 8)) % 1, 0, abs_tol=1e-12) for h in headings)


def test_a_detected_goal_is_a_stop_in_the_runner_and_in_the_training_env(trained):
    planner = AGDC(checkpoint=trained)
    planner.cfg = dataclasses.replace(planner.cfg, zeta=100.0)  # the flat prior's ~24 m spread is a "goal"
    row = run_episode(planner, SMALL, frozen_eval_scenarios(SMALL)[0])
    assert row["reason"] == "stopped" and row["steps"] == 0 and row["n_decisions"] == 1
    assert run_probe_headings(planner, n_steps=3) == [STOP]
    # Training: the same detector ends the episode after the first step, with Shi's +100.
    env = AGDC(variant="zeta_100").make_env(SMALL, seed=0)
    env.reset()
    _, reward, terminated, truncated, info = env.step(0)
    assert (reward, terminated, truncated, info["reason"]) == (100.0, True, False, "stopped")
    env = AGDC(variant="no_cessation").make_env(SMALL, seed=0)
    env.reset()
    steps = [env.step(2) for _ in range(3)]
    assert [s[1] for s in steps] == [-1.0] * 3 and not any(s[2] or s[3] for s in steps)


def test_variants_are_data():
    assert AGDC.variant_config("default") == AGDCConfig()
    assert AGDC.variant_config("no_cessation").zeta == 0.0
    cig = AGDC.variant_config("cig_reward")
    assert cig.shi_reward is False and cig.reward.information is True
    cfg = AGDC.variant_config("zeta_0.5+headings_16")
    assert (cfg.zeta, cfg.n_headings) == (0.5, 16) and AGDC(variant="headings_4").make_encoder().dim == 8


def test_bad_variants_are_refused_in_one_line_and_train_makes_no_folder(tmp_path, capsys):
    for variant, needle in [("wide", "unknown agdc variant"), ("zeta_-1", "zeta=-1.0"), ("zeta_nan", "zeta=nan"),
                            ("headings_1", "n_headings=1"), ("zeta_abc", "needs a number")]:
        with pytest.raises(ValueError, match=needle) as info:
            AGDC(variant=variant)
        assert "\n" not in str(info.value)
        assert "choose one of default, no_cessation, info_obs, cig_reward" in str(info.value)
    assert main(["train", "--agent", "agdc", "--env", "1", "--profile", "smoke", "--variant", "wide",
                 "--out", str(tmp_path), "--no-progress"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and list(tmp_path.iterdir()) == []


def test_another_agents_or_envs_and_corrupt_checkpoints_are_refused_in_one_line(trained, tmp_path, capsys):
    def copy(name: str, **manifest) -> str:
        return copy_checkpoint(trained, tmp_path, name, **manifest)

    def refused(path: str, needle: str) -> None:
        with pytest.raises(ckpt.CheckpointError, match=needle) as info:
            AGDC(checkpoint=path)
        assert "\n" not in str(info.value)

    refused(copy("other_agent", agent="pc_dqn"), "pc_dqn")
    corrupt = copy("corrupt")
    (tmp_path / "corrupt" / ckpt.MODEL_NAME).write_bytes(b"not a zip")
    refused(corrupt, "corrupt")
    m = json.loads((tmp_path / "corrupt" / ckpt.MANIFEST_NAME).read_text())
    m["model_sha256"] = ckpt.sha256_file(tmp_path / "corrupt" / ckpt.MODEL_NAME)  # matches the broken zip
    (tmp_path / "corrupt" / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    refused(corrupt, "cannot be loaded")
    # ste-bench run: another env's checkpoint and a corrupt one, one line each, no results written.
    env2 = copy("env2", env={**m["env"], "name": "env2"})
    assert_run_refuses("agdc", tmp_path, [(env2, "trained on env2, not env1"), (corrupt, "cannot be loaded")], capsys)
