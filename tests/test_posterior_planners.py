"""The one-reading posteriors (``belief.posterior``) against their NumPy twin on random beliefs, and
space-aware infotaxis and DCEE on hand-computed two-particle beliefs whose right move is known."""

import math

import numpy as np
import pytest

from ste_bench import make_planner
from ste_bench.baselines.dcee import DCEE
from ste_bench.baselines.space_aware_infotaxis import SpaceAwareInfotaxis
from ste_bench.belief.information import make_grid, predicted_concentrations
from ste_bench.belief.posterior import (
    expected_posterior_trace,
    one_reading_posteriors,
    space_aware_costs,
    spatial_cells,
)
from ste_bench.belief.view import BeliefView
from ste_bench.planner import Observation, Task
from ste_bench.sim.plume import PlumeParams
from ste_bench.sim.sensor import SensorModel
from tests.reference import numpy_posterior as ref

AREA = (0.0, 60.0, 0.0, 60.0)
STATS = ("pbar", "mean_x", "mean_y", "trace_cov", "mean_distance", "entropy_bits")


def random_belief(rng):
    n = int(rng.integers(20, 800))
    clustered = rng.random() < 0.5
    if clustered:
        x, y = rng.normal(rng.uniform(10, 50), rng.uniform(0.3, 6), n), rng.normal(rng.uniform(10, 50), 3, n)
    else:
        x, y = rng.uniform(0, 60, n), rng.uniform(0, 60, n)
    q = rng.uniform(0, 5000, n)
    w = rng.dirichlet(np.full(n, rng.uniform(0.05, 3)))
    plume = PlumeParams(D=float(rng.uniform(1, 15)), tau=float(rng.uniform(100, 1500)), V=float(rng.uniform(0, 5)),
                        chi=float(rng.uniform(0, 2 * math.pi)))
    sensor = SensorModel(sigma_env=float(rng.choice([0.2, 0.4])), beta=float(rng.choice([0.0, 0.25])))
    cand = rng.uniform(0, 60, (int(rng.integers(1, 9)), 2))
    return (x, y, q, w), cand, plume, sensor


@pytest.mark.parametrize("seed", range(8))
def test_kernel_matches_the_literal_posteriors(seed):
    rng = np.random.default_rng(seed)
    arrays, cand, plume, sensor = random_belief(rng)
    cell = float(rng.choice([0.0, 0.1, 0.5, 2.0]))
    post = one_reading_posteriors(arrays, cand, plume, sensor, AREA, cell)
    lit = ref.posteriors_literal(*arrays, cand, plume, sensor, post.grid.edges, AREA, cell)
    assert np.allclose(post.pbar.sum(axis=1), 1.0, atol=1e-12)
    assert np.allclose(post.pbar, lit["pbar"], rtol=0, atol=1e-13)
    # A posterior's statistic carries the cell probabilities' absolute error (~1e-14, the window cut)
    # divided by its cell's mass: compare where the cell carries probability.
    live = lit["pbar"] > 1e-6
    for name, atol in (("mean_x", 1e-6), ("mean_y", 1e-6), ("trace_cov", 1e-5), ("mean_distance", 1e-6),
                       ("entropy_bits", 1e-6)):
        got, want = getattr(post, name)[live], lit[name][live]
        assert np.allclose(got, want, rtol=1e-9, atol=atol), (name, np.max(np.abs(got - want)))
    # Every expectation over readings agrees everywhere (the light cells weigh by their own pbar).
    for name in ("trace_cov", "mean_distance", "entropy_bits"):
        got = np.nansum(post.pbar * getattr(post, name), axis=1)
        assert np.allclose(got, np.nansum(lit["pbar"] * lit[name], axis=1), rtol=1e-9, atol=1e-9), name


@pytest.mark.parametrize("seed", range(6))
def test_expected_trace_is_the_mean_posterior_trace(seed):
    rng = np.random.default_rng(100 + seed)
    arrays, cand, plume, sensor = random_belief(rng)
    trace, mean = expected_posterior_trace(arrays, cand, plume, sensor)
    conc = predicted_concentrations(arrays, cand, plume)
    edges = make_grid(conc, sensor).edges
    lit = ref.posteriors_literal(*arrays, cand, plume, sensor, edges, AREA, 2.0)
    x, y, _, w = arrays
    assert np.allclose(mean, [w @ x, w @ y])
    assert np.allclose(trace, np.nansum(lit["pbar"] * lit["trace_cov"], axis=1), rtol=1e-9, atol=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_space_aware_cost_matches_the_twin(seed):
    rng = np.random.default_rng(200 + seed)
    arrays, cand, plume, sensor = random_belief(rng)
    cell, threshold = float(rng.choice([0.0, 0.1, 2.0])), float(rng.choice([0.1, 3.0]))
    cost = space_aware_costs(arrays, cand, plume, sensor, AREA, cell, 2.0, threshold)
    edges = make_grid(predicted_concentrations(arrays, cand, plume), sensor).edges
    lit = ref.posteriors_literal(*arrays, cand, plume, sensor, edges, AREA, cell)
    assert np.allclose(cost, ref.sai_scores_np(lit, 2.0, threshold), rtol=1e-9, atol=1e-9)


def test_vectorised_twin_matches_the_literal_one():
    rng = np.random.default_rng(5)
    arrays, cand, plume, sensor = random_belief(rng)
    edges = make_grid(predicted_concentrations(arrays, cand, plume), sensor).edges
    lit = ref.posteriors_literal(*arrays, cand, plume, sensor, edges, AREA, 1.0)
    vec = ref.posteriors_vectorised(*arrays, cand, plume, sensor, edges, AREA, 1.0)
    live = lit["pbar"] > 1e-6
    for name in STATS:
        assert np.allclose(vec[name][live], lit[name][live], rtol=1e-9, atol=1e-6), name


def test_spatial_cells_are_row_major_and_clip_to_the_border():
    cells, n = spatial_cells(np.array([0.0, 1.9, 2.0, 59.9, -3.0, 70.0]), np.array([0.0, 0.0, 0.0, 2.5, 0.0, 61.0]),
                             AREA, 2.0)
    assert n == 900
    assert cells.tolist() == [0, 0, 1, 30 + 29, 0, 899]
    with pytest.raises(ValueError, match="cell_size"):
        spatial_cells(np.zeros(1), np.zeros(1), AREA, 0.0)
    with pytest.raises(ValueError, match="position cells"):
        spatial_cells(np.zeros(1), np.zeros(1), AREA, 1e-3)


# ----------------------------------------------------------------------------- the planners, by hand

def make_task(threshold=0.1, metric="position_std_m"):
    return Task(env_name="hand", area=AREA, step_length=2.0, max_steps=300, success_radius=1.0,
                plume=PlumeParams(D=5.0, tau=500.0, V=0.0, chi=0.0), sensor=SensorModel(0.5, 0.4),
                n_particles=2, q_prior=(0.0, 5000.0), start=(30.0, 30.0), convergence_metric=metric,
                convergence_threshold=threshold)


def make_obs(position, x, y, q):
    w = np.full(len(x), 1.0 / len(x))
    belief = BeliefView(np.asarray(x, float), np.asarray(y, float), np.asarray(q, float), w,
                        np.array([60.0, 60.0, 5000.0]))
    pos = np.asarray(position, dtype=float)
    return Observation(step=1, position=pos, reading=0.0, positions=pos[None, :], readings=np.zeros(1),
                       belief=belief)


def ready(cls, task=None, **cfg):
    p = cls(**cfg)
    p.reset(task or make_task(), np.random.default_rng(0))
    return p


# Two particles with q = 0: every prediction is 0, so no reading tells them apart and every posterior
# is the prior.  The costs then follow from the prior alone, by hand.
SILENT = dict(x=[40.0, 40.0], y=[30.0, 34.0], q=[0.0, 0.0])
AGENT = (30.0, 32.0)
MOVES = {"east": (32.0, 32.0), "north": (30.0, 34.0), "west": (28.0, 32.0), "south": (30.0, 30.0)}


def test_dcee_on_a_silent_belief_is_the_squared_distance_to_the_mean_plus_its_variance():
    p = ready(DCEE)
    heading = p.act(make_obs(AGENT, **SILENT))
    # Mean (40, 32); tr Cov = var(y) = 2^2 = 4 m^2 whatever the reading.
    by_hand = {k: (px - 40.0) ** 2 + (py - 32.0) ** 2 + 4.0 for k, (px, py) in MOVES.items()}
    assert by_hand == {"east": 68.0, "north": 108.0, "west": 148.0, "south": 108.0}
    assert np.allclose(-p.last_scores, list(by_hand.values()))
    assert heading == pytest.approx(0.0)  # east


def test_dcee_prefers_the_reading_that_splits_two_equidistant_hypotheses():
    # Two hypotheses 8 m north and south of the agent, no wind (an isotropic plume).
    task = make_task()
    p = ready(DCEE, task)
    obs = make_obs((30.0, 30.0), x=[30.0, 30.0], y=[38.0, 22.0], q=[3000.0, 3000.0])
    p.act(obs)
    cost = -p.last_scores  # east, north, west, south
    # Exploitation: the mean is (30, 30): every candidate is 2 m from it (4 m^2).  Exploration: north /
    # south read a near source under one hypothesis and a far one under the other (informative); east
    # / west are symmetric to both hypotheses, so their reading cannot tell them apart (tr Cov stays 64).
    assert cost[0] == pytest.approx(4.0 + 64.0, rel=1e-9) and cost[2] == pytest.approx(4.0 + 64.0, rel=1e-9)
    assert cost[1] == pytest.approx(cost[3], rel=1e-9) and cost[1] < cost[0] - 1.0


def test_space_aware_infotaxis_on_a_silent_belief_by_hand():
    p = ready(SpaceAwareInfotaxis, cell_size=2.0)
    heading = p.act(make_obs(AGENT, **SILENT))
    # The two particles lie in two cells of 2 m (y = 30 and 34): H = 1 bit, 2^(H-1) - 1/2 = 1/2.
    # D = mean distance / 2 m; J = log2(max(D + 1/2, 1)); not terminal (std 2 m > 0.1 m).
    def j(px, py):
        d = 0.5 * (math.hypot(40 - px, 30 - py) + math.hypot(40 - px, 34 - py)) / 2.0
        return math.log2(max(d + 0.5, 1.0))

    by_hand = [j(*MOVES[k]) for k in ("east", "north", "west", "south")]
    assert np.allclose(-p.last_scores, by_hand, rtol=1e-12)
    assert heading == pytest.approx(0.0)  # east: closest on average


def test_space_aware_infotaxis_entropy_term_and_its_cell_size():
    # Same particles in ONE cell of 12 m (y in [24, 36)): H = 0, 2^(H-1) - 1/2 = 0, so J = log2(max(D, 1)).
    p = ready(SpaceAwareInfotaxis, cell_size=12.0)
    p.act(make_obs(AGENT, **SILENT))
    d_east = 0.5 * (math.hypot(8, 2) + math.hypot(8, 2)) / 2.0
    assert -p.last_scores[0] == pytest.approx(math.log2(d_east), rel=1e-12)


def test_space_aware_infotaxis_costs_nothing_on_a_terminal_belief():
    p = ready(SpaceAwareInfotaxis)
    p.act(make_obs(AGENT, x=[40.0, 40.02], y=[32.0, 32.0], q=[0.0, 0.0]))  # std 0.01 m < 0.1 m
    assert np.all(p.last_scores == 0.0)


def test_configs_are_validated_like_infotaxis():
    for name in ("space_aware_infotaxis", "dcee"):
        make_planner(name, n_headings=16)
        with pytest.raises(ValueError, match="n_headings"):
            make_planner(name, n_headings=0)
        with pytest.raises(ValueError, match="reading_grid"):
            make_planner(name, reading_grid="legacy")
        with pytest.raises(ValueError, match="method"):
            make_planner(name, method="table")
    for bad in (-1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="cell_size"):
            make_planner("space_aware_infotaxis", cell_size=bad)
    with pytest.raises(ValueError, match="position_std_m"):
        ready(SpaceAwareInfotaxis, make_task(metric="normalised_std"))
    with pytest.raises(ValueError, match="position cells"):
        ready(SpaceAwareInfotaxis, cell_size=1e-3)


def test_decisions_match_the_vectorised_twin():
    rng = np.random.default_rng(3)
    n = 600
    x = np.r_[rng.normal(36, 4, n // 2), rng.uniform(0, 60, n // 2)]
    y = np.r_[rng.normal(38, 4, n // 2), rng.uniform(0, 60, n // 2)]
    obs = make_obs((30.0, 30.0), x, y, rng.uniform(0, 5000, n))
    task = make_task()
    for cls, tag in ((SpaceAwareInfotaxis, "sai"), (DCEE, "dcee")):
        p = ready(cls, task)
        assert p.act(obs) == pytest.approx(ref.decision_np(task, obs, tag, cell_size=p.cfg.cell_size
                                                           if tag == "sai" else None))
