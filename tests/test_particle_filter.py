"""Particle filter kernels against their NumPy twins, reproducibility, robustness and behaviour."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ste_bench.belief.particle_filter import (
    ParticleFilter,
    _history_loglik,
    _resample_move_kernel,
    _systematic_indices,
    _update_kernel,
    optimal_bandwidth,
)
from ste_bench.belief.view import BeliefView
from ste_bench.sim.plume import PlumeParams, concentration, concentration_at
from ste_bench.sim.sensor import SensorModel
from tests.reference.numpy_kernels import (
    NumpyParticleFilter,
    bandwidth_np,
    concentration_np,
    history_loglik_np,
    log_likelihood_np,
    moments_np,
    resample_move_np,
    systematic_resample_np,
    weight_update_np,
)

AREA = (0.0, 60.0, 0.0, 60.0)
Q_PRIOR = (0.0, 5000.0)
PLUME = PlumeParams(D=5.0, tau=500.0, V=2.0, chi=0.4)
SENSOR = SensorModel(sigma_env=0.4, beta=0.25)
PLUME_ARGS = (PLUME.D, PLUME.tau, PLUME.V, PLUME.chi, PLUME.r_min)
SOURCE = (31.0, 42.0, 2000.0)
# Kernels use fast_exp/fast_log (<= 2.4e-14 relative, tests/test_fastmath.py); sums of up to a few
# hundred log-likelihoods of magnitude ~1e2 keep the relative difference below this.
RTOL = 1e-10


def _random_walk_run(pf, rng, steps, start=(10.0, 10.0)):
    """Move in 2 m steps in random headings, measure with noise, update. Returns #resamples."""
    pos = np.array(start)
    k = PLUME.constants()
    n_res = 0
    for _ in range(steps):
        a = rng.uniform(0, 2 * np.pi)
        pos = np.clip(pos + 2.0 * np.array([np.cos(a), np.sin(a)]), 0.0, 60.0)
        z = SENSOR.sample(concentration_at(pos[0], pos[1], *SOURCE, k), rng)
        n_res += pf.update(pos, z)
    return n_res


# --------------------------------------------------------------------------------- kernels vs twins
def test_bandwidth_formula():
    assert optimal_bandwidth(2000) == pytest.approx(bandwidth_np(2000), rel=1e-15)
    assert optimal_bandwidth(2000) == pytest.approx((4 / 5) ** (1 / 7) * 2000 ** (-1 / 7))


def test_update_kernel_matches_twin():
    rng = np.random.default_rng(0)
    n = 2000
    x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    lw0, _, _ = weight_update_np(np.zeros(n), rng.normal(0, 3, n))
    hist = rng.normal(-50, 5, n)
    for px, py, z in [(20.0, 30.0, 1.2), (31.0, 41.0, 80.0), (5.0, 5.0, -0.3)]:
        lw, w, h = np.empty(n), np.empty(n), hist.copy()
        ess = _update_kernel(px, py, z, x, y, q, PLUME.constants(), 0.16, 0.0625, lw0, h, lw, w)
        ll = log_likelihood_np(z, concentration_np(px, py, x, y, q, *PLUME_ARGS), 0.4, 0.25)
        lw_ref, w_ref, ess_ref = weight_update_np(lw0, ll)
        np.testing.assert_allclose(h, hist + ll, rtol=1e-13)
        np.testing.assert_allclose(w, w_ref, rtol=1e-11, atol=1e-300)
        np.testing.assert_allclose(lw[w_ref > 1e-300], lw_ref[w_ref > 1e-300], rtol=1e-11, atol=1e-11)
        assert ess == pytest.approx(ess_ref, rel=1e-11)
        assert w.sum() == pytest.approx(1.0, abs=1e-12)


def test_systematic_indices_match_twin():
    rng = np.random.default_rng(1)
    for n in (2, 7, 2000):
        w = rng.dirichlet(np.full(n, 0.3))
        for u0 in (0.0, 0.5, rng.random(), np.nextafter(1.0, 0.0)):
            idx = np.empty(n, dtype=np.int64)
            _systematic_indices(w, u0, idx)
            np.testing.assert_array_equal(idx, systematic_resample_np(w, u0))


def _history(rng, t_len):
    pos = rng.uniform(0, 60, (t_len, 2))
    k = PLUME.constants()
    z = np.array([SENSOR.sample(concentration_at(px, py, *SOURCE, k), rng) for px, py in pos])
    return pos, z


def _call_resample_move(w, x, y, q, hist, u0, eps, u, pos, z, bounds=(*AREA, *Q_PRIOR), sensor=SENSOR,
                        plume=PLUME):
    n = w.shape[0]
    outs = [np.empty(n) for _ in range(4)]
    acc = _resample_move_kernel(w, x, y, q, hist, u0, eps, u, np.ascontiguousarray(pos), z, len(z),
                                plume.constants(), sensor.sigma_env**2, sensor.beta**2, np.array(bounds),
                                optimal_bandwidth(n), *outs)
    return (*outs, acc)


def test_resample_move_matches_twin():
    rng = np.random.default_rng(2)
    n, t_len = 2000, 40
    pos, z = _history(rng, t_len)
    x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    hist = history_loglik_np(x, y, q, pos, z, PLUME_ARGS, 0.4, 0.25)
    _, w, _ = weight_update_np(np.zeros(n), hist)
    u0, eps, u = rng.random(), rng.standard_normal((3, n)), rng.random(n)
    got = _call_resample_move(w, x, y, q, hist, u0, eps, u, pos, z)
    ref = resample_move_np(w, x, y, q, hist, u0, eps, u, list(map(tuple, pos)), z, PLUME_ARGS, 0.4, 0.25,
                           (*AREA, *Q_PRIOR))
    assert got[4] == ref[4] and got[4] > 0
    for a, b in zip(got[:4], ref[:4], strict=True):
        np.testing.assert_allclose(a, b, rtol=RTOL)


@pytest.mark.parametrize("t_len", [0, 1, 15, 16, 17, 37, 300])
@pytest.mark.parametrize(("sigma_env", "beta", "q_max", "z_scale"), [(0.4, 0.25, 5e3, 1.0),
                                                                     (1e-12, 0.0, 1e6, 1e90),
                                                                     (1e-12, 1.0, 1e60, 1e3),
                                                                     (0.4, 0.25, 1e200, 1.0)])
def test_blocked_history_loglik_matches_twin(t_len, sigma_env, beta, q_max, z_scale):
    """The history loop's one-log-per-block sum equals the per-reading sum, across block edges and
    for extreme noise levels, release rates and readings (s2 from 1e-24 to ~1e115)."""
    rng = np.random.default_rng(t_len)
    n = 300
    pos, z = _history(rng, t_len)
    z = z * z_scale
    x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, q_max, n)
    got = np.empty(n)
    _history_loglik(x, y, q, np.ascontiguousarray(pos), z, t_len, PLUME.constants(), sigma_env**2, beta**2,
                    got)
    ref = history_loglik_np(x, y, q, pos, z, PLUME_ARGS, sigma_env, beta)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def test_absurd_release_rates_keep_distinct_finite_likelihoods():
    """q up to 1e200 (C far past 1e115, where sigma_T^2 overflowed before the clamp and every particle got
    the same WRONG log-likelihood): with C clamped at C_MAX the weights stay finite and equal the twin's,
    which evaluates the clamped likelihood in plain NumPy."""
    q_prior = (0.0, 1e200)
    pf = ParticleFilter(500, AREA, q_prior, PLUME, SENSOR, np.random.default_rng(3))
    tw = NumpyParticleFilter(500, AREA, q_prior, PLUME, SENSOR, np.random.default_rng(3))
    for pos, z in (((30.0, 30.0), 1.0), ((10.0, 50.0), 2e3), ((45.0, 5.0), 3.0)):
        assert pf.update(pos, z) == tw.update(pos, z)
        assert np.isfinite(pf.log_weights).all() and np.isclose(pf.weights.sum(), 1.0)
        np.testing.assert_allclose(pf.weights, tw.weights, rtol=1e-8, atol=1e-300)


def test_whole_filter_matches_numpy_twin():
    """Same seed, same draw order: the fast filter tracks the NumPy filter step by step."""
    seed, n, steps = 5, 1000, 60
    pf = ParticleFilter(n, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(seed))
    tw = NumpyParticleFilter(n, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(seed))
    walk = np.random.default_rng(99)
    pos, k, resampled = np.array([30.0, 38.0]), PLUME.constants(), 0
    for _ in range(steps):
        a = walk.uniform(0, 2 * np.pi)
        pos = np.clip(pos + 2.0 * np.array([np.cos(a), np.sin(a)]), 0.0, 60.0)
        z = SENSOR.sample(concentration_at(pos[0], pos[1], *SOURCE, k), walk)
        r1, r2 = pf.update(pos, z), tw.update(pos, z)
        assert r1 == r2
        resampled += r1
        np.testing.assert_allclose(pf.x, tw.x, rtol=RTOL)
        np.testing.assert_allclose(pf.q, tw.q, rtol=RTOL)
        np.testing.assert_allclose(pf.weights, tw.weights, rtol=1e-8, atol=1e-300)
    assert resampled >= 2


def test_view_moments_match_twin():
    rng = np.random.default_rng(3)
    x, y, q = rng.uniform(0, 60, 2000), rng.uniform(0, 60, 2000), rng.uniform(0, 5000, 2000)
    w = rng.dirichlet(np.ones(2000))
    v = BeliefView(x, y, q, w, np.array([60.0, 60.0, 5000.0]))
    m, c = moments_np(x, y, q, w)
    np.testing.assert_allclose(v.mean, m, rtol=1e-12)
    np.testing.assert_allclose(v.cov, c, rtol=1e-10, atol=1e-12 * np.abs(c).max())
    assert v.position_std == pytest.approx(math.sqrt(c[0, 0] + c[1, 1]), rel=1e-12)
    ns = math.sqrt(c[0, 0] / 3600 + c[1, 1] / 3600 + c[2, 2] / 5000**2)
    assert v.normalised_std == pytest.approx(ns, rel=1e-12)


# ------------------------------------------------------------------------------ MH move behaviour
def test_mh_move_uses_the_whole_history():
    """A proposal that fits the latest reading but is contradicted by an OLD one is rejected."""
    plume, sensor = PlumeParams(D=1.0, tau=100.0, V=0.0, chi=0.0), SensorModel(0.4, 0.0)
    args = (plume.D, plume.tau, plume.V, plume.chi, plume.r_min)
    n = 64
    x, q = np.full(n, 10.0), np.full(n, 1000.0)
    y = np.where(np.arange(n) % 2 == 0, 9.0, 11.0)  # weighted std of y is exactly 1, of x and q 0
    w = np.full(n, 1.0 / n)
    # Old reading right next to the proposal point (10, 0) sees the true source (10, 10) far away;
    # the latest reading at (10, 5) is equidistant from (10, 0) and (10, 10).
    pos = np.array([[10.0, 0.5], [10.0, 5.0]])
    z = np.array([concentration_np(p[0], p[1], [10.0], [10.0], [1000.0], *args)[0] for p in pos])
    eps = np.zeros((3, n))
    eps[1] = (0.0 - y) / optimal_bandwidth(n)  # every proposal lands on (10, 0)
    u = np.zeros(n)  # accept anything whose acceptance probability is not ~0
    kw = {"sensor": sensor, "plume": plume}
    full = _call_resample_move(w, x, y, q, history_loglik_np(x, y, q, pos, z, args, 0.4, 0.0), 0.5, eps,
                               u, pos, z, **kw)
    assert full[4] == 0
    np.testing.assert_array_equal(full[1], y)
    last = _call_resample_move(w, x, y, q, history_loglik_np(x, y, q, pos[1:], z[1:], args, 0.4, 0.0),
                               0.5, eps, u, pos[1:], z[1:], **kw)
    assert last[4] == n  # with the latest reading alone the same proposals are accepted
    np.testing.assert_allclose(last[1], 0.0, atol=1e-12)


def test_mh_rejects_proposals_outside_prior_support():
    rng = np.random.default_rng(4)
    n = 500
    pos, z = _history(rng, 5)
    x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    hist = history_loglik_np(x, y, q, pos, z, PLUME_ARGS, 0.4, 0.25)
    w = np.full(n, 1.0 / n)
    eps = np.zeros((3, n))
    eps[0] = 1e6  # far outside the area in x
    got = _call_resample_move(w, x, y, q, hist, 0.5, eps, np.zeros(n), pos, z)
    assert got[4] == 0
    np.testing.assert_array_equal(got[0], x)
    eps = np.zeros((3, n))
    eps[2] = -1e6  # q below q_prior
    assert _call_resample_move(w, x, y, q, hist, 0.5, eps, np.zeros(n), pos, z)[4] == 0


def test_cached_history_loglik_stays_exact():
    """After resample-moves the cache equals a from-scratch evaluation of the whole history."""
    pf = ParticleFilter(500, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(6))
    assert _random_walk_run(pf, np.random.default_rng(7), 80) > 0
    ref = history_loglik_np(pf.x, pf.y, pf.q, pf.positions, pf.readings, PLUME_ARGS, 0.4, 0.25)
    np.testing.assert_allclose(pf.hist_ll, ref, rtol=RTOL)


# ------------------------------------------------------------------------------- statistical checks
def test_systematic_resampling_preserves_weighted_mean_in_expectation():
    rng = np.random.default_rng(8)
    n, reps = 200, 2000
    a = rng.normal(0, 10, n)
    w = rng.dirichlet(np.full(n, 0.5))
    idx = np.empty(n, dtype=np.int64)
    means = np.empty(reps)
    for r in range(reps):
        _systematic_indices(w, rng.random(), idx)
        means[r] = a[idx].mean()
    se = means.std(ddof=1) / math.sqrt(reps)
    assert abs(means.mean() - w @ a) < 4 * se + 1e-12


def test_posterior_concentrates_on_source_noise_free():
    """Clean readings (z = C) along a lawnmower path: the estimate lands within 0.5 m."""
    area, q_prior = (0.0, 20.0, 0.0, 20.0), (0.0, 2000.0)
    plume, sensor = PlumeParams(D=1.0, tau=100.0, V=1.0, chi=0.3), SensorModel(0.1, 0.0)
    src = (12.3, 7.7, 900.0)
    k = plume.constants()
    pf = ParticleFilter(2000, area, q_prior, plume, sensor, np.random.default_rng(10))
    for row, yy in enumerate(np.arange(1.0, 20.0, 3.0)):
        xs = np.arange(1.0, 20.0, 2.0)
        for xx in xs if row % 2 == 0 else xs[::-1]:
            pf.update((xx, yy), concentration_at(xx, yy, *src, k))
    err = np.hypot(*(pf.estimate() - np.array(src[:2])))
    assert err < 0.5, (pf.estimate(), err)
    assert pf.convergence_stat("position_std_m") < 0.5


# ------------------------------------------------------------------------------- robustness, API
@settings(max_examples=40, deadline=None)
@given(
    readings=st.lists(st.floats(min_value=-1e300, max_value=1e300, allow_nan=False), min_size=1, max_size=6),
    seed=st.integers(0, 2**32 - 1),
)
def test_weights_finite_and_normalised_for_any_reading(readings, seed):
    rng = np.random.default_rng(seed)
    pf = ParticleFilter(200, AREA, Q_PRIOR, PLUME, SENSOR, rng)
    for z in readings:
        pf.update(rng.uniform(0, 60, 2), z)
        assert np.all(np.isfinite(pf.weights)) and np.all(np.isfinite(pf.log_weights))
        assert pf.weights.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all((pf.x >= 0) & (pf.x <= 60) & (pf.q >= 0) & (pf.q <= 5000))
        assert math.isfinite(pf.convergence_stat("normalised_std"))


@pytest.mark.parametrize("z", [np.nan, np.inf, -np.inf])
def test_non_finite_reading_raises(z):
    pf = ParticleFilter(100, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    with pytest.raises(ValueError, match="drop the reading"):
        pf.update((1.0, 1.0), z)
    with pytest.raises(ValueError, match="non-finite"):
        pf.update((np.nan, 1.0), 1.0)
    assert pf.readings.shape == (0,)


def test_same_seed_is_bit_identical():
    def run(seed):
        pf = ParticleFilter(2000, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(seed))
        _random_walk_run(pf, np.random.default_rng(seed + 1), 60)
        return pf

    a, b, c = run(11), run(11), run(12)
    for name in ("x", "y", "q", "log_weights", "weights", "hist_ll"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.n_resamples > 0
    assert not np.array_equal(a.x, c.x)


def test_history_grows_and_views_are_read_only():
    pf = ParticleFilter(20, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    pos = np.random.default_rng(1).uniform(0, 60, (700, 2))
    for i, p in enumerate(pos):
        pf.update(p, float(i % 3))
    np.testing.assert_array_equal(pf.positions, pos)
    np.testing.assert_array_equal(pf.readings, np.arange(700) % 3)
    assert pf.positions.shape == (700, 2)
    with pytest.raises(ValueError, match="read-only"):
        pf.readings[0] = 1.0


def test_old_view_is_a_snapshot():
    pf = ParticleFilter(300, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    v0 = pf.view()
    w0 = v0.weights.copy()
    _random_walk_run(pf, np.random.default_rng(1), 20)
    np.testing.assert_array_equal(v0.weights, w0)


def test_public_api_and_validation():
    pf = ParticleFilter(2000, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    assert pf.x.shape == pf.y.shape == pf.q.shape == pf.log_weights.shape == pf.weights.shape == (2000,)
    assert pf.positions.shape == (0, 2) and pf.readings.shape == (0,)
    np.testing.assert_array_equal(pf.scales, [60.0, 60.0, 5000.0])
    assert isinstance(pf.view(), BeliefView)
    assert pf.estimate().shape == (2,)
    assert pf.estimate() == pytest.approx([30.0, 30.0], abs=2.0)
    with pytest.raises(ValueError, match="unknown convergence metric"):
        pf.convergence_stat("bogus")
    with pytest.raises(ValueError, match="n_particles"):
        ParticleFilter(1, AREA, Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    with pytest.raises(ValueError, match="q_prior"):
        ParticleFilter(10, AREA, (5.0, 1.0), PLUME, SENSOR, np.random.default_rng(0))
    with pytest.raises(ValueError, match="area"):
        ParticleFilter(10, (0.0, -1.0, 0.0, 1.0), Q_PRIOR, PLUME, SENSOR, np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        ParticleFilter(10, AREA, Q_PRIOR, PLUME, SENSOR, 0)


def test_concentration_public_matches_kernel_used_by_filter():
    rng = np.random.default_rng(0)
    xs, ys, qs = rng.uniform(0, 60, 10), rng.uniform(0, 60, 10), rng.uniform(0, 5000, 10)
    np.testing.assert_allclose(concentration((3.0, 4.0), xs, ys, qs, PLUME),
                               concentration_np(3.0, 4.0, xs, ys, qs, *PLUME_ARGS), rtol=1e-13)
