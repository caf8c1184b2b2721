"""The legacy reading grid (``reading_grid="legacy"``: the lab's public code's 20 future-reading points
over z +- 3 sigma_T(z), clipped at 0, around the current reading; ``belief.information``, "Legacy reading
grid") against its NumPy twin, on hand-checkable cases, and in both planners."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ste_bench import check_planner, make_planner
from ste_bench.baselines.entrotaxis import Entrotaxis, EntrotaxisConfig
from ste_bench.baselines.infotaxis import Infotaxis, InfotaxisConfig
from ste_bench.belief.information import (
    LegacyGrid,
    belief_entropy,
    information_scores,
    legacy_scores,
    make_grid,
    make_legacy_grid,
    mutual_information,
    predicted_concentrations,
    predictive_entropy,
)
from ste_bench.belief.view import BeliefView
from ste_bench.config_values import parse_config
from ste_bench.planner import Observation
from ste_bench.sim.sensor import SensorModel
from tests.reference import numpy_legacy_grid as ref
from tests.test_information import CANDIDATES, PLUME, SENSOR
from tests.test_information_planners import NORTH, cluster, make_obs, make_task, planner

REPO = Path(__file__).resolve().parents[1]
# Kernel vs twin: the kernel's only approximations are fast_exp / fast_log (< 4e-16 relative) and
# fastmath's summation order; measured ~3e-14 relative.
RTOL, ATOL = 1e-10, 1e-12


def random_belief(rng, n=400, kind="prior"):
    if kind == "prior":
        x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    else:
        x, y, q = rng.normal(34, 3, n), rng.normal(33, 3, n), rng.uniform(500, 3000, n)
    return x, y, q, rng.dirichlet(np.full(n, 0.5))


@pytest.mark.parametrize("z", [-5.0, -0.7, 0.0, 0.3, 1.9, 25.0, 4000.0])
@pytest.mark.parametrize("sensor", [SENSOR, SensorModel(0.4, 0.25), SensorModel(0.2, 0.0)])
def test_points_are_the_public_rule(z, sensor):
    g = make_legacy_grid(z, sensor)
    s = math.sqrt(sensor.sigma_env**2 + (sensor.beta * max(z, 0.0)) ** 2)
    assert g.sigma == s and g.reading == z and g.n_points == 20
    expected = [max(0.0, z - 3 * s + 6 * s * j / 19) for j in range(20)]
    assert np.allclose(g.points, expected, rtol=1e-14, atol=1e-14)
    assert np.array_equal(g.points, ref.legacy_points_np(z, sensor))
    assert np.all(np.diff(g.points) >= 0) and not g.points.flags.writeable
    # Clipping is literal: every value below 0 became exactly 0, and they stay separate points.
    assert np.count_nonzero(g.points == 0.0) == np.count_nonzero(np.linspace(z - 3 * s, z + 3 * s, 20) <= 0)


def test_with_beta_above_a_third_the_lowest_point_is_always_0():
    # env2's beta = 0.4: z - 3 sigma_T(z) < 0 for every z, so mass always piles at 0.
    for z in (0.5, 10.0, 1e3, 1e6):
        assert make_legacy_grid(z, SENSOR).points[0] == 0.0
    assert make_legacy_grid(1e3, SensorModel(0.4, 0.25)).points[0] > 0.0  # env1's beta = 0.25: not


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("kind", ["prior", "cluster"])
def test_kernel_equals_the_literal_eq_ig_and_the_numpy_identity(seed, kind):
    rng = np.random.default_rng(seed)
    x, y, q, w = random_belief(rng, kind=kind)
    sensor = [SENSOR, SensorModel(0.4, 0.25), SensorModel(2.0, 0.0)][seed % 3]
    for z in (-0.4, 0.0, 0.8, 6.0, 60.0):
        hz, mi, g = information_scores((x, y, q, w), CANDIDATES, PLUME, sensor, reading_grid="legacy",
                                       reading=z)
        assert isinstance(g, LegacyGrid)
        literal = ref.legacy_mi_literal(x, y, q, w, CANDIDATES, PLUME, sensor, g.points)
        hz_np, mi_np = ref.legacy_scores_np(x, y, q, w, CANDIDATES, PLUME, sensor, g.points)
        assert np.allclose(mi_np, literal, rtol=RTOL, atol=ATOL)  # the identity, in NumPy
        assert np.allclose(mi, literal, rtol=RTOL, atol=ATOL)
        assert np.allclose(hz, hz_np, rtol=RTOL, atol=ATOL)
        assert np.all(mi >= -ATOL) and np.all(mi <= np.minimum(belief_entropy(w), hz) + ATOL)
        assert np.all(hz <= math.log(20) + ATOL)
        # Entrotaxis' H(Z)-only kernel gives the same H(Z).
        hz_only = predictive_entropy((x, y, q, w), CANDIDATES, PLUME, sensor, reading_grid="legacy", reading=z)
        assert np.allclose(hz_only, hz, rtol=1e-13, atol=0)


def test_every_particle_predicting_the_same_concentration_gives_zero_information():
    same = (np.full(3, 40.0), np.full(3, 40.0), np.full(3, 1000.0), np.array([0.2, 0.3, 0.5]))
    for z in (0.0, 1.0, 5.0):
        hz, mi, g = information_scores(same, CANDIDATES, PLUME, SENSOR, reading_grid="legacy", reading=z)
        assert np.allclose(mi, 0.0, atol=ATOL)
        # H(Z) by hand: one particle's normalised Gaussian over the 20 points.
        c = predicted_concentrations(same, CANDIDATES, PLUME)[:, 0]
        s = np.sqrt(0.5**2 + (0.4 * c) ** 2)
        dens = np.exp(-0.5 * ((g.points[None, :] - c[:, None]) / s[:, None]) ** 2)
        p = dens / dens.sum(axis=1, keepdims=True)
        assert np.allclose(hz, -(p * np.log(p)).sum(axis=1), rtol=1e-12)


def test_reading_far_above_every_prediction_puts_each_particle_on_the_lowest_point():
    # The public code's own noise (sigma_env 0.2, beta 0.1): z = 1e4 gives points 7,000 .. 13,000,
    # tens of sigma_T above every prediction (the densities all underflow: the literal code would get
    # 0 / 0).  Each particle's distribution is then the point mass on the lowest point, the same for
    # all: H(Z) = 0 and I = 0 (up to the weights' rounding, sum w = 1 +- 1e-16), finite.
    sensor = SensorModel(0.2, 0.1)
    rng = np.random.default_rng(0)
    x, y, q, w = random_belief(rng, kind="prior")
    c = predicted_concentrations((x, y, q, w), CANDIDATES, PLUME)
    g = make_legacy_grid(1e4, sensor)
    assert c.max() < g.points[0] - 40 * float(sensor.sigma_total(c.max()))
    p = ref.legacy_probabilities_np(c, sensor, g.points)
    assert np.allclose(p[..., 0], 1.0, rtol=0, atol=1e-100)
    hz, mi, _ = information_scores((x, y, q, w), CANDIDATES, PLUME, sensor, g)
    assert np.all(np.isfinite(hz)) and np.all(np.abs(hz) < ATOL) and np.all(np.abs(mi) < ATOL)


def test_all_twenty_points_clipped_to_zero_is_uniform_and_uninformative():
    # z + 3 sigma_env <= 0: all 20 points are 0, every particle's distribution is uniform over them.
    rng = np.random.default_rng(1)
    x, y, q, w = random_belief(rng, kind="cluster")
    g = make_legacy_grid(-2.0, SENSOR)
    assert np.all(g.points == 0.0)
    hz, mi, _ = information_scores((x, y, q, w), CANDIDATES, PLUME, SENSOR, g)
    assert np.allclose(hz, math.log(20), rtol=1e-13) and np.allclose(mi, 0.0, atol=ATOL)


def test_points_piled_at_zero_leave_mi_unchanged_and_add_their_split_to_hz():
    # m coincident points at 0 are one outcome split m ways identically under every particle: I is
    # that of the merged outcome (weight m), H(Z) exceeds the merged entropy by pbar_0 log m.
    rng = np.random.default_rng(2)
    x, y, q, w = random_belief(rng, kind="cluster")
    g = make_legacy_grid(0.0, SENSOR)
    m = int(np.count_nonzero(g.points == 0.0))
    assert m == 10
    hz, mi, _ = information_scores((x, y, q, w), CANDIDATES, PLUME, SENSOR, g)
    conc = predicted_concentrations((x, y, q, w), CANDIDATES, PLUME)
    p = ref.legacy_probabilities_np(conc, SENSOR, g.points)  # (K, N, 20)
    merged = np.concatenate([p[:, :, :m].sum(axis=2, keepdims=True), p[:, :, m:]], axis=2)
    pz = np.einsum("i,kij->kj", w, merged)
    hz_merged = -(pz * np.log(pz)).sum(axis=1)
    hcond_merged = -((merged * np.log(merged)).sum(axis=2) @ w)
    assert np.allclose(mi, hz_merged - hcond_merged, rtol=RTOL, atol=ATOL)
    assert np.allclose(hz - hz_merged, pz[:, 0] * math.log(m), rtol=1e-9)


def test_inputs_are_validated():
    rng = np.random.default_rng(3)
    x, y, q, w = random_belief(rng)
    b = (x, y, q, w)
    with pytest.raises(ValueError, match="reading_grid='cells' must be one of 'predictive', 'legacy'"):
        information_scores(b, CANDIDATES, PLUME, SENSOR, reading_grid="cells")
    with pytest.raises(ValueError, match="needs the current reading"):
        mutual_information(b, CANDIDATES, PLUME, SENSOR, reading_grid="legacy")
    with pytest.raises(ValueError, match="only the exact scores"):
        mutual_information(b, CANDIDATES, PLUME, SENSOR, reading_grid="legacy", reading=1.0, method="table")
    with pytest.raises(ValueError, match="finite"):
        make_legacy_grid(math.nan, SENSOR)
    with pytest.raises(ValueError, match="20 finite values >= 0"):
        LegacyGrid(np.linspace(-1, 1, 20), 0.0, 0.5)
    with pytest.raises(TypeError, match="LegacyGrid"):
        legacy_scores(np.ones((1, 400)), w, SENSOR, None)
    with pytest.raises(ValueError, match="pass a LegacyGrid or None"):
        mutual_information(b, CANDIDATES, PLUME, SENSOR, make_grid(np.ones(3), SENSOR), reading_grid="legacy",
                           reading=1.0)
    # A LegacyGrid passed as the grid selects the legacy scores; the default grid ignores the reading.
    g = make_legacy_grid(1.0, SENSOR)
    assert np.array_equal(mutual_information(b, CANDIDATES, PLUME, SENSOR, g),
                          mutual_information(b, CANDIDATES, PLUME, SENSOR, reading_grid="legacy", reading=1.0))
    assert np.array_equal(mutual_information(b, CANDIDATES, PLUME, SENSOR, reading=7.0),
                          mutual_information(b, CANDIDATES, PLUME, SENSOR))


# ----------------------------------------------------------------------------- in the planners

@pytest.fixture(params=[Infotaxis, Entrotaxis], ids=["infotaxis", "entrotaxis"])
def planner_cls(request):
    return request.param


@pytest.mark.parametrize("bad", [{"reading_grid": "cells"}, {"reading_grid": "legacy", "method": "table"},
                                 {"reading_grid": "legacy", "n_cells": 30},
                                 {"reading_grid": "legacy", "spacing": "uniform"}])
def test_config_validates(planner_cls, bad):
    with pytest.raises(ValueError, match=f"^{list(bad)[-1]}=") as err:
        planner_cls(**bad)
    assert "\n" not in str(err.value) and "reading_grid" in str(err.value)


def test_unknown_grid_from_the_command_line_is_one_line_naming_the_choices(planner_cls):
    with pytest.raises(ValueError, match=r"reading_grid='cell' must be one of 'predictive', 'legacy'") as err:
        make_planner(planner_cls.name, **parse_config(["reading_grid=cell"]))
    assert "\n" not in str(err.value)


def test_default_config_is_the_one_committed_results_are_bound_to(planner_cls):
    # The field is recorded only when set: the default planner's config() is the manifests' config.
    default = planner_cls().config()
    assert "reading_grid" not in default
    assert planner_cls(reading_grid="predictive").config() == default
    manifest = REPO / "results" / "env1" / planner_cls.name / "manifest.json"  # committed: must exist
    assert json.loads(manifest.read_text())["config"]["planner"]["config"] == default
    legacy = make_planner(planner_cls.name, **parse_config(["reading_grid=legacy"]))
    assert legacy.config() == {**default, "reading_grid": "legacy"}
    assert {InfotaxisConfig, EntrotaxisConfig} >= {type(legacy.cfg)}


def test_planner_passes_the_contract_check(planner_cls):
    check_planner(planner_cls(reading_grid="legacy"))


def with_reading(obs, z):
    return Observation(step=obs.step, position=obs.position, reading=z, positions=obs.positions,
                       readings=np.array([z]), belief=obs.belief)


def test_mass_to_the_north_with_wind_heads_north(planner_cls):
    rng = np.random.default_rng(0)
    p = planner(planner_cls, make_task(V=2.0, chi=math.pi / 2), reading_grid="legacy")
    heading = p.act(make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0)))
    assert heading == pytest.approx(math.pi / 2)
    assert np.argmax(p.last_scores) == NORTH


def test_mass_to_the_north_without_wind_heads_south_from_a_low_reading(planner_cls):
    """A finding, pinned: on test_information_planners' windless "mass to the north" belief, the
    default grid heads north; the legacy points, centred on a current reading z = 0 (they span
    [0, 1.5]), head SOUTH.  The north candidate's predictions (median 2.2, 95 % 4.3) lie mostly above
    the top point z + 3 s = 1.5, so those particles all put their mass on the top point and become
    indistinguishable, while the south candidate's (median 1.5) stay inside the points.  From a
    current reading of the size the candidates predict (z = 2) the legacy points head north again."""
    rng = np.random.default_rng(0)
    obs = make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0))
    task = make_task()
    assert planner(planner_cls, task).act(obs) == pytest.approx(math.pi / 2)
    p = planner(planner_cls, task, reading_grid="legacy")
    assert p.act(obs) == pytest.approx(3 * math.pi / 2)
    assert p.last_scores[NORTH] == p.last_scores.min()
    assert planner(planner_cls, task, reading_grid="legacy").act(with_reading(obs, 2.0)) == pytest.approx(math.pi / 2)


def test_decision_matches_the_numpy_twin_on_random_beliefs(planner_cls):

    task = make_task(V=2.0, chi=0.7)
    score = "mi" if planner_cls is Infotaxis else "hz"
    n_checked = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        x, y, q, w = random_belief(rng, n=800, kind="cluster" if seed % 2 else "prior")
        z = float(rng.choice([-0.2, 0.0, 0.6, 3.0, 30.0]))
        pos = np.array([30.0, 30.0])
        obs = Observation(step=3, position=pos, reading=z, positions=pos[None], readings=np.array([z]),
                          belief=BeliefView(x, y, q, w, np.array([60.0, 60.0, 5000.0])))
        p = planner(planner_cls, task, reading_grid="legacy")
        heading = p.act(obs)
        s = p.last_scores
        if np.sort(s)[-1] - np.sort(s)[-2] < 1e-9:
            continue  # a near tie: the rng decides, the twin takes the lowest index
        assert heading == pytest.approx(ref.legacy_decision_np(task, obs, score))
        n_checked += 1
    assert n_checked >= 8
