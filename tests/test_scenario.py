"""Scenario generator and the frozen held-out eval sets."""

import hashlib
from importlib import resources

import numpy as np
import pytest

from ste_bench.envs import PRESETS, load_env
from ste_bench.sim.scenario import (
    FROZEN_EVAL_SIZE,
    frozen_checksums,
    frozen_eval_scenarios,
    frozen_file_name,
    sample_scenarios,
    scenarios_from_csv,
    scenarios_to_csv,
    train_scenarios,
)


@pytest.mark.parametrize("name", PRESETS)
def test_frozen_sets_match_their_checksums(name):
    data = resources.files("ste_bench.data").joinpath("scenarios", frozen_file_name(name)).read_bytes()
    assert hashlib.sha256(data).hexdigest() == frozen_checksums()[frozen_file_name(name)]
    assert len(frozen_eval_scenarios(load_env(name))) == FROZEN_EVAL_SIZE


@pytest.mark.parametrize("name", PRESETS)
def test_frozen_sets_are_the_generators_seed_zero_draw(name):
    """The frozen CSV is exactly what the seed tree gives: anyone can regenerate and check it."""
    env = load_env(name)
    assert scenarios_to_csv(sample_scenarios(env, FROZEN_EVAL_SIZE, seed=0)).encode() == (
        resources.files("ste_bench.data").joinpath("scenarios", frozen_file_name(name)).read_bytes()
    )


def test_scenarios_lie_in_their_ranges():
    env = load_env("env2")
    s = frozen_eval_scenarios(env)
    a = np.array([[x.xs, x.ys, x.q, x.D, x.tau, x.V, np.degrees(x.chi), x.start_x, x.start_y] for x in s])
    lows = [0, 0, 500, 1, 100, 0, 0, 0, 0]
    highs = [60, 60, 3000, 15, 1500, 5, 360, 60, 60]
    assert (a >= lows).all() and (a <= highs).all()


def test_fixed_positions_of_real_layouts():
    for s in frozen_eval_scenarios(load_env("real_b"))[:20]:
        assert (s.xs, s.ys, s.start_x, s.start_y) == (8.0, 4.0, 0.0, 0.0)


def test_each_scenario_depends_only_on_its_index():
    env = load_env("env1")
    whole = sample_scenarios(env, 10, seed=3)
    assert sample_scenarios(env, 4, seed=3, start=6) == whole[6:]


def test_train_and_eval_branches_and_seeds_differ():
    env = load_env("env1")
    ev = {(s.xs, s.ys) for s in sample_scenarios(env, 200)}
    tr = {(s.xs, s.ys) for s in train_scenarios(env, 200)}
    other = {(s.xs, s.ys) for s in sample_scenarios(env, 200, seed=1)}
    assert not (ev & tr) and not (ev & other)
    # Different envs give different streams even with equal ranges.
    assert sample_scenarios(load_env("env2"), 1)[0].xs != sample_scenarios(env, 1)[0].xs


def test_episode_rngs_are_reproducible_and_independent():
    s = sample_scenarios(load_env("env1"), 1)[0]
    a = [g.standard_normal(3) for g in s.episode_rngs()]
    b = [g.standard_normal(3) for g in s.episode_rngs()]
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], a[1])


def test_csv_round_trip_is_exact_and_corruption_is_caught():
    scen = sample_scenarios(load_env("env1"), 5, seed=7)
    text = scenarios_to_csv(scen)
    assert scenarios_from_csv(text) == scen
    with pytest.raises(ValueError, match="header"):
        scenarios_from_csv("a,b\n1,2\n")
    with pytest.raises(ValueError, match="fields"):
        scenarios_from_csv(text.rsplit(",", 2)[0] + "\n")


def test_bad_draw_arguments():
    env = load_env("env1")
    with pytest.raises(ValueError, match="n and start must be >= 0"):
        sample_scenarios(env, -1)
    with pytest.raises(ValueError, match="seed -2 must be >= 0"):
        sample_scenarios(env, 1, seed=-2)


def test_eval_scenarios_is_the_frozen_prefix_or_the_seeded_draw():
    from ste_bench.sim.scenario import eval_scenarios, frozen_eval_scenarios, sample_scenarios

    env = load_env("env1")
    assert eval_scenarios(env, 5) == frozen_eval_scenarios(env)[:5]
    assert eval_scenarios(env, 3, seed=7) == sample_scenarios(env, 3, seed=7)
    with pytest.raises(ValueError, match=r"1001 episodes exceed the 1000 frozen .* use eval_seed"):
        eval_scenarios(env, 1001, draw_hint="eval_seed")
