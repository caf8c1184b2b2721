"""Accuracy of the vectorisable exp/log (ste_bench/sim/_fastmath.py) against NumPy's libm-quality ones."""

import numpy as np
import pytest

from ste_bench.sim._fastmath import exp_array, log_array, sum_log_blocked

# Documented bounds (see the _fastmath module docstring), with a little headroom.
EXP_RTOL_NEAR = 1e-15  # x in [-10, 0]
EXP_RTOL_FAR = 5e-14  # x in [-708, -10]: |k| * 2.3e-17 from fastmath folding the two-part ln 2
LOG_RTOL = 1e-15


def _exp(x):
    out = np.empty_like(x)
    exp_array(np.ascontiguousarray(x, dtype=np.float64), out)
    return out


def _log(x):
    out = np.empty_like(x)
    log_array(np.ascontiguousarray(x, dtype=np.float64), out)
    return out


@pytest.mark.parametrize(("lo", "hi", "rtol"), [(-10.0, 0.0, EXP_RTOL_NEAR), (-708.0, -10.0, EXP_RTOL_FAR)])
def test_exp_relative_error(lo, hi, rtol):
    x = np.random.default_rng(0).uniform(lo, hi, 200_000)
    ref = np.exp(x)
    assert np.max(np.abs(_exp(x) - ref) / ref) < rtol


def test_exp_edge_cases():
    x = np.array([0.0, -0.0, -1e-300, -5e-324, -1e-17, -0.5 * np.log(2.0), -708.0])
    np.testing.assert_allclose(_exp(x), np.exp(x), rtol=EXP_RTOL_FAR, atol=0)
    assert _exp(np.array([0.0]))[0] == 1.0


def test_exp_very_negative_flushes_to_zero_without_nan():
    x = np.array([-708.5, -745.0, -800.0, -1e10, -1e300, -np.finfo(np.float64).max])
    out = _exp(x)
    assert np.all(out == 0.0)


def test_log_relative_error_wide_range():
    rng = np.random.default_rng(1)
    x = np.concatenate([10.0 ** rng.uniform(-300, 300, 200_000), rng.uniform(0.5, 2.0, 200_000)])
    ref = np.log(x)
    got = _log(x)
    near_one = np.abs(ref) < 1e-3
    assert np.max(np.abs(got - ref)[~near_one] / np.abs(ref[~near_one])) < LOG_RTOL
    assert np.max(np.abs(got - ref)[near_one]) < 3e-16  # absolute near 1, where log -> 0


def test_log_edge_cases():
    x = np.array([1.0, 2.0, 0.5, np.sqrt(2.0), np.nextafter(np.sqrt(2.0), 3.0), np.nextafter(1.0, 2.0),
                  np.nextafter(1.0, 0.0), np.finfo(np.float64).tiny, np.finfo(np.float64).max, 1e-24])
    np.testing.assert_allclose(_log(x), np.log(x), rtol=LOG_RTOL, atol=3e-16)
    assert _log(np.array([1.0]))[0] == 0.0


@pytest.mark.parametrize("block", [1, 8, 16, 64])
def test_blocked_log_product_equals_sum_of_logs(block):
    """sum_i log x_i via one log per block of mantissa products (the history-loop trick), extremes too."""
    rng = np.random.default_rng(2)
    tiny, huge = np.finfo(np.float64).tiny, np.finfo(np.float64).max
    cases = [
        10.0 ** rng.uniform(-300, 300, 1000),
        rng.uniform(0.5, 2.0, 1000),
        np.full(500, tiny),  # a product of these would underflow at once
        np.full(500, huge),  # ... or overflow
        np.full(300, 1e-24),  # sigma_env^2 at MIN_SIGMA_ENV
        np.concatenate([np.full(100, 1e-300), np.full(100, 1e300)]),
        np.nextafter(2.0, 0.0) * np.ones(64),  # mantissas just below 2: largest product per block
        np.array([1.0]),
    ]
    for x in cases:
        logs = np.log(x)
        ref, scale = float(np.sum(logs)), float(np.sum(np.abs(logs)))  # scale: cancelling sums too
        got = sum_log_blocked(x, block)
        assert abs(got - ref) <= 1e-13 * max(scale, 1.0), (x[:3], got, ref)
