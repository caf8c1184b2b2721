"""The training protocol, the default of every learned planner: the DQN agents choose only the
headings that stay inside (exploring and greedy, training and evaluation), MVG-RDDPG's exploration noise
decays over a fixed number of env steps to a floor, and ``head_to_estimate`` never leaves the area."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ste_bench.agents.common.masking import feasible_heading_mask, masked_argmax
from ste_bench.agents.common.profiles import get_profile
from ste_bench.envs import load_env
from ste_bench.planner import Task
from ste_bench.registry import make_planner
from ste_bench.runner.episode import make_task, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

from .smoke import smoke_checkpoint

ENV = load_env("env1").replace(n_particles=300, max_steps=30)
CORNER = ENV.replace(start=(1.0, 1.0))  # two of the four axis moves leave the 60 m area


def _task(spec=CORNER) -> Task:
    return make_task(spec, frozen_eval_scenarios(spec)[0])


# ---- the mask -----------------------------------------------------------------------------------
def test_the_mask_is_the_runners_feasibility_test_heading_by_heading():
    task = _task()
    mask = feasible_heading_mask(task, (1.0, 1.0), 8)
    # Step 2 m: from (1, 1) the headings 0, pi/4 and pi/2 stay inside; -x and -y leave, and so do the
    # diagonals with a negative component.
    assert mask.tolist() == [True, True, True, False, False, False, False, False]
    assert feasible_heading_mask(task, (30.0, 30.0), 8).all()
    for k in range(8):
        h = 2 * math.pi * k / 8
        assert mask[k] == task.contains(*task.next_position((1.0, 1.0), h))


def test_masked_argmax_takes_the_best_feasible_and_the_first_on_a_tie():
    q = np.array([5.0, 1.0, 3.0, 3.0])
    assert masked_argmax(q, np.array([False, True, True, True])) == 2
    assert masked_argmax(q, np.ones(4, bool)) == 0


# ---- DQN agents: training never clips, evaluation never leaves ----------------------------------
class _Counter:
    """An SB3 callback counting the steps whose move would have left the area."""

    def __new__(cls):
        from stable_baselines3.common.callbacks import BaseCallback

        class Counter(BaseCallback):
            steps = 0
            border = 0

            def _on_step(self) -> bool:
                for info in self.locals["infos"]:
                    Counter.steps += 1
                    Counter.border += bool(info.get("clipped_move") or info.get("refused_move"))
                return True

        return Counter()


@pytest.mark.parametrize("mask", [True, False])
def test_a_masked_dqn_never_moves_into_the_edge_in_training_and_an_unmasked_one_does(mask):
    from stable_baselines3.common.vec_env import DummyVecEnv

    planner = make_planner("pc_dqn")
    planner.cfg = dataclasses.replace(planner.cfg, mask_infeasible=mask)
    vec_env = DummyVecEnv([lambda: planner.make_env(CORNER, 0)])
    model = planner.build_model(vec_env, get_profile("smoke"), 0)
    counter = _Counter()
    model.learn(300, callback=counter)  # the warm-up's random moves, then epsilon and greedy ones
    assert counter.steps == 300
    assert (counter.border == 0) if mask else (counter.border > 0)


def test_aid_rl_greedy_actions_are_masked_too():
    from stable_baselines3.common.vec_env import DummyVecEnv

    planner = make_planner("aid_rl")
    vec_env = DummyVecEnv([lambda: planner.make_env(CORNER, 0)])
    model = planner.build_model(vec_env, dataclasses.replace(get_profile("smoke"), learning_starts=20), 0)
    model.exploration_initial_eps = model.exploration_final_eps = 0.0  # greedy after the warm-up
    model._setup_model()
    counter = _Counter()
    model.learn(200, callback=counter)
    assert counter.steps == 200 and counter.border == 0


def test_a_masked_dqn_checkpoint_never_leaves_in_evaluation(tmp_path_factory):
    d = smoke_checkpoint(tmp_path_factory, "pc_dqn")
    planner = make_planner("pc_dqn", checkpoint=d)
    assert planner.cfg.mask_infeasible
    for scenario in frozen_eval_scenarios(CORNER)[:3]:
        row = run_episode(planner, CORNER, scenario)
        assert row["reason"] != "out_of_area"


# ---- MVG-RDDPG: noise over fixed env steps, to a floor ------------------------------------------
def test_mvg_rddpg_noise_decays_over_fixed_env_steps_to_its_floor_at_every_budget():
    from ste_bench.agents.mvg_rddpg.recurrent import RecurrentDDPG

    model = RecurrentDDPG.__new__(RecurrentDDPG)  # the schedule only: no env, no networks
    model.exploration_initial_std, model.exploration_fraction = 1.0, 0.1
    model.exploration_steps, model.exploration_final_std = 50_000, 0.1
    for total in (150_000, 50_000_000):
        model._total_timesteps = total
        stds = []
        for k in (0, 25_000, 50_000, 100_000):
            model.num_timesteps = k
            stds.append(model.exploration_std())
        assert stds == pytest.approx([1.0, 0.55, 0.1, 0.1])
    legacy = RecurrentDDPG.__new__(RecurrentDDPG)  # a model saved before: no such attributes
    legacy.exploration_initial_std, legacy.exploration_fraction = 1.0, 0.1
    legacy._total_timesteps, legacy.num_timesteps = 150_000, 7_500
    assert legacy.exploration_std() == pytest.approx(0.5)


def test_mvg_rddpg_config_refuses_a_floor_above_the_start():
    from ste_bench.agents.mvg_rddpg.agent import MVGRDDPGConfig

    with pytest.raises(ValueError, match=r"exploration_final_std=2\.0 must lie in"):
        MVGRDDPGConfig(exploration_final_std=2.0)
    with pytest.raises(ValueError, match="exploration_steps=-1 must be an integer"):
        MVGRDDPGConfig(exploration_steps=-1)


# ---- head_to_estimate stays inside ----------------------------------------------------------------
def test_head_to_estimate_never_leaves_the_area_and_without_stay_inside_it_does():
    """A wide jitter from a corner start sends many headings out; ``stay_inside`` turns each into the
    nearest one that stays (the rows made before the training protocol had ``stay_inside=False``)."""
    spec = CORNER.replace(max_steps=60)
    scenarios = frozen_eval_scenarios(spec)[:6]
    inside = [run_episode(make_planner("head_to_estimate", jitter=3.0), spec, s)["reason"] for s in scenarios]
    old = [run_episode(make_planner("head_to_estimate", jitter=3.0, stay_inside=False), spec, s)["reason"]
           for s in scenarios]
    assert "out_of_area" not in inside and "out_of_area" in old
