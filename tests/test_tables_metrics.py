"""The seed-pooled (two-level, stratified) bootstrap of report/metrics.py against analytic cases."""

import math

import numpy as np
import pytest

from ste_bench.report import metrics as M


def test_two_level_bootstrap_variance_matches_the_analytic_value():
    # S seeds of n episodes, den = 1: the two-level bootstrap of the pooled mean has mean equal to the
    # grand mean and variance (V_between + V_within / n) / S (docstring of stratified_bootstrap_ratio).
    rng = np.random.default_rng(1)
    S, n = 3, 40
    seeds = [rng.normal(loc, 1.0 + i, size=n) for i, loc in enumerate((0.0, 2.0, 5.0))]
    m = np.array([a.mean() for a in seeds])
    v_between = ((m - m.mean()) ** 2).mean()
    v_within = np.mean([a.var() for a in seeds])
    var = (v_between + v_within / n) / S
    reps = M._stratified_replicates(seeds, [np.ones(n)] * S, n_boot=40_000, seed=5)
    assert reps.mean() == pytest.approx(np.concatenate(seeds).mean(), abs=4 * math.sqrt(var / reps.size))
    assert reps.var() == pytest.approx(var, rel=0.03)  # sampling error of a variance from 40,000 draws ~1 %
    est = M.stratified_bootstrap_ratio(seeds, [np.ones(n)] * S, n_boot=40_000, seed=5)
    assert est.value == pytest.approx(np.concatenate(seeds).mean(), rel=1e-12) and est.n == S * n
    assert (est.lo, est.hi) == pytest.approx(tuple(np.quantile(reps, [0.025, 0.975])), rel=1e-12)


def test_identical_seeds_reduce_to_the_ordinary_bootstrap_spread():
    # Seeds with the same episodes: V_between = 0, so the variance is V_within / (n S), that of the
    # ordinary bootstrap of the S n pooled episodes.
    x = np.arange(50.0)
    S = 2
    reps = M._stratified_replicates([x] * S, [np.ones_like(x)] * S, n_boot=40_000, seed=2)
    assert reps.var() == pytest.approx(x.var() / (x.size * S), rel=0.03)


def test_a_ratio_statistic_pools_numerators_and_denominators():
    # Unequal seed sizes and a ratio: each replicate is sum(num) / sum(den) over what it drew.
    num = [np.array([2.0, 4.0]), np.array([6.0])]
    den = [np.array([1.0, 1.0]), np.array([2.0])]
    reps = M._stratified_replicates(num, den, n_boot=2000, seed=0)
    # Every possible draw gives a ratio between the extremes 2 and 4 (and 3 for the second seed alone).
    assert np.all((reps >= 2.0) & (reps <= 4.0))
    assert M.stratified_bootstrap_ratio(num, den).value == pytest.approx(12.0 / 4.0)


def test_constant_seeds_give_a_point_interval_and_is_seeded():
    s = [np.ones(10), np.ones(20)]
    est = M.pooled_success_rate(s)
    assert (est.value, est.lo, est.hi, est.n) == (1.0, 1.0, 1.0, 30)
    a = M.pooled_success_rate([[True, False, True], [False, False, True, True]], seed=3)
    assert a == M.pooled_success_rate([[True, False, True], [False, False, True, True]], seed=3)
    assert a.value == pytest.approx(4 / 7) and a.lo <= a.value <= a.hi


def test_pooled_mean_over_successes_and_decision_time():
    d = [np.array([10.0, 20.0, 99.0]), np.array([30.0, np.nan])]
    s = [np.array([True, True, False]), np.array([True, False])]
    est = M.pooled_mean_over_successes(d, s)
    assert est.value == pytest.approx(20.0) and est.n == 3  # NaN of a failed episode is ignored
    assert 10.0 <= est.lo <= est.value <= est.hi <= 30.0
    t = M.pooled_decision_time([[1e-3, 3e-3], [2e-3, np.nan]], [[1, 3], [2, 0]])
    assert t.value == pytest.approx((1e-3 + 9e-3 + 4e-3) / 6)


def test_undefined_cases_are_nan():
    est = M.pooled_mean_over_successes([np.array([1.0])], [np.array([False])])
    assert math.isnan(est.value) and math.isnan(est.lo) and est.n == 0
    assert math.isnan(M.pooled_success_rate([]).value)
    with pytest.raises(ValueError, match="nums and dens must be one pair of equal-length 1-D arrays per seed"):
        M.stratified_bootstrap_ratio([np.ones(3)], [np.ones(2)])


def test_paired_pooled_difference_pairs_scenarios_and_pools_seeds():
    rng = np.random.default_rng(3)
    hard = rng.random(300) < 0.5  # scenario difficulty shared by both arms
    a = np.array([(~hard) | (rng.random(300) < 0.3) for _ in range(2)], dtype=float)
    b = np.array([(~hard) | (rng.random(300) < 0.1) for _ in range(3)], dtype=float)
    d = M.paired_pooled_difference(a, b, n_boot=4000, seed=1)
    assert d.value == pytest.approx(a.mean() - b.mean(), rel=1e-12) and d.n == 300
    assert d.lo < d.value < d.hi and d.lo > 0  # a real gain of ~0.1 is resolved
    # The pairing: an unpaired interval (scenarios resampled independently per arm) is much wider.
    unpaired = M.bootstrap_mean(a.mean(0), n_boot=4000, seed=1), M.bootstrap_mean(b.mean(0), n_boot=4000, seed=1)
    assert (d.hi - d.lo) < 0.7 * ((unpaired[0].hi - unpaired[0].lo) + (unpaired[1].hi - unpaired[1].lo))
    # Identical arms: the interval straddles 0; shapes must agree.
    same = M.paired_pooled_difference(a, a, n_boot=2000)
    assert same.value == 0 and same.lo <= 0 <= same.hi
    with pytest.raises(ValueError, match="same n scenarios"):
        M.paired_pooled_difference(a, b[:, :10])
    # Two evaluation options of the same checkpoints: drawing the seeds jointly removes the seed spread.
    spread = np.array([a[0], hard.astype(float)])  # two very different "checkpoints"
    better = np.maximum(spread, (rng.random((2, 300)) < 0.3))
    joint = M.paired_pooled_difference(better, spread, n_boot=2000, same_seeds=True)
    indep = M.paired_pooled_difference(better, spread, n_boot=2000)
    assert joint.lo > 0 and (joint.hi - joint.lo) < (indep.hi - indep.lo)
    with pytest.raises(ValueError, match="as many rows"):
        M.paired_pooled_difference(a, b, same_seeds=True)
