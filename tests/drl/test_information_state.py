"""The information state (``info_obs``): each candidate heading's expected information in the observation
of every learned planner, from the kernels Infotaxis uses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ste_bench.agents.common.encoders import MeanStdEncoder
from ste_bench.agents.common.information_state import (
    InformationState,
    evenly_spaced_headings,
    information_features,
)
from ste_bench.baselines.infotaxis import Infotaxis
from ste_bench.belief.view import BeliefView
from ste_bench.planner import Observation, Task
from ste_bench.registry import planner_class
from ste_bench.sim.plume import PlumeParams
from ste_bench.sim.sensor import SensorModel

AGENTS = ["pc_dqn", "aid_rl", "gmm_ig_rl", "agdc", "mvg_rddpg", "cig_rl"]


def make_task():
    return Task(env_name="hand", area=(0.0, 60.0, 0.0, 60.0), step_length=2.0, max_steps=300, success_radius=1.0,
                plume=PlumeParams(D=5.0, tau=500.0, V=1.0, chi=0.3), sensor=SensorModel(0.5, 0.4),
                n_particles=500, q_prior=(0.0, 5000.0), start=(30.0, 30.0),
                convergence_metric="position_std_m", convergence_threshold=0.1)


def random_belief(rng, n=500):
    w = rng.random(n)
    return BeliefView(rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(500, 3000, n), w / w.sum(),
                      np.array([60.0, 60.0, 5000.0]))


def infotaxis_scores(task, belief, position, n_headings):
    """Infotaxis's own I(p_k) of its feasible candidates (its config: n_headings, the default grid)."""
    planner = Infotaxis(n_headings=n_headings)
    planner.reset(task, np.random.default_rng(0))
    pos = np.asarray(position, dtype=float)
    obs = Observation(step=1, position=pos, reading=0.0, positions=pos[None, :], readings=np.zeros(1),
                      belief=belief)
    headings = evenly_spaced_headings(n_headings)
    landing = np.array([task.next_position(pos, h) for h in headings])
    inside = np.array([task.contains(*p) for p in landing])
    return planner.candidate_scores(obs, landing[inside]), inside


@pytest.mark.parametrize("seed", range(5))
def test_features_are_infotaxis_scores_scaled_by_the_largest(seed):
    rng = np.random.default_rng(seed)
    task, belief = make_task(), random_belief(rng)
    position = rng.uniform(5, 55, 2)
    mi, inside = infotaxis_scores(task, belief, position, 8)
    f = information_features(task, belief, position, evenly_spaced_headings(8))
    assert f.shape == (9,) and inside.all()
    np.testing.assert_allclose(f[:-1], mi / mi.max(), rtol=1e-12)
    assert f[-1] == pytest.approx(mi.max() / math.log(50), rel=1e-12) and 0 < f[-1] <= 1
    assert int(np.argmax(f[:-1])) == int(np.argmax(mi))  # the best heading is Infotaxis's


def test_a_move_out_of_the_area_scores_zero():
    rng = np.random.default_rng(1)
    task, belief = make_task(), random_belief(rng)
    position = (59.0, 30.0)  # east (k = 0) leaves the area
    mi, inside = infotaxis_scores(task, belief, position, 4)
    f = information_features(task, belief, position, evenly_spaced_headings(4))
    assert list(inside) == [False, True, True, True] and f[0] == 0.0
    np.testing.assert_allclose(f[1:4], mi / mi.max(), rtol=1e-12)


def test_no_information_anywhere_is_all_zero():
    """Every particle at one point: the next reading says nothing new, so I = 0 for every heading."""
    task = make_task()
    n = 50
    belief = BeliefView(np.full(n, 20.0), np.full(n, 20.0), np.full(n, 1000.0), np.full(n, 1.0 / n),
                        np.array([60.0, 60.0, 5000.0]))
    f = information_features(task, belief, (30.0, 30.0), evenly_spaced_headings(8))
    np.testing.assert_allclose(f, 0.0, atol=1e-9)


def test_the_layout_is_base_belief_then_information_then_position():
    rng = np.random.default_rng(2)
    task, belief = make_task(), random_belief(rng)
    base, wrapped = MeanStdEncoder(), InformationState(MeanStdEncoder(), evenly_spaced_headings(8))
    base.reset(task)
    wrapped.reset(task)
    position = (12.0, 40.0)
    plain, state = base.encode(belief, position), wrapped.encode(belief, position)
    assert wrapped.dim == base.dim + 9 and state.dtype == np.float32
    np.testing.assert_array_equal(state[:base.belief_dim], plain[:-2])
    np.testing.assert_array_equal(state[-2:], plain[-2:])
    expected = information_features(task, belief, position, evenly_spaced_headings(8)).astype(np.float32)
    np.testing.assert_array_equal(state[base.belief_dim:-2], expected)


@pytest.mark.parametrize("agent", AGENTS)
def test_every_learned_planner_has_the_variant_and_its_default_is_unchanged(agent):
    cls = planner_class(agent)
    default, info = cls(), cls(variant="info_obs")
    own = 8  # the continuous-heading agents' 8 evenly spaced headings, and every DQN agent's default count
    assert info.state_encoder().dim == default.state_encoder().dim + own + 1
    assert info.config_dict()["info_obs"] is True
    assert "info_obs" not in default.config_dict()  # the committed folders stay bound to the default
    assert type(default.state_encoder()) is type(default.make_encoder())


def test_a_dqn_agent_uses_its_own_headings():
    cls = planner_class("pc_dqn")
    planner = cls(variant="info_obs+headings_4")
    np.testing.assert_allclose(planner.information_headings(), evenly_spaced_headings(4))
    assert planner.state_encoder().dim == cls(variant="headings_4").state_encoder().dim + 5


@pytest.mark.parametrize("agent", AGENTS)
def test_the_training_env_observes_the_information_state(agent):
    from ste_bench.envs import load_env

    planner = planner_class(agent)(variant="info_obs")
    env = planner.make_env(load_env("env1").replace(n_particles=200, max_steps=5), seed=0)
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape == planner.observation_space().shape
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
