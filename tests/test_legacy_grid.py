"""The legacy rule (``reading_grid="legacy"``: the lab's public Infotaxis / Entrotaxis code, literally;
``belief.legacy_grid``, ``baselines.legacy_rule``): its 20 values, its two scores with either likelihood
against the NumPy twin and on a hand-computed case, and the rule in both planners (config, decision,
the public code's nanargmax)."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ste_bench import check_planner, make_planner
from ste_bench.baselines.entrotaxis import Entrotaxis, EntrotaxisConfig
from ste_bench.baselines.greedy import candidate_headings
from ste_bench.baselines.infotaxis import Infotaxis, InfotaxisConfig
from ste_bench.baselines.legacy_rule import public_argmax
from ste_bench.belief.information import information_scores, predicted_concentrations
from ste_bench.belief.legacy_grid import LegacyGrid, legacy_candidate_scores, legacy_scores, make_legacy_grid
from ste_bench.belief.view import BeliefView
from ste_bench.config_values import parse_config
from ste_bench.planner import Observation
from ste_bench.sim.sensor import SensorModel
from tests.reference import numpy_legacy_grid as ref
from tests.test_information import CANDIDATES, PLUME, SENSOR
from tests.test_information_planners import NORTH, SOUTH, WEST, cluster, make_obs, make_task, planner

REPO = Path(__file__).resolve().parents[1]
LIKELIHOODS = ["suite", "public"]
# Kernel vs twin: the kernel's approximations are fast_exp / fast_log (< 4e-16 relative), its
# log u = log w + log g form of H(w'_j) and fastmath's summation order; measured <= 3e-14 relative.
RTOL, ATOL = 1e-11, 1e-13


def random_belief(rng, n=400, kind="prior"):
    if kind == "prior":
        x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    else:
        x, y, q = rng.normal(34, 3, n), rng.normal(33, 3, n), rng.uniform(500, 3000, n)
    return x, y, q, rng.dirichlet(np.full(n, 0.5))


# ----------------------------------------------------------------------------- the values


@pytest.mark.parametrize("z", [-5.0, -0.7, 0.0, 0.3, 1.9, 25.0, 4000.0])
@pytest.mark.parametrize("sensor", [SENSOR, SensorModel(0.4, 0.25), SensorModel(0.2, 0.1), SensorModel(0.2, 0.0)])
def test_values_are_the_public_rule(z, sensor):
    g = make_legacy_grid(z, sensor)
    s = math.sqrt((z * sensor.beta) ** 2 + sensor.sigma_env**2)  # sigma_T(z), also for z < 0
    assert g.sigma == pytest.approx(float(sensor.sigma_total(z)), rel=1e-15) and g.reading == z
    assert g.n_points == 20 and not g.points.flags.writeable
    lo, hi = max(0.0, z - 3 * s), z + 3 * s
    assert np.allclose(g.points, np.linspace(lo, hi, 20), rtol=1e-14, atol=1e-14)
    assert np.array_equal(g.points, ref.legacy_points_np(z, sensor))  # the public loop, bit for bit
    assert g.points[0] == lo and g.points[-1] == pytest.approx(hi, rel=1e-15)
    if hi > 0:  # the lower END is raised to 0, no value is clipped on its own: distinct, increasing
        assert np.all(np.diff(g.points) > 0) and np.count_nonzero(g.points == 0.0) <= 1
    else:  # from 0 DOWN to hi (z far below 0, beta < 1/3)
        assert np.all(np.diff(g.points) < 0) and np.all(g.points <= 0)


def test_values_by_hand():
    # env2's sensor (0.5, 0.4) at z = 0: s = 0.5, lo = max(0, -1.5) = 0, hi = 1.5, step 1.5 / 19.
    assert np.allclose(make_legacy_grid(0.0, SENSOR).points, np.arange(20) * 1.5 / 19, rtol=1e-15, atol=0)
    # z = 10: s = sqrt(16 + 0.25) = 4.0311..., z - 3 s < 0 so lo = 0, hi = 10 + 3 s = 22.0933...
    g = make_legacy_grid(10.0, SENSOR)
    assert g.points[0] == 0.0 and g.points[-1] == pytest.approx(10 + 3 * math.sqrt(16.25), rel=1e-15)
    # env1's (0.4, 0.25) at z = 1000: s = 250.0003, lo = 249.999 > 0 (not raised).
    g = make_legacy_grid(1000.0, SensorModel(0.4, 0.25))
    assert g.points[0] == pytest.approx(1000 - 3 * math.sqrt(250**2 + 0.16), rel=1e-15) and g.points[0] > 0
    # beta = 0.1, z = -5: s = sqrt(0.25 + 0.04), hi = -5 + 3 s < 0: 0 down to hi.
    g = make_legacy_grid(-5.0, SensorModel(0.2, 0.1))
    assert g.points[0] == 0.0 and g.points[-1] == pytest.approx(-5 + 3 * math.sqrt(0.29), rel=1e-15)


# ----------------------------------------------------------------------------- the scores


def test_hand_computed_three_particles_two_values():
    """sigma_env = 1, beta = 0.5; one candidate where the 3 particles predict C = (0, 2, 4), weights
    w = (1/2, 1/4, 1/4), so H(w) = 1/2 + 1/4 2 + 1/4 2 = 1.5 bits exactly; values z = (0, 2).

    Suite likelihood, g = exp(-(z - C)^2 / (2 s2)) / sqrt(2 pi s2), s2 = 1 + C^2 / 4 = (1, 2, 5):
        z = 0: g = (1/sqrt(2 pi), e^-1/sqrt(4 pi), e^-1.6/sqrt(10 pi))
                 = (0.3989422804, 0.1037768744, 0.03602084467)
               u = w g = (0.1994711402, 0.02594421859, 0.009005211168), S_0 = 0.23442057
               w' = u / S_0 = (0.8509114206, 0.1106738141, 0.03841476526), H(w') = 0.7302846157
               S_0 (H(w) - H(w')) = 0.23442057 x 0.7697153843 = 0.1804371191
        z = 2: g = (e^-2/sqrt(2 pi), 1/sqrt(4 pi), e^-0.4/sqrt(10 pi))
                 = (0.05399096651, 0.2820947918, 0.119593416)
               u = (0.02699548326, 0.07052369794, 0.02989835399), S_1 = 0.1274175352
               w' = (0.2118663119, 0.5534850273, 0.2346486608), H(w') = 1.437406204
               S_1 (H(w) - H(w')) = 0.1274175352 x 0.062593796 = 0.007975547185
        Infotaxis = 0.1804371191 + 0.007975547185 = 0.1884126663 bits
        Entrotaxis: p = (0.23442057, 0.1274175352) / 0.3618381052 = (0.6478603735, 0.3521396265),
                    -sum p log2 p = 0.9359644211 bits
    Public likelihood, g = exp(-(z - C)^2 / (2 s2)) / (sqrt(2 pi) s2), s2 = 1 + ((C + z) / 2)^2 / 4:
        z = 0: s2 = (1, 1.25, 2), g = (1/sqrt(2 pi), e^-1.6/(1.25 sqrt(2 pi)), e^-4/(2 sqrt(2 pi)))
                 = (0.3989422804, 0.06443604584, 0.003653441373)
               u = (0.1994711402, 0.01610901146, 0.0009133603432), S_0 = 0.216493512
               w' = (0.9213723698, 0.0744087493, 0.004218880902), H(w') = 0.421049386
               S_0 (H(w) - H(w')) = 0.2335858077
        z = 2: s2 = (1.25, 2, 3.25), g = (e^-1.6/(1.25 sqrt(2 pi)), 1/(2 sqrt(2 pi)),
                                          e^-(4/6.5)/(3.25 sqrt(2 pi)))
                 = (0.06443604584, 0.1994711402, 0.06633894524)
               u = (0.03221802292, 0.04986778505, 0.01658473631), S_1 = 0.09867054428
               w' = (0.3265211837, 0.5053968782, 0.168081938), H(w') = 1.457254588
               S_1 (H(w) - H(w')) = 0.004217713073
        Infotaxis = 0.2378035208 bits
        Entrotaxis: p = (0.6869232315, 0.3130767685), -sum p log2 p = 0.8966931921 bits
    """
    sensor = SensorModel(1.0, 0.5)
    conc = np.array([[0.0, 2.0, 4.0]])
    w = np.array([0.5, 0.25, 0.25])
    grid = LegacyGrid(np.array([0.0, 2.0]), 1.0, 1.0)
    expected = {("infotaxis", "suite"): 0.1884126663, ("entrotaxis", "suite"): 0.9359644211,
                ("infotaxis", "public"): 0.2378035208, ("entrotaxis", "public"): 0.8966931921}
    twins = {"infotaxis": ref.legacy_infotaxis_np, "entrotaxis": ref.legacy_entrotaxis_np}
    for (score, likelihood), value in expected.items():
        assert legacy_scores(conc, w, sensor, grid, score, likelihood)[0] == pytest.approx(value, rel=1e-9)
        assert twins[score](conc, w, sensor, grid.points, likelihood)[0] == pytest.approx(value, rel=1e-9)
    # The per-value terms, through one-value grids (Infotaxis is a sum over values).
    for z, suite, public in ((0.0, 0.1804371191, 0.2335858077), (2.0, 0.007975547185, 0.004217713073)):
        one = LegacyGrid(np.array([z]), 1.0, 1.0)
        assert legacy_scores(conc, w, sensor, one, "infotaxis")[0] == pytest.approx(suite, rel=1e-9)
        assert legacy_scores(conc, w, sensor, one, "infotaxis", "public")[0] == pytest.approx(public, rel=1e-9)
        assert abs(legacy_scores(conc, w, sensor, one, "entrotaxis")[0]) < 1e-15  # one value: p = 1


def test_underflow_and_the_public_floor():
    # beta = 0, sigma_env = 1: a value 1e4 away from every prediction has every suite density
    # exp(-5e7) = 0, so S_j = 0: it adds nothing to Infotaxis and has p_j = 0 in Entrotaxis.
    sensor = SensorModel(1.0, 0.0)
    conc = np.array([[0.0, 2.0, 4.0], [1.0, 1.5, 3.0]])
    w = np.array([0.5, 0.25, 0.25])
    near, with_far = LegacyGrid(np.array([0.0, 2.0]), 0, 1), LegacyGrid(np.array([0.0, 2.0, 1e4]), 0, 1)
    far = LegacyGrid(np.array([1e4, 2e4]), 0, 1)
    for score in ("infotaxis", "entrotaxis"):
        assert np.array_equal(legacy_scores(conc, w, sensor, with_far, score),
                              legacy_scores(conc, w, sensor, near, score))
        # Every S_j = 0: both scores 0 (the public code would score Entrotaxis NaN), never NaN.
        assert np.array_equal(legacy_scores(conc, w, sensor, far, score), np.zeros(2))
    # The public likelihood floors every density at 1e-200: far from everything all particles are
    # alike, so w' = w (Infotaxis 0, up to rounding of S H) and p is uniform (Entrotaxis log2 J).
    assert np.allclose(legacy_scores(conc, w, sensor, far, "infotaxis", "public"), 0.0, atol=1e-205)
    assert np.allclose(legacy_scores(conc, w, sensor, far, "entrotaxis", "public"), 1.0, rtol=1e-14)
    assert np.allclose(ref.legacy_entrotaxis_np(conc, w, sensor, far.points, "public"), 1.0, rtol=1e-14)
    # A particle of weight 0 changes nothing (no 0 log 0).
    w0, conc0 = np.array([0.5, 0.25, 0.25, 0.0]), np.c_[conc, [7.0, 7.0]]
    for score in ("infotaxis", "entrotaxis"):
        for likelihood in LIKELIHOODS:
            assert np.allclose(legacy_scores(conc0, w0, sensor, near, score, likelihood),
                               legacy_scores(conc, w, sensor, near, score, likelihood), rtol=1e-14)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("kind", ["prior", "cluster"])
def test_kernel_equals_the_numpy_twin(seed, kind):
    rng = np.random.default_rng(seed)
    x, y, q, w = random_belief(rng, kind=kind)
    sensor = [SENSOR, SensorModel(0.4, 0.25), SensorModel(0.2, 0.1)][seed % 3]
    for z in (-0.4, 0.0, 0.8, 6.0, 60.0):
        for likelihood in LIKELIHOODS:
            for score in ("infotaxis", "entrotaxis"):
                got, g = legacy_candidate_scores((x, y, q, w), CANDIDATES, PLUME, sensor, z, score, likelihood)
                assert isinstance(g, LegacyGrid) and g.reading == z
                twin = ref.legacy_scores_np(x, y, q, w, CANDIDATES, PLUME, sensor, g.points, score, likelihood)
                assert np.allclose(got, twin, rtol=RTOL, atol=ATOL), (score, likelihood, z)
                assert np.all(np.isfinite(got)) and np.all(got >= -ATOL)
                if score == "entrotaxis":
                    assert np.all(got <= math.log2(20) + ATOL)


def test_scores_are_those_of_the_precomputed_concentrations():
    rng = np.random.default_rng(7)
    x, y, q, w = random_belief(rng, kind="cluster")
    g = make_legacy_grid(1.3, SENSOR)
    conc = predicted_concentrations((x, y, q, w), CANDIDATES, PLUME)
    for score in ("infotaxis", "entrotaxis"):
        a, _ = legacy_candidate_scores((x, y, q, w), CANDIDATES, PLUME, SENSOR, 99.0, score, grid=g)
        assert np.array_equal(a, legacy_scores(conc, w, SENSOR, g, score))


def test_inputs_are_validated():
    rng = np.random.default_rng(3)
    x, y, q, w = random_belief(rng)
    b = (x, y, q, w)
    g = make_legacy_grid(1.0, SENSOR)
    with pytest.raises(TypeError, match="legacy_candidate_scores"):
        information_scores(b, CANDIDATES, PLUME, SENSOR, g)
    with pytest.raises(TypeError, match="reading_grid"):
        information_scores(b, CANDIDATES, PLUME, SENSOR, reading_grid="legacy")
    with pytest.raises(ValueError, match="finite"):
        make_legacy_grid(math.nan, SENSOR)
    with pytest.raises(ValueError, match="too large"):
        make_legacy_grid(1e307, SENSOR)
    with pytest.raises(ValueError, match="finite values"):
        LegacyGrid(np.array([0.0, np.inf]), 0.0, 0.5)
    with pytest.raises(TypeError, match="LegacyGrid"):
        legacy_scores(np.ones((1, 400)), w, SENSOR, None, "infotaxis")
    with pytest.raises(ValueError, match="score='mi' must be one of 'infotaxis', 'entrotaxis'"):
        legacy_scores(np.ones((1, 400)), w, SENSOR, g, "mi")
    with pytest.raises(ValueError, match="legacy_likelihood='paper' must be one of 'suite', 'public'"):
        legacy_scores(np.ones((1, 400)), w, SENSOR, g, "infotaxis", "paper")
    with pytest.raises(ValueError, match="conc must be"):
        legacy_scores(np.ones((1, 3)), w, SENSOR, g, "infotaxis")


# ----------------------------------------------------------------------------- in the planners

@pytest.fixture(params=[Infotaxis, Entrotaxis], ids=["infotaxis", "entrotaxis"])
def planner_cls(request):
    return request.param


@pytest.mark.parametrize("bad", [{"reading_grid": "cells"}, {"reading_grid": "legacy", "method": "table"},
                                 {"reading_grid": "legacy", "n_cells": 30},
                                 {"reading_grid": "legacy", "spacing": "uniform"},
                                 {"reading_grid": "legacy", "tie_tol": 1e-9}])
def test_config_validates(planner_cls, bad):
    with pytest.raises(ValueError, match=f"^{list(bad)[-1]}=") as err:
        planner_cls(**bad)
    assert "\n" not in str(err.value) and "reading_grid" in str(err.value)


@pytest.mark.parametrize("bad", [{"legacy_likelihood": "public"},
                                 {"reading_grid": "legacy", "legacy_likelihood": "paper"}])
def test_likelihood_config_validates(planner_cls, bad):
    with pytest.raises(ValueError, match="^legacy_likelihood=") as err:
        planner_cls(**bad)
    assert "\n" not in str(err.value)


def test_unknown_grid_from_the_command_line_is_one_line_naming_the_choices(planner_cls):
    with pytest.raises(ValueError, match=r"reading_grid='cell' must be one of 'predictive', 'legacy'") as err:
        make_planner(planner_cls.name, **parse_config(["reading_grid=cell"]))
    assert "\n" not in str(err.value)


def test_default_config_is_the_one_committed_results_are_bound_to(planner_cls):
    # Both fields are recorded only when set: the default planner's config() is the manifests' config,
    # and the legacy folders' config is the default's plus reading_grid.
    default = planner_cls().config()
    assert "reading_grid" not in default and "legacy_likelihood" not in default
    assert planner_cls(reading_grid="predictive", legacy_likelihood="suite").config() == default
    manifest = REPO / "results" / "env1" / planner_cls.name / "manifest.json"  # committed: must exist
    assert json.loads(manifest.read_text())["config"]["planner"]["config"] == default
    legacy = make_planner(planner_cls.name, **parse_config(["reading_grid=legacy"]))
    assert legacy.config() == {**default, "reading_grid": "legacy"}
    legacy_folder = REPO / "results" / "env1" / f"{planner_cls.name}__legacy_grid" / "manifest.json"
    assert json.loads(legacy_folder.read_text())["config"]["planner"]["config"] == legacy.config()
    public = make_planner(planner_cls.name, **parse_config(["reading_grid=legacy", "legacy_likelihood=public"]))
    assert public.config() == {**default, "reading_grid": "legacy", "legacy_likelihood": "public"}
    assert {InfotaxisConfig, EntrotaxisConfig} >= {type(legacy.cfg), type(public.cfg)}


@pytest.mark.parametrize("likelihood", LIKELIHOODS)
def test_planner_passes_the_contract_check(planner_cls, likelihood):
    check_planner(planner_cls(reading_grid="legacy", legacy_likelihood=likelihood))


def with_reading(obs, z):
    return Observation(step=obs.step, position=obs.position, reading=z, positions=obs.positions,
                       readings=np.array([z]), belief=obs.belief)


@pytest.mark.parametrize("likelihood", LIKELIHOODS)
@pytest.mark.parametrize("z", [0.0, 2.0])
def test_mass_to_the_north_with_wind_heads_north(planner_cls, likelihood, z):
    rng = np.random.default_rng(0)
    p = planner(planner_cls, make_task(V=2.0, chi=math.pi / 2), reading_grid="legacy", legacy_likelihood=likelihood)
    heading = p.act(with_reading(make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0)), z))
    assert heading == pytest.approx(math.pi / 2)
    assert np.argmax(p.last_scores) == NORTH


@pytest.mark.parametrize("likelihood", LIKELIHOODS)
def test_mass_to_the_north_without_wind_from_a_zero_reading(planner_cls, likelihood):
    """A finding, pinned: on test_information_planners' windless "mass to the north" belief, from a
    current reading z = 0 (values 0 .. 1.5), the public code's Infotaxis heads north, as the default
    grid does, but its Entrotaxis heads SOUTH: the north candidate's predictions (median 2.2) lie
    mostly above the top value, where every particle's likelihood is small, so its S_j pile onto
    the top values and p_j is less spread than the south candidate's (median 1.5)."""
    rng = np.random.default_rng(0)
    obs = make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0))
    task = make_task()
    assert planner(planner_cls, task).act(obs) == pytest.approx(math.pi / 2)
    p = planner(planner_cls, task, reading_grid="legacy", legacy_likelihood=likelihood)
    expected = NORTH if planner_cls is Infotaxis else SOUTH
    assert p.act(obs) == pytest.approx(candidate_headings(4, 0.0)[expected])


def test_public_argmax_is_nanargmax_in_the_public_order():
    h = candidate_headings(4, 0.0)  # east, north, west, south; the public order is west, south, east, north
    assert public_argmax(h, np.array([1.0, 1.0, 1.0, 1.0])) == WEST
    assert public_argmax(h, np.array([1.0, 1.0, 0.0, 1.0])) == SOUTH
    assert public_argmax(h, np.array([2.0, 1.0, 2.0, 3.0])) == SOUTH
    assert public_argmax(h, np.array([2e-300, -np.inf, 1e-300, -np.inf])) == 0  # no tolerance
    assert public_argmax(h, np.array([-np.inf, 5.0, -np.inf, 5.0])) == SOUTH
    h16 = candidate_headings(16, 0.0)
    assert public_argmax(h16, np.zeros(16)) == 8  # heading pi = -pi, the public code's a = 0


def test_exact_ties_go_to_the_public_first_candidate_not_to_the_rng(planner_cls):
    # A reading 1000 above every prediction with beta = 0: every suite density underflows, so every
    # candidate scores 0 and the public nanargmax takes its first candidate, west, whatever the seed.
    rng = np.random.default_rng(0)
    obs = with_reading(make_obs((30.0, 30.0), *cluster(rng, 30.0, 42.0)), 1000.0)
    task = dataclasses.replace(make_task(), sensor=SensorModel(0.5, 0.0))
    for seed in range(4):
        p = planner(planner_cls, task, seed=seed, reading_grid="legacy")
        assert p.act(obs) == pytest.approx(math.pi) and np.array_equal(p.last_scores, np.zeros(4))


@pytest.mark.parametrize("likelihood", LIKELIHOODS)
def test_decision_matches_the_numpy_twin_on_random_beliefs(planner_cls, likelihood):
    task = make_task(V=2.0, chi=0.7)
    n_checked = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        x, y, q, w = random_belief(rng, n=600, kind="cluster" if seed % 2 else "prior")
        z = float(rng.choice([-0.2, 0.0, 0.6, 3.0, 30.0]))
        pos = np.array([30.0, 30.0]) if seed < 8 else np.array([59.0, 1.0])  # two with moves leaving
        obs = Observation(step=3, position=pos, reading=z, positions=pos[None], readings=np.array([z]),
                          belief=BeliefView(x, y, q, w, np.array([60.0, 60.0, 5000.0])))
        p = planner(planner_cls, task, reading_grid="legacy", legacy_likelihood=likelihood)
        heading = p.act(obs)
        s = np.sort(p.last_scores[np.isfinite(p.last_scores)])
        if s.size > 1 and s[-1] - s[-2] < 1e-9 * abs(s[-1]):
            continue  # a near tie: rounding decides
        assert heading == pytest.approx(ref.legacy_decision_np(task, obs, planner_cls.name, likelihood=likelihood))
        n_checked += 1
    assert n_checked >= 8
