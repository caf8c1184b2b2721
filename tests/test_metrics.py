"""Metrics against hand-computed values, textbook formulas and scipy (formulas in ste_bench/report/metrics.py)."""

import math
from fractions import Fraction
from statistics import NormalDist

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from ste_bench.report import metrics as M


def test_wilson_interval_hand_values():
    # 8/10: the textbook Wilson 95% interval (0.4902, 0.9433).
    lo, hi = M.wilson_interval(8, 10)
    assert lo == pytest.approx(0.490162, abs=1e-6) and hi == pytest.approx(0.943318, abs=1e-6)
    # 0/n: lower bound 0, upper bound z^2 / (n + z^2).
    z = 1.959963984540054
    lo, hi = M.wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z * z / (10 + z * z))
    lo, hi = M.wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(1 - z * z / (10 + z * z))
    assert all(math.isnan(v) for v in M.wilson_interval(0, 0))
    with pytest.raises(ValueError, match=r"k=11 must lie in \[0, n=10\]"):
        M.wilson_interval(11, 10)


def test_success_rate():
    e = M.success_rate([True] * 8 + [False] * 2)
    assert e.value == 0.8 and e.n == 10
    assert (e.lo, e.hi) == M.wilson_interval(8, 10)


def test_bootstrap_mean_is_seeded_and_brackets_the_mean():
    v = np.arange(20.0)
    a = M.bootstrap_mean(v, seed=3)
    assert a == M.bootstrap_mean(v, seed=3)
    assert a.value == 9.5 and a.lo < 9.5 < a.hi
    # Constant data: the interval collapses to the point.
    c = M.bootstrap_mean([4.0] * 7)
    assert (c.value, c.lo, c.hi) == (4.0, 4.0, 4.0)
    assert math.isnan(M.bootstrap_mean([]).value)


def test_mtd_uses_successes_only():
    d = [10.0, 20.0, 1000.0, 30.0]
    s = [True, True, False, True]
    e = M.mean_travel_distance(d, s, n_boot=2000)
    assert e.value == 20.0 and e.n == 3 and 10.0 <= e.lo <= e.hi <= 30.0
    assert math.isnan(M.mean_travel_distance([5.0], [False]).value)


def test_decision_time_weights_each_decision_equally():
    # episode A: 1 decision of 1 s; episode B: 3 decisions averaging 3 s -> (1 + 9) / 4 = 2.5 s.
    dt = M.decision_time([1.0, 3.0, float("nan")], [1, 3, 0], [1.0, 5.0, float("nan")], n_boot=500)
    assert dt["mean"].value == 2.5 and dt["mean"].n == 2
    assert 1.0 <= dt["mean"].lo <= dt["mean"].hi <= 3.0
    assert dt["p95"].value == 3.0  # mean of the per-episode p95s


def test_mcnemar_exact_hand_values():
    assert M.mcnemar_exact(0, 0) == 1.0
    assert M.mcnemar_exact(1, 5) == pytest.approx(14 / 64)  # 2 * (C(6,0) + C(6,1)) / 2^6
    assert M.mcnemar_exact(0, 6) == pytest.approx(2 / 64)
    assert M.mcnemar_exact(3, 3) == 1.0


def test_paired_comparison_on_shared_ids():
    ids_a = [0, 1, 2, 3, 4, 5]
    sa = [True, True, True, False, True, True]
    da = [10.0, 12.0, 14.0, 99.0, 20.0, 30.0]
    ids_b = [5, 4, 3, 2, 1, 0, 77]  # other order, one id A lacks
    sb = [False, True, True, False, True, True, True]
    db = [1.0, 16.0, 50.0, 1.0, 10.0, 8.0, 1.0]
    c = M.paired_comparison(ids_a, sa, da, ids_b, sb, db, n_boot=2000)
    assert c.n_shared == 6
    assert c.sr_a == pytest.approx(5 / 6) and c.sr_b == pytest.approx(4 / 6)
    assert c.sr_diff.value == pytest.approx(1 / 6)
    # A-only: ids 2 and 5; B-only: id 3.
    assert (c.a_only, c.b_only) == (2, 1) and c.mcnemar_p == pytest.approx(1.0)
    # both solved: ids 0 (10-8), 1 (12-10), 4 (20-16) -> mean diff 8/3.
    assert c.mtd_diff.value == pytest.approx(8 / 3) and c.mtd_diff.n == 3
    assert c.sr_diff.lo <= c.sr_diff.value <= c.sr_diff.hi


def test_paired_comparison_rejects_duplicate_ids():
    with pytest.raises(ValueError, match="duplicate"):
        M.paired_comparison([1, 1], [True, True], [1, 1], [1], [True], [1])


def test_summarise_and_format():
    df = pd.DataFrame({
        "success": [True, False, True, True],
        "distance_m": [10.0, 600.0, 20.0, 30.0],
        "decision_time_mean_s": [1e-3, 2e-3, 1e-3, 1e-3],
        "decision_time_p95_s": [2e-3, 3e-3, 2e-3, 2e-3],
        "n_decisions": [5, 300, 10, 15],
        "reason": ["converged", "max_steps", "converged", "converged"],
    })
    m = M.summarise(df, n_boot=500)
    assert m["n"] == 4 and m["sr"].value == 0.75 and m["mtd"].value == 20.0
    assert m["reasons"] == {"converged": 3, "max_steps": 1}
    assert m["sr"].format(scale=100, digits=1, unit="%").startswith("75.0 %")
    assert M.Estimate(float("nan"), 0, 0, 0).format() == "n/a"


# ----------------------------------------------------------------------------- against analytic values / scipy

def _textbook_wilson(k, n, conf=0.95):
    """Wilson (1927) score interval written out here, independently of the module (and of scipy)."""
    z = NormalDist().inv_cdf(0.5 + conf / 2)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize("k, n", [(1, 1), (3, 7), (8, 10), (81, 263), (500, 1000), (977, 1000), (1999, 2000),
                                  (1, 2000), (1234, 2000)])
@pytest.mark.parametrize("conf", [0.9, 0.95, 0.99])
def test_wilson_equals_the_textbook_formula_and_scipy(k, n, conf):
    lo, hi = M.wilson_interval(k, n, conf)
    t_lo, t_hi = _textbook_wilson(k, n, conf)
    assert lo == pytest.approx(t_lo, abs=1e-12) and hi == pytest.approx(t_hi, abs=1e-12)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=conf, method="wilson")
    assert lo == pytest.approx(ci.low, abs=1e-15) and hi == pytest.approx(ci.high, abs=1e-15)


def test_wilson_published_example():
    # Newcombe (1998), Stat. Med. 17:857, example 81/263: Wilson score interval 0.2553 to 0.3662.
    lo, hi = M.wilson_interval(81, 263)
    assert round(lo, 4) == 0.2553 and round(hi, 4) == 0.3662
    with pytest.raises(ValueError, match="conf"):
        M.wilson_interval(5, 10, conf=1.0)


def _exact_mcnemar(b, c):
    """2 * sum_{i <= min(b, c)} C(m, i) / 2^m in exact rational arithmetic (no float overflow), capped at 1."""
    m = b + c
    if m == 0:
        return 1.0
    tail = Fraction(sum(math.comb(m, i) for i in range(min(b, c) + 1)), 2**m)
    return float(min(Fraction(1), 2 * tail))


@pytest.mark.parametrize("b, c", [(0, 1), (1, 0), (2, 9), (9, 2), (4, 4), (7, 20), (0, 12), (30, 45),
                                  (700, 800), (1000, 1100), (1500, 0)])
def test_mcnemar_equals_the_binomial_sum_and_scipy(b, c):
    p = M.mcnemar_exact(b, c)
    assert math.isfinite(p) and 0.0 <= p <= 1.0
    assert p == pytest.approx(_exact_mcnemar(b, c), rel=1e-9, abs=1e-300)
    assert p == pytest.approx(min(1.0, stats.binomtest(b, b + c, 0.5).pvalue), rel=1e-12, abs=1e-300)


def test_mcnemar_small_case_by_hand():
    # b = 2, c = 9, m = 11: 2 * (1 + 11 + 55) / 2048 = 134 / 2048.
    assert M.mcnemar_exact(2, 9) == pytest.approx(134 / 2048, rel=1e-12)
    assert M.mcnemar_exact(0, 1) == 1.0  # 2 * 1/2
    with pytest.raises(ValueError, match="discordant counts must be >= 0"):
        M.mcnemar_exact(-1, 3)


def test_compare_of_two_2000_episode_runs_with_1500_discordant_pairs_is_finite():
    # Used to overflow: the old code computed 2.0 ** m, which fails for m > 1023.
    rng = np.random.default_rng(0)
    ids = np.arange(2000)
    sa = np.zeros(2000, dtype=bool)
    sb = np.zeros(2000, dtype=bool)
    sa[:700] = True          # 700 A-only
    sb[700:1500] = True      # 800 B-only
    sa[1500:1800] = sb[1500:1800] = True
    dist = rng.uniform(10, 100, 2000)
    c = M.paired_comparison(ids, sa, dist, ids[::-1], sb[::-1], dist[::-1], n_boot=200)
    assert (c.a_only, c.b_only) == (700, 800)
    assert math.isfinite(c.mcnemar_p) and c.mcnemar_p == pytest.approx(stats.binomtest(700, 1500).pvalue)
    assert c.mcnemar_p == pytest.approx(_exact_mcnemar(700, 800), rel=1e-9)


def test_bootstrap_interval_is_close_to_the_normal_theory_interval():
    # For the mean of 0..399 the percentile bootstrap approaches mean -+ z * sd / sqrt(n) (population sd,
    # as the bootstrap resamples the empirical distribution): 199.5 -+ 1.96 * 115.47 / 20 = -+ 11.32.
    v = np.arange(400.0)
    e = M.bootstrap_mean(v, n_boot=10_000, seed=0)
    half = 1.959964 * v.std() / math.sqrt(v.size)
    assert e.value == 199.5
    assert e.lo == pytest.approx(199.5 - half, abs=0.6) and e.hi == pytest.approx(199.5 + half, abs=0.6)


PINNED_BOOTSTRAP = (6.95, 11.95)


def test_seeded_bootstrap_numbers_are_pinned():
    # The README's intervals come from these seeded resamples: a change of generator or block size moves them.
    e = M.bootstrap_mean(np.arange(20.0), seed=0)
    assert (round(e.lo, 6), round(e.hi, 6)) == PINNED_BOOTSTRAP
