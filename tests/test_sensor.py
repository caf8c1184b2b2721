"""Eq. 2-3 sensor model: likelihood kernels against the NumPy twin, absurd readings, validation."""

import math

import numpy as np
import pytest

from ste_bench.sim.sensor import SensorModel, log_likelihood, log_likelihood_at, log_likelihood_kernel
from tests.reference.numpy_kernels import log_likelihood_np

RTOL = 1e-13  # fast_log is within 5e-16; the sum of the two terms can cancel a little


@pytest.mark.parametrize(("sigma_env", "beta"), [(0.4, 0.25), (0.5, 0.4), (1e-6, 0.0), (2.0, 0.0)])
def test_kernel_matches_twin(sigma_env, beta):
    rng = np.random.default_rng(7)
    c = np.concatenate([rng.exponential(5.0, 2000), [0.0, 1e-300, 1e12]])
    s = SensorModel(sigma_env, beta)
    for z in (0.0, 1.3, -2.0, 50.0, 1e6):
        got = log_likelihood(z, c, s)
        ref = log_likelihood_np(z, c, sigma_env, beta)
        np.testing.assert_allclose(got, ref, rtol=RTOL, atol=1e-13)


def test_scalar_kernel_and_closed_form():
    z, c, se, b = 1.7, 1.1, 0.4, 0.25
    s2 = se**2 + (b * c) ** 2
    ref = -0.5 * (z - c) ** 2 / s2 - 0.5 * math.log(2 * math.pi * s2)
    assert log_likelihood_at(z, c, se**2, b**2) == pytest.approx(ref, rel=1e-14)
    out = np.empty(1)
    log_likelihood_kernel(z, np.array([c]), se**2, b**2, out)
    assert out[0] == log_likelihood_at(z, c, se**2, b**2)


@pytest.mark.parametrize("z", [1e300, -1e300, np.finfo(np.float64).max, -np.finfo(np.float64).max])
def test_absurd_finite_readings_give_finite_loglik(z):
    c = np.array([0.0, 1.0, 1e12])
    ll = log_likelihood(z, c, SensorModel(MIN := 1e-12, 0.25))
    assert np.all(np.isfinite(ll)), (MIN, ll)
    assert np.all(np.isfinite(log_likelihood(z, c, SensorModel(0.4, 0.0))))


@pytest.mark.parametrize("z", [np.nan, np.inf, -np.inf])
def test_non_finite_reading_rejected(z):
    with pytest.raises(ValueError, match="not finite"):
        log_likelihood(z, np.array([1.0]), SensorModel(0.4, 0.25))


def test_sensor_validation_messages():
    with pytest.raises(ValueError, match="sigma_env"):
        SensorModel(0.0, 0.1)
    with pytest.raises(ValueError, match="sigma_env"):
        SensorModel(1e-13, 0.1)
    with pytest.raises(ValueError, match="beta"):
        SensorModel(0.4, -0.1)


def test_sample_statistics():
    rng = np.random.default_rng(0)
    s = SensorModel(0.4, 0.25)
    z = np.array([s.sample(2.0, rng) for _ in range(20000)])
    sd = math.sqrt(0.4**2 + (0.25 * 2.0) ** 2)
    assert abs(z.mean() - 2.0) < 4 * sd / math.sqrt(z.size)
    assert z.std() == pytest.approx(sd, rel=0.03)
    clipped = SensorModel(0.4, 0.25, clip_at_zero=True)
    assert min(clipped.sample(0.0, rng) for _ in range(200)) >= 0.0
