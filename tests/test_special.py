"""ste_bench.belief._special (branch-free erfc / normal CDF / normal tail) against ``math.erfc``.

The slow twin is ``math.erfc`` applied elementwise (libm, correctly rounded to a few ulp).  Each test
asserts the accuracy the module's docstrings claim, on a dense grid plus random points, including x = 0,
negative x, the far tails (|x| up to 40) and the edges of the documented validity ranges.
"""

import math

import numpy as np
import pytest

from ste_bench.belief import _special as S

_ERFC = np.frompyfunc(math.erfc, 1, 1)
_SQRT2 = math.sqrt(2.0)


def erfc_ref(x):
    return _ERFC(np.asarray(x, dtype=np.float64)).astype(np.float64)


def normal_tail_ref(t):
    return 0.5 * erfc_ref(np.abs(t) / _SQRT2)


def normal_cdf_ref(t):
    return 0.5 * erfc_ref(-np.asarray(t, dtype=np.float64) / _SQRT2)


def run(array_fn, x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    array_fn(x, out)
    return out


def grid(lo, hi, n=200_001, seed=0):
    """Dense linspace plus as many uniform random points (off-grid values) on [lo, hi]."""
    return np.r_[np.linspace(lo, hi, n), np.random.default_rng(seed).uniform(lo, hi, n)]


def max_rel(got, want):
    assert np.all(want > 0)
    return float(np.max(np.abs(got - want) / want))


# ----------------------------------------------------------------------------------------------------
# erfc / erfc_pos
# ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("lo", "hi", "rtol"), [(0.0, 6.02, 1.2e-14), (6.02, 26.5, 2e-13)])
def test_erfc_relative_error_on_the_documented_ranges(lo, hi, rtol):
    x = grid(lo, hi)
    got = run(S.erfc_array, x)
    assert not np.isnan(got).any()
    assert max_rel(got, erfc_ref(x)) < rtol


def test_erfc_near_underflow_and_beyond_is_zero_never_nan():
    # (26.5, 26.55]: still normal doubles, same accuracy as below.
    x = grid(26.5, 26.55, n=20_001)
    assert max_rel(run(S.erfc_array, x), erfc_ref(x)) < 2e-13
    # (26.55, 26.6): the true value is subnormal (< 2.3e-308); the result is that small or 0.
    x = grid(26.55, 26.6, n=20_001)
    got = run(S.erfc_array, x)
    assert np.all((got >= 0.0) & (got <= 2.3e-308))
    assert np.max(np.abs(got - erfc_ref(x))) <= 2.3e-308
    # From 26.6 on: exactly 0 (the true value underflows), never NaN, also far beyond the clamp.
    x = np.r_[grid(26.6, 40.0, n=20_001), 1e3, 1e300, np.finfo(np.float64).max]
    got = run(S.erfc_array, x)
    assert np.all(got == 0.0)


def test_erfc_negative_x_is_two_minus_the_tail():
    x = grid(-6.02, 0.0)
    got = run(S.erfc_array, x)
    want = erfc_ref(x)
    # erfc(x) in [1, 2] here: absolute error <= 4 ulp of 2.0 (~1.8e-15), i.e. relative <= 1.8e-15.
    assert np.max(np.abs(got - want)) <= 4 * np.spacing(2.0)
    assert max_rel(got, want) < 1.8e-15
    # x <= -6: 2 - erfc(|x|) rounds to exactly 2.0, out to the far tail.
    x = np.r_[grid(-40.0, -6.0, n=20_001), -1e3, -np.finfo(np.float64).max]
    assert np.all(run(S.erfc_array, x) == 2.0)


def test_erfc_at_zero_and_scalar_entry_points():
    # x = 0 is not special-cased: erfc(0) = 1 to the formula's accuracy (1 + 7 ulp), both signs alike.
    got = run(S.erfc_array, np.array([0.0, -0.0]))
    assert got[0] == got[1] and abs(got[0] - 1.0) < 2e-15
    # The inline scalars are plain njit functions too: same values as the array wrappers.
    x = np.array([-3.7, -0.2, 0.0, 0.5, 4.0, 12.0, 30.0])
    assert [S.erfc(v) for v in x] == run(S.erfc_array, x).tolist()
    assert [S.erfc_pos(v) for v in np.abs(x)] == run(S.erfc_array, np.abs(x)).tolist()
    assert [S.normal_cdf(v) for v in x] == run(S.normal_cdf_array, x).tolist()
    assert [S.normal_tail(v) for v in x] == run(S.normal_tail_array, x).tolist()


def test_erfc_pos_equals_erfc_on_non_negative_x():
    x = grid(0.0, 40.0, n=5_001)
    assert np.array_equal(np.array([S.erfc_pos(v) for v in x]), run(S.erfc_array, x))


# ----------------------------------------------------------------------------------------------------
# normal_cdf
# ----------------------------------------------------------------------------------------------------


def test_normal_cdf_relative_error_and_symmetry():
    t = grid(-8.5, 8.5)
    got = run(S.normal_cdf_array, t)
    assert max_rel(got, normal_cdf_ref(t)) < 2e-14
    # Phi(t) + Phi(-t) = 1 to the tails' accuracy (both come from the same erfc_pos); Phi(0) ~ 1/2.
    assert np.max(np.abs(got + run(S.normal_cdf_array, -t) - 1.0)) < 2e-15
    assert np.allclose(run(S.normal_cdf_array, np.array([0.0, -0.0])), 0.5, rtol=2e-15, atol=0)
    # Lower tail below -8.5 keeps its relative accuracy (erfc_pos, no cancellation) to ~ -37.4 ...
    t = grid(-37.4, -8.5, n=50_001)
    assert max_rel(run(S.normal_cdf_array, t), normal_cdf_ref(t)) < 3e-13
    # ... then underflows to 0; the upper side is exactly 1; never NaN.
    t = np.r_[grid(-40.0, -37.7, n=1_001), -1e300]
    assert np.all(run(S.normal_cdf_array, t) == 0.0)
    t = np.r_[grid(8.5, 40.0, n=1_001), 1e300]
    assert np.all(run(S.normal_cdf_array, t) == 1.0)


# ----------------------------------------------------------------------------------------------------
# normal_tail (kernel range |t| <= T_CUT = 8.5)
# ----------------------------------------------------------------------------------------------------


def test_normal_tail_relative_error_within_t_cut():
    assert S.T_CUT == 8.5
    t = grid(-S.T_CUT, S.T_CUT, n=400_001)
    got = run(S.normal_tail_array, t)
    assert max_rel(got, normal_tail_ref(t)) < 3.5e-14
    assert np.array_equal(got, run(S.normal_tail_array, -t))  # even in t, bit for bit
    zero = run(S.normal_tail_array, np.array([0.0, -0.0]))
    assert zero[0] == zero[1] and abs(zero[0] - 0.5) < 1e-15
    # The cut itself is inside the valid range.
    edge = np.array([-S.T_CUT, S.T_CUT])
    assert max_rel(run(S.normal_tail_array, edge), normal_tail_ref(edge)) < 3.5e-14


def test_normal_tail_is_exactly_zero_beyond_t_cut():
    t = np.r_[np.nextafter(S.T_CUT, np.inf), grid(S.T_CUT, 40.0, n=20_001)[1:], 1e300]
    t = np.r_[t, -t]
    got = run(S.normal_tail_array, t)
    assert np.all(got == 0.0)
    # What is dropped is below eps/2 relative to 1 (the kernels' reason for the cut).
    assert normal_tail_ref(np.array([S.T_CUT]))[0] < np.spacing(1.0) / 2


def test_normal_tail_within_a_smaller_cut_equals_normal_tail_inside_and_zero_outside():
    from ste_bench.belief.information import KERNEL_T_CUT
    cut = KERNEL_T_CUT
    assert cut <= S.T_CUT
    t = grid(-cut, cut, n=100_001)
    out = np.empty_like(t)
    S.normal_tail_within_array(t, cut, out)
    assert np.array_equal(out, run(S.normal_tail_array, t))  # same polynomial, bit for bit
    beyond = np.r_[np.nextafter(cut, np.inf), grid(cut, 40.0, n=2_001)[1:], 1e300]
    beyond = np.r_[beyond, -beyond]
    out = np.empty_like(beyond)
    S.normal_tail_within_array(beyond, cut, out)
    assert np.all(out == 0.0)
    # What the kernel's cut drops per side is the bound its comment uses (Q(7.5) = 3.2e-14).
    assert normal_tail_ref(np.array([cut]))[0] < 3.3e-14


def test_normal_tail_split_recombines_to_normal_tail_within():
    """h * fast_exp(g) from ``normal_tail_split`` is ``normal_tail_within`` (same operations; the
    exact information kernel runs the two halves in separate loops), and exactly 0.0 beyond the cut."""
    from ste_bench.belief.information import KERNEL_T_CUT
    cut = KERNEL_T_CUT
    t = grid(-cut, cut, n=100_001)
    got = np.empty_like(t)
    S.normal_tail_split_array(t, cut, got)
    want = np.empty_like(t)
    S.normal_tail_within_array(t, cut, want)
    assert max_rel(got, want) <= 2.3e-16  # bit for bit up to fastmath's contraction freedom
    assert max_rel(got, normal_tail_ref(t)) < 3.5e-14
    beyond = np.r_[np.nextafter(cut, np.inf), grid(cut, 40.0, n=2_001)[1:], 1e300]
    beyond = np.r_[beyond, -beyond]
    out = np.empty_like(beyond)
    S.normal_tail_split_array(beyond, cut, out)
    assert np.all(out == 0.0)


# ----------------------------------------------------------------------------------------------------
# log_unit_interval (absolute error, for the P log P terms)
# ----------------------------------------------------------------------------------------------------

_LOG = np.frompyfunc(math.log, 1, 1)


def test_log_unit_interval_absolute_error_over_the_unit_interval():
    rng = np.random.default_rng(3)
    x = np.r_[
        np.linspace(1e-6, 1.0, 200_001),                      # dense near the top (most P values)
        10.0 ** rng.uniform(-300, 0, 200_000),                # every binade down to 1e-300
        np.linspace(math.sqrt(0.5) - 1e-3, math.sqrt(0.5) + 1e-3, 20_001),  # the mantissa switch
        [1e-300, 2.2250738585072014e-308, 0.5, 1.0, np.nextafter(1.0, 0.0)],
    ]
    got = run(S.log_unit_interval_array, x)
    want = _LOG(x).astype(np.float64)
    err = np.abs(got - want)
    assert np.all(err < S.LOG_UNIT_ABS_ERR + S.LOG_UNIT_REL_ERR * np.abs(want))
    assert float(err[x >= 1e-3].max()) < S.LOG_UNIT_ABS_ERR  # where P log P is not negligible
    assert abs(got[-2]) < 1e-16  # log 1 = 0
