"""Weighted GMM belief features (ste_bench.belief.gmm) against the NumPy twin and known answers."""

import numpy as np
import pytest

from ste_bench.belief.gmm import GMMFit, fit_weighted_gmm, gmm_state_vector
from ste_bench.belief.view import BeliefView
from tests.reference.numpy_gmm import fit_weighted_gmm_np

SCALES = np.array([60.0, 60.0, 5000.0])
NORM = {"scales": SCALES, "offsets": (0.0, 0.0, 0.0)}
# Kernel and twin differ only by rounding (fast_exp / fast_log are accurate to ~1e-15, sums are
# reassociated): observed differences are <= 1e-12 absolute over the random cases below.
TWIN_ATOL = 1e-9

# A well-separated 3-component mixture over (x [m], y [m], q).
TRUE_MEANS = np.array([[15.0, 15.0, 1000.0], [45.0, 40.0, 3000.0], [25.0, 50.0, 2000.0]])
TRUE_STDS = np.array([[3.0, 2.0, 300.0], [2.5, 3.5, 200.0], [2.0, 2.0, 250.0]])
TRUE_WEIGHTS = np.array([0.5, 0.3, 0.2])


def _mixture_sample(rng, n, pis):
    k = rng.choice(3, n, p=pis)
    return TRUE_MEANS[k] + TRUE_STDS[k] * rng.standard_normal((n, 3)), k


def _mixture_density(theta, pis):
    z = (theta[:, None, :] - TRUE_MEANS[None]) / TRUE_STDS[None]
    return (pis * np.exp(-0.5 * np.sum(z**2, axis=-1)) / TRUE_STDS.prod(axis=1)).sum(axis=1)


def _random_belief(rng):
    n = int(rng.integers(50, 3001))
    if rng.random() < 0.5:  # prior-like
        x, y, q = rng.uniform(0, 60, n), rng.uniform(0, 60, n), rng.uniform(0, 5000, n)
    else:  # partly converged clusters plus a flat tail
        theta, _ = _mixture_sample(rng, n, TRUE_WEIGHTS)
        tail = rng.random(n) < 0.2
        theta[tail] = rng.uniform(0, 1, (tail.sum(), 3)) * SCALES
        x, y, q = theta.T
    kind = rng.integers(4)
    if kind == 0:
        w = np.full(n, 1.0 / n)
    elif kind == 1:
        w = rng.dirichlet(np.ones(n))
    elif kind == 2:  # very peaked, like filter weights after a strong reading
        lw = rng.normal(0.0, 8.0, n)
        w = np.exp(lw - lw.max())
    else:  # a few particles carry almost everything, many exact zeros
        w = rng.dirichlet(np.full(n, 0.02))
    return x, y, q, w / w.sum()


def _assert_same_fit(a: GMMFit, b: GMMFit, atol=TWIN_ATOL):
    assert a.n_iter == b.n_iter
    np.testing.assert_allclose(a.weights, b.weights, rtol=0, atol=atol)
    np.testing.assert_allclose(a.means, b.means, rtol=0, atol=atol)
    np.testing.assert_allclose(a.covs, b.covs, rtol=1e-8, atol=atol)
    assert a.log_likelihood == pytest.approx(b.log_likelihood, rel=1e-10, abs=atol)


def _assert_valid(fit: GMMFit, n_comp: int):
    assert fit.means.shape == (n_comp, 3) and fit.covs.shape == (n_comp, 3, 3)
    assert fit.weights.shape == (n_comp,)
    for a in (fit.means, fit.covs, fit.weights):
        assert np.isfinite(a).all()
    assert np.isfinite(fit.log_likelihood)
    assert fit.weights.sum() == pytest.approx(1.0, abs=1e-12)
    assert (fit.weights > 0).all() and (np.diff(fit.weights) <= 1e-9).all()
    np.testing.assert_allclose(fit.covs, np.transpose(fit.covs, (0, 2, 1)), rtol=0, atol=1e-15)
    assert (np.linalg.eigvalsh(fit.covs) > 0).all()


@pytest.mark.parametrize("seed", range(12))
def test_matches_numpy_twin_cold_and_warm(seed):
    rng = np.random.default_rng(seed)
    x, y, q, w = _random_belief(rng)
    n_comp = 3 if seed < 9 else int(rng.integers(1, 6))
    cold = fit_weighted_gmm(x, y, q, w, n_comp, **NORM)
    _assert_same_fit(cold, fit_weighted_gmm_np(x, y, q, w, n_comp, **NORM))
    _assert_valid(cold, n_comp)
    # The next step of a filter: same particles, reweighted; warm start from the previous fit.
    w2 = w * np.exp(rng.normal(0.0, 1.0, w.shape[0]))
    warm = fit_weighted_gmm(x, y, q, w2, n_comp, **NORM, init=cold)
    _assert_same_fit(warm, fit_weighted_gmm_np(x, y, q, w2, n_comp, **NORM, init=cold))
    _assert_valid(warm, n_comp)


def test_matches_numpy_twin_when_components_are_reseeded():
    rng = np.random.default_rng(20)
    theta, k = _mixture_sample(rng, 1500, TRUE_WEIGHTS)
    x, y, q = theta.T
    w = np.ones(1500)
    prev = fit_weighted_gmm(x, y, q, w, **NORM, n_iter=100)
    w_one_mode = np.where(k == 0, 1.0, 0.0)  # two modes vanished: two components must be re-seeded
    for n_iter in (0, 1, 5):
        a = fit_weighted_gmm(x, y, q, w_one_mode, **NORM, init=prev, n_iter=n_iter)
        _assert_same_fit(a, fit_weighted_gmm_np(x, y, q, w_one_mode, **NORM, init=prev, n_iter=n_iter))
        _assert_valid(a, 3)
        assert a.n_iter == n_iter  # an iteration that re-seeds never stops early
        assert len({tuple(m) for m in a.means}) == 3  # the two seeds do not coincide
    assert a.weights[0] > 0.99 and np.abs(a.means[0] - TRUE_MEANS[0] / SCALES).max() < 0.01


@pytest.mark.parametrize("weighting", ["uniform", "importance"])
def test_recovers_a_known_mixture(weighting):
    rng = np.random.default_rng(3)
    n = 6000
    if weighting == "uniform":
        theta, k = _mixture_sample(rng, n, TRUE_WEIGHTS)
        w = np.ones(n)
    else:  # particles drawn from an equal-weight mixture, importance-weighted to the target one
        proposal = np.full(3, 1.0 / 3.0)
        theta, k = _mixture_sample(rng, n, proposal)
        w = _mixture_density(theta, TRUE_WEIGHTS) / _mixture_density(theta, proposal)
    w = w / w.sum()
    fit = fit_weighted_gmm(*theta.T, w, **NORM, n_iter=300, tol=1e-10)
    _assert_valid(fit, 3)
    assert fit.n_iter < 300
    # Components come out by weight: 0.5, 0.3, 0.2 is the true order.
    np.testing.assert_allclose(fit.weights, TRUE_WEIGHTS, atol=0.02)
    # Means within 1% of the prior box (0.6 m, 50 release-rate units).
    np.testing.assert_allclose(fit.means, TRUE_MEANS / SCALES, rtol=0, atol=0.01)
    np.testing.assert_allclose(np.sqrt(fit.variances) * SCALES, TRUE_STDS, rtol=0.1)
    # Against the sample itself (no sampling noise): the weighted label fractions and means.
    for c in range(3):
        wc = w * (k == c)
        assert fit.weights[c] == pytest.approx(wc.sum(), abs=2e-3)
        np.testing.assert_allclose(fit.means[c], (wc @ theta / wc.sum()) / SCALES, rtol=0, atol=2e-3)


def test_warm_start_converges_faster_to_the_same_fit():
    rng = np.random.default_rng(4)
    theta, _ = _mixture_sample(rng, 3000, TRUE_WEIGHTS)
    w = rng.dirichlet(np.full(3000, 2.0))
    opts = {**NORM, "n_iter": 500, "tol": 1e-11}
    cold = fit_weighted_gmm(*theta.T, w, **opts)
    warm = fit_weighted_gmm(*theta.T, w, **opts, init=cold)
    assert warm.n_iter < cold.n_iter and warm.n_iter <= 2
    np.testing.assert_allclose(warm.weights, cold.weights, atol=1e-6)
    np.testing.assert_allclose(warm.means, cold.means, atol=1e-6)
    np.testing.assert_allclose(warm.covs, cold.covs, atol=1e-7)
    assert warm.log_likelihood >= cold.log_likelihood - 1e-12
    # Default settings (5 iterations, tol 1e-6): the warm start stops after one iteration.
    assert fit_weighted_gmm(*theta.T, w, **NORM, init=cold).n_iter == 1


def test_order_is_independent_of_particle_order():
    rng = np.random.default_rng(5)
    theta, _ = _mixture_sample(rng, 2000, TRUE_WEIGHTS)
    w = rng.dirichlet(np.ones(2000))
    perm = rng.permutation(2000)
    for init in (None, fit_weighted_gmm(*theta.T, w, **NORM)):
        a = fit_weighted_gmm(*theta.T, w, **NORM, init=init)
        b = fit_weighted_gmm(*theta[perm].T, w[perm], **NORM, init=init)
        _assert_same_fit(a, b, atol=1e-10)
        assert (np.diff(a.weights) < 0).all()


def test_equal_weights_are_ordered_by_mean_x_then_y():
    # Two mirror-image clusters of equal weight: the tie is broken by mean x.
    rng = np.random.default_rng(6)
    a = rng.normal(0.0, 1.0, (500, 3)) * [2.0, 2.0, 100.0] + [15.0, 30.0, 2000.0]
    b = a * [-1.0, 1.0, 1.0] + [60.0, 0.0, 0.0]
    theta = np.r_[b, a]
    fit = fit_weighted_gmm(*theta.T, np.ones(1000), 2, **NORM, n_iter=100)
    assert fit.weights[0] == pytest.approx(fit.weights[1], abs=1e-9)
    assert fit.means[0, 0] < fit.means[1, 0]
    # Identical components (all particles identical): stable and finite.
    same = fit_weighted_gmm(np.full(9, 3.0), np.full(9, 4.0), np.full(9, 5.0), np.ones(9), **NORM)
    _assert_valid(same, 3)


@pytest.mark.parametrize("n_comp", [1, 3, 5])
@pytest.mark.parametrize("case", ["identical", "one particle", "N < L", "one carries all", "duplicates"])
def test_degenerate_beliefs_give_finite_fits(case, n_comp):
    rng = np.random.default_rng(7)
    x, y, q = rng.uniform(0, 60, 400), rng.uniform(0, 60, 400), rng.uniform(0, 5000, 400)
    w = np.ones(400)
    if case == "identical":
        x, y, q = np.full(400, 12.0), np.full(400, 30.0), np.full(400, 1000.0)
    elif case == "one particle":
        x, y, q, w = x[:1], y[:1], q[:1], w[:1]
    elif case == "N < L":
        x, y, q, w = x[:2], y[:2], q[:2], w[:2]
    elif case == "one carries all":
        w = np.zeros(400)
        w[17] = 1.0
    else:  # resampled: 5 distinct particles, many exact copies
        idx = rng.integers(0, 5, 400)
        x, y, q = x[idx], y[idx], q[idx]
    for init in (None, "previous"):
        start = fit_weighted_gmm(*_mixture_sample(rng, 300, TRUE_WEIGHTS)[0].T, np.ones(300), n_comp, **NORM)
        fit = fit_weighted_gmm(x, y, q, w, n_comp, **NORM, init=None if init is None else start)
        _assert_valid(fit, n_comp)
        _assert_same_fit(fit, fit_weighted_gmm_np(x, y, q, w, n_comp, **NORM, init=None if init is None else start))
    if case in ("identical", "one particle", "one carries all"):
        point = np.array([x[17 % x.shape[0]], y[17 % x.shape[0]], q[17 % x.shape[0]]]) / SCALES
        np.testing.assert_allclose(fit.means[0], point, atol=1e-12)  # the heaviest sits on the point


def test_accepts_read_only_belief_arrays_and_unnormalised_weights():
    rng = np.random.default_rng(8)
    theta, _ = _mixture_sample(rng, 500, TRUE_WEIGHTS)
    w = rng.dirichlet(np.ones(500))
    view = BeliefView(*theta.T.copy(), w, SCALES)
    a = fit_weighted_gmm(view.x, view.y, view.q, view.weights, **NORM)
    b = fit_weighted_gmm(*theta.T, 7.0 * w, **NORM)
    _assert_same_fit(a, b, atol=1e-12)
    assert not a.means.flags.writeable and not a.weights.flags.writeable
    # Offsets and scales: a shifted, rescaled belief gives the same normalised fit.
    c = fit_weighted_gmm(*(theta * 2.0 + 10.0).T, w, scales=2.0 * SCALES, offsets=(10.0, 10.0, 10.0))
    _assert_same_fit(a, c, atol=1e-9)


def _bad_calls():
    x = np.linspace(0, 60, 10)
    w = np.full(10, 0.1)
    good = fit_weighted_gmm(x, x, x, w, **NORM)
    nan = x.copy()
    nan[3] = np.nan
    return {
        "lengths": ((x, x[:9], x, w), {}),
        "2-D": ((x[None], x[None], x[None], w[None]), {}),
        "empty": ((x[:0], x[:0], x[:0], w[:0]), {}),
        "nan point": ((x, nan, x, w), {}),
        "nan weight": ((x, x, x, nan), {}),
        "negative weight": ((x, x, x, w - 0.2), {}),
        "zero weights": ((x, x, x, 0.0 * w), {}),
        "components": ((x, x, x, w, 0), {}),
        "fractional components": ((x, x, x, w, 2.5), {}),
        "scales": ((x, x, x, w), {"scales": (60.0, 0.0, 5000.0)}),
        "scales shape": ((x, x, x, w), {"scales": (60.0, 60.0)}),
        "offsets": ((x, x, x, w), {"offsets": (0.0, np.inf, 0.0)}),
        "reg": ((x, x, x, w), {"reg": 0.0}),
        "n_iter": ((x, x, x, w), {"n_iter": -1}),
        "tol": ((x, x, x, w), {"tol": float("nan")}),
        "tol type": ((x, x, x, w), {"tol": "small"}),
        "init size": ((x, x, x, w, 2), {"init": good}),
        "init nan": ((x, x, x, w), {"init": GMMFit(good.means * np.nan, good.covs, good.weights, 0.0, 1)}),
    }


BAD_CALLS = ["lengths", "2-D", "empty", "nan point", "nan weight", "negative weight", "zero weights", "components",
             "fractional components", "scales", "scales shape", "offsets", "reg", "n_iter", "tol", "tol type",
             "init size", "init nan"]
# A distinctive fragment of each call's message (a regex for pytest.raises(match=...)).
BAD_CALL_MESSAGES = {
    "lengths": "must be 1-D of one length, got shapes",
    "2-D": "must be 1-D of one length, got shapes",
    "empty": "need at least one particle",
    "nan point": "particle coordinates must be finite",
    "nan weight": "weights must be finite and non-negative",
    "negative weight": "weights must be finite and non-negative",
    "zero weights": "weights sum to zero",
    "components": "n_components must be an integer >= 1, got 0",
    "fractional components": r"n_components must be an integer >= 1, got 2\.5",
    "scales": "scales must be > 0",
    "scales shape": "scales must be 3 finite numbers",
    "offsets": "offsets must be 3 finite numbers",
    "reg": "reg must be a finite number > 0",
    "n_iter": "n_iter must be an integer >= 0",
    "tol": "tol must be a number, got nan",
    "tol type": "tol must be a number, got 'small'",
    "init size": "init has 3 components .*expected n_components=2",
    "init nan": "init must have finite means/covs",
}


@pytest.mark.parametrize("name", BAD_CALLS)
def test_bad_input_raises_one_line_value_error(name):
    calls = _bad_calls()
    assert set(calls) == set(BAD_CALLS) == set(BAD_CALL_MESSAGES)
    args, kwargs = calls[name]
    with pytest.raises(ValueError, match=BAD_CALL_MESSAGES[name]) as err:
        fit_weighted_gmm(*args, **kwargs)
    assert "\n" not in str(err.value) and str(err.value)


def test_state_vector_layout():
    rng = np.random.default_rng(9)
    theta, _ = _mixture_sample(rng, 800, TRUE_WEIGHTS)
    fit = fit_weighted_gmm(*theta.T, np.ones(800), **NORM)
    v = gmm_state_vector(fit)
    assert v.shape == (21,) and v.dtype == np.float64
    for c in range(3):
        np.testing.assert_array_equal(v[7 * c:7 * c + 3], fit.means[c])
        np.testing.assert_array_equal(v[7 * c + 3:7 * c + 6], np.diag(fit.covs[c]))
        assert v[7 * c + 6] == fit.weights[c]
    np.testing.assert_array_equal(fit.variances, np.diagonal(fit.covs, axis1=1, axis2=2))
    assert gmm_state_vector(fit_weighted_gmm(*theta.T, np.ones(800), 1, **NORM)).shape == (7,)
