"""The learned planners' evaluation options (``SB3Planner``'s ``action`` and ``feasible``): the defaults
change nothing, a stochastic policy is reproducible per seed and across workers, the circular-mean
heading against Monte Carlo and on the wrap-around case, the nearest feasible heading on hand cases,
and bad values are one line."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ste_bench.agents.cig_rl import CIGRL
from ste_bench.agents.common.actions import circular_mean_heading_action, nearest_feasible_heading
from ste_bench.envs import load_env
from ste_bench.registry import PlannerConfigError, make_planner
from ste_bench.runner.episode import TIMING_COLUMNS, make_task, run_episode
from ste_bench.sim.scenario import frozen_eval_scenarios

from .smoke import smoke_checkpoint

ENV = load_env("env1").replace(n_particles=300, max_steps=15)
SCENARIOS = frozen_eval_scenarios(ENV)[:4]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    return smoke_checkpoint(tmp_path_factory, "cig_rl")


def _row(planner, scenario) -> dict:
    row = run_episode(planner, ENV, scenario)
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def _headings(planner, scenario) -> list[float]:
    from ste_bench.runner.episode import _loop

    headings: list[float] = []
    _loop(planner, make_task(ENV, scenario), scenario, headings=headings)
    return headings


# ---- defaults ------------------------------------------------------------------------------------
def test_the_defaults_act_as_before_and_record_nothing_new(trained):
    plain = CIGRL(checkpoint=trained)
    explicit = CIGRL(checkpoint=trained, action="deterministic", feasible=False)
    assert set(plain.config()) == {"agent_config", "variant", "checkpoint"}
    assert explicit.config() == plain.config()
    import torch as th

    for scenario in SCENARIOS[:2]:
        # The pre-option act: the deterministic action of SB3's _predict, through heading_of.
        class Before(CIGRL):
            def act(self, obs):
                state = self.encoder.encode(obs.belief, obs.position)
                with th.no_grad():
                    a = self.policy._predict(th.as_tensor(state).unsqueeze(0), deterministic=True)
                return self.heading_of(a.cpu().numpy()[0])

        before = _headings(Before(checkpoint=trained), scenario)
        assert _headings(plain, scenario) == before == _headings(explicit, scenario)
        assert _row(plain, scenario) == _row(explicit, scenario)


def test_options_are_recorded_only_when_set(trained):
    cfg = CIGRL(checkpoint=trained, action="stochastic", feasible=True).config()
    assert cfg["action"] == "stochastic" and cfg["feasible"] is True
    assert "action" not in CIGRL(checkpoint=trained, feasible=True).config()


# ---- stochastic ----------------------------------------------------------------------------------
def test_stochastic_is_reproducible_per_seed_and_differs_from_deterministic(trained):
    a = CIGRL(checkpoint=trained, action="stochastic")
    b = CIGRL(checkpoint=trained, action="stochastic")
    det = CIGRL(checkpoint=trained)
    differs = False
    for scenario in SCENARIOS[:2]:
        ha = _headings(a, scenario)
        assert ha == _headings(b, scenario) == _headings(a, scenario)
        differs |= ha != _headings(det, scenario)
    assert differs
    # Sampling does not touch torch's global generator.
    import torch as th

    th.manual_seed(0)
    _headings(a, SCENARIOS[0])
    after = th.rand(1)
    th.manual_seed(0)
    assert th.equal(after, th.rand(1))


@pytest.mark.slow
def test_stochastic_feasible_rows_are_identical_for_one_and_two_workers(trained, tmp_path):
    from ste_bench.runner import records
    from ste_bench.runner.evaluate import evaluate

    cfg = {"checkpoint": str(trained), "action": "stochastic", "feasible": True}
    one = evaluate("cig_rl", cfg, ENV, SCENARIOS, workers=1, out_dir=tmp_path / "a", progress=False)
    two = evaluate("cig_rl", cfg, ENV, SCENARIOS, workers=2, out_dir=tmp_path / "b", progress=False)
    a = records.load_results(one.run_dir).drop(columns=list(TIMING_COLUMNS))
    b = records.load_results(two.run_dir).drop(columns=list(TIMING_COLUMNS))
    assert a.equals(b)


# ---- circular mean -------------------------------------------------------------------------------
def _monte_carlo_circular_mean(mean, std, n=2_000_000):
    theta = math.pi * np.tanh(mean + std * np.random.default_rng(0).standard_normal(n))
    return math.atan2(np.sin(theta).mean(), np.cos(theta).mean())


@pytest.mark.parametrize("mean, std", [(0.3, 0.5), (-0.8, 0.2), (0.1, 3.0), (-0.5, 5.0), (2.0, 1.0), (0.05, 1.2)])
def test_the_circular_mean_agrees_with_monte_carlo(mean, std):
    a = circular_mean_heading_action(mean, std)
    assert -1.0 < a <= 1.0
    error = math.remainder(math.pi * a - _monte_carlo_circular_mean(mean, std), 2 * math.pi)
    assert error == pytest.approx(0.0, abs=5e-3)


def test_the_circular_mean_is_the_mode_for_a_narrow_policy_and_minus_x_for_mass_at_both_ends():
    assert circular_mean_heading_action(0.4, 1e-4) == pytest.approx(math.tanh(0.4), abs=1e-6)
    assert circular_mean_heading_action(0.4, 0.0) == pytest.approx(math.tanh(0.4), abs=1e-12)
    # mean 0, std 3: the samples sit near a = +-1 (heading -x); the mode tanh(0) = 0 is +x.
    assert circular_mean_heading_action(0.0, 3.0) == 1.0
    assert abs(circular_mean_heading_action(0.01, 3.0)) == pytest.approx(1.0, abs=1e-3)
    for bad in [(float("nan"), 1.0), (0.0, -1.0), (0.0, float("inf"))]:
        with pytest.raises(ValueError, match="need finite mean, std >= 0"):
            circular_mean_heading_action(*bad)


def test_circular_mean_is_deterministic_recorded_and_reads_the_actor(trained):
    import torch as th

    planner = CIGRL(checkpoint=trained, action="circular_mean")
    assert planner.config()["action"] == "circular_mean"
    for scenario in SCENARIOS[:2]:
        assert _headings(planner, scenario) == _headings(planner, scenario)
    state = np.random.default_rng(3).normal(size=planner.make_encoder().dim).astype(np.float32)
    with th.no_grad():  # straight from SB3's actor, not through the planner's helper
        mean, log_std, _ = planner.policy.actor.get_action_dist_params(th.as_tensor(state).unsqueeze(0))
    expected = circular_mean_heading_action(float(mean[0, 0]), float(log_std.exp()[0, 0]))
    assert planner.circular_mean_action(state)[0] == np.float32(expected)


# ---- feasible ------------------------------------------------------------------------------------
BOX = dataclasses.replace(make_task(ENV, SCENARIOS[0]), area=(0.0, 10.0, 0.0, 10.0), step_length=2.0)


def _inside(task, pos, h) -> bool:
    return task.contains(*task.next_position(pos, h))


@pytest.mark.parametrize("pos, heading, expected", [
    # an edge (x = 9, one metre from x = 10): feasible where cos h <= 0.5, |h| >= 60 degrees
    ((9.0, 5.0), 0.0, math.pi / 3),                       # straight out: a tie, counter-clockwise wins
    ((9.0, 5.0), math.radians(10), math.pi / 3),
    ((9.0, 5.0), math.radians(-10), -math.pi / 3),
    # near a corner (9.5, 9.5): feasible where cos h <= 0.25 and sin h <= 0.25
    ((9.5, 9.5), math.pi / 4, math.pi - math.asin(0.25)),   # the diagonal: a tie (120.5 deg each way)
    ((9.5, 9.5), math.radians(50), math.pi - math.asin(0.25)),
    ((9.5, 9.5), math.radians(40), -math.acos(0.25)),
    # on the corner (10, 10): only the quadrant [pi, 3 pi / 2] stays inside
    ((10.0, 10.0), math.radians(10), -math.pi / 2),       # 100 deg clockwise against 170 counter-clockwise
    ((10.0, 10.0), math.radians(80), math.pi),
])
def test_the_nearest_feasible_heading_on_hand_cases(pos, heading, expected):
    assert not _inside(BOX, pos, heading)
    h = nearest_feasible_heading(BOX, pos, heading)
    assert _inside(BOX, pos, h)
    assert math.remainder(h - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_a_feasible_heading_is_kept_and_no_feasible_heading_changes_nothing():
    assert nearest_feasible_heading(BOX, (5.0, 5.0), 0.7) == 0.7
    tiny = dataclasses.replace(BOX, area=(0.0, 1.0, 0.0, 1.0))
    assert nearest_feasible_heading(tiny, (0.5, 0.5), 0.3) == 0.3


def test_feasible_never_leaves_the_area(trained):
    planner = CIGRL(checkpoint=trained, feasible=True)
    env = ENV.replace(max_steps=40)
    for scenario in frozen_eval_scenarios(env)[:3]:
        assert run_episode(planner, env, scenario)["reason"] != "out_of_area"


# ---- bad values ----------------------------------------------------------------------------------
@pytest.mark.parametrize("config, match", [
    ({"action": "greedy"}, r"action='greedy': choose one of deterministic, stochastic"),
    ({"feasible": "yes"}, r"feasible='yes': choose one of true, false"),
    ({"feasible": 1}, r"feasible=1: choose one of true, false"),
])
def test_bad_values_are_one_line(config, match):
    with pytest.raises(ValueError, match=match) as err:
        CIGRL(**config)
    assert "\n" not in str(err.value)
    with pytest.raises(PlannerConfigError, match=match) as err:
        make_planner("cig_rl", **config)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("action", ["stochastic", "circular_mean"])
def test_stochastic_and_circular_mean_need_a_gaussian_actor(tmp_path_factory, action):
    tiny = smoke_checkpoint(tmp_path_factory, "tests.drl.tiny_dqn:TinyDQN")
    from .tiny_dqn import TinyDQN

    with pytest.raises(ValueError, match=f"action='{action}' needs a policy with a Gaussian actor"):
        TinyDQN(checkpoint=tiny, action=action)
    assert np.isfinite(TinyDQN(checkpoint=tiny, feasible=True).config()["agent_config"]["learning_rate"])
