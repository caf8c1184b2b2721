"""Infotaxis and Entrotaxis behaviour on hand-built beliefs with a known right move (docs/design.md,
section 9).  Every test runs for both planners (the ``planner_cls`` fixture): they share the candidate
rule (``ste_bench.baselines.greedy``) and, on these beliefs, the right move."""

import math

import numpy as np
import pytest

from ste_bench import make_planner
from ste_bench.baselines.entrotaxis import Entrotaxis, EntrotaxisConfig
from ste_bench.baselines.greedy import InformationPlannerConfig
from ste_bench.baselines.infotaxis import Infotaxis, InfotaxisConfig
from ste_bench.belief.view import BeliefView
from ste_bench.planner import Observation, Task
from ste_bench.sim.plume import PlumeParams
from ste_bench.sim.sensor import SensorModel

EAST, NORTH, WEST, SOUTH = 0, 1, 2, 3
CONFIGS = {Infotaxis: InfotaxisConfig, Entrotaxis: EntrotaxisConfig}


@pytest.fixture(params=[Infotaxis, Entrotaxis], ids=["infotaxis", "entrotaxis"])
def planner_cls(request):
    return request.param


def make_task(area=(0.0, 60.0, 0.0, 60.0), step=2.0, V=0.0, chi=0.0):
    return Task(env_name="hand", area=area, step_length=step, max_steps=300, success_radius=1.0,
                plume=PlumeParams(D=5.0, tau=500.0, V=V, chi=chi), sensor=SensorModel(0.5, 0.4),
                n_particles=2000, q_prior=(0.0, 5000.0), start=(30.0, 30.0),
                convergence_metric="position_std_m", convergence_threshold=0.1)


def make_obs(position, x, y, q, w=None):
    w = np.full(len(x), 1.0 / len(x)) if w is None else w
    belief = BeliefView(np.asarray(x, float), np.asarray(y, float), np.asarray(q, float), w,
                        np.array([60.0, 60.0, 5000.0]))
    pos = np.asarray(position, dtype=float)
    return Observation(step=1, position=pos, reading=0.0, positions=pos[None, :], readings=np.zeros(1),
                       belief=belief)


def planner(cls, task, seed=0, **cfg):
    p = cls(**cfg)
    p.reset(task, np.random.default_rng(seed))
    return p


def cluster(rng, cx, cy, n=1000, spread=2.0):
    return rng.normal(cx, spread, n), rng.normal(cy, spread, n), rng.uniform(500, 3000, n)


@pytest.mark.parametrize("wind", [(0.0, 0.0), (2.0, math.pi / 2)])
def test_all_mass_to_the_north_heads_north(wind, planner_cls):
    rng = np.random.default_rng(0)
    task = make_task(V=wind[0], chi=wind[1])
    p = planner(planner_cls, task)
    heading = p.act(make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0)))
    assert heading == pytest.approx(math.pi / 2)
    assert np.argmax(p.last_scores) == NORTH


def test_mass_to_the_east_with_eight_headings_heads_east(planner_cls):
    rng = np.random.default_rng(1)
    p = planner(planner_cls, make_task(), n_headings=8)
    heading = p.act(make_obs((30.0, 30.0), *cluster(rng, 42.0, 30.0)))
    assert heading == pytest.approx(0.0)
    assert p.last_scores.shape == (8,)


def test_mirror_symmetric_belief_gives_mirrored_candidates_equal_scores(planner_cls):
    rng = np.random.default_rng(2)
    x, y, q = cluster(rng, 36.0, 40.0, n=500, spread=4.0)
    # Mirror the cloud about x = 30 (the agent's x); wind along y keeps the plume model symmetric.
    obs = make_obs((30.0, 30.0), np.r_[x, 60.0 - x], np.r_[y, y], np.r_[q, q])
    p = planner(planner_cls, make_task(V=1.5, chi=0.0))
    p.act(obs)
    s = p.last_scores
    assert s[EAST] == pytest.approx(s[WEST], rel=1e-10, abs=1e-12)
    assert s[NORTH] != pytest.approx(s[SOUTH], rel=1e-6)


def test_candidates_outside_the_area_are_never_chosen(planner_cls):
    rng = np.random.default_rng(3)
    task = make_task()
    # Agent in the south-west corner; the mass lies just beyond it, where only leaving moves point.
    x, y, q = cluster(rng, 0.3, 0.3, n=500, spread=0.2)
    for seed in range(5):
        p = planner(planner_cls, task, seed=seed)
        heading = p.act(make_obs((1.0, 1.0), x, y, q))
        assert task.contains(*task.next_position((1.0, 1.0), heading))
        assert p.last_scores[WEST] == -np.inf and p.last_scores[SOUTH] == -np.inf


def test_when_every_move_leaves_it_heads_for_the_centre(planner_cls):
    task = make_task(area=(0.0, 1.0, 0.0, 1.0), step=5.0)
    p = planner(planner_cls, task)
    heading = p.act(make_obs((0.1, 0.1), [0.5, 0.6], [0.5, 0.6], [100.0, 200.0]))
    assert heading == pytest.approx(math.pi / 4)
    assert np.all(p.last_scores == -np.inf)


def test_ties_are_broken_with_the_planner_rng_reproducibly(planner_cls):
    rng = np.random.default_rng(4)
    x, y, q = cluster(rng, 30.0, 30.0, n=250, spread=5.0)
    # Symmetric under both mirrors through the agent: all four candidates tie (no wind).
    xs, ys, qs = np.r_[x, 60 - x, x, 60 - x], np.r_[y, y, 60 - y, 60 - y], np.r_[q, q, q, q]
    obs = make_obs((30.0, 30.0), xs, ys, qs)
    chosen = [planner(planner_cls, make_task(), seed=s).act(obs) for s in range(16)]
    assert len({round(h, 9) for h in chosen}) > 1
    assert chosen == [planner(planner_cls, make_task(), seed=s).act(obs) for s in range(16)]


def test_registry_and_config(planner_cls):
    p = make_planner(planner_cls.name, n_headings=8, heading_offset=0.1)
    assert isinstance(p, planner_cls) and p.config()["n_headings"] == 8
    assert np.allclose(p.headings, 0.1 + 2 * np.pi * np.arange(8) / 8)
    assert CONFIGS[planner_cls]().n_headings == 4
    with pytest.raises(ValueError, match="n_headings=0 must be an integer >= 1"):
        make_planner(planner_cls.name, n_headings=0)


@pytest.mark.parametrize("bad", [{"n_headings": 0}, {"n_headings": 2.5}, {"heading_offset": math.inf},
                                 {"n_cells": 1}, {"tie_tol": -1.0}, {"tie_tol": math.nan},
                                 {"method": "fast"}])
def test_config_is_the_shared_core_config_and_validates(planner_cls, bad):
    cfg_cls = CONFIGS[planner_cls]
    assert issubclass(cfg_cls, InformationPlannerConfig)
    assert cfg_cls() == cfg_cls() and planner_cls().config() == planner_cls().config()
    with pytest.raises(ValueError, match=f"^{next(iter(bad))}"):
        cfg_cls(**bad)
