"""Eq. 1 plume kernels against the NumPy twin, conventions, edge cases and validation."""

import math

import numpy as np
import pytest

from ste_bench.sim.plume import PlumeParams, concentration, concentration_at, concentration_kernel
from tests.reference.numpy_kernels import concentration_np

# Relative tolerance per unit of exponent magnitude.  The exponent is a sum of terms (wind, -r/lambda)
# that can each be ~1e5 and cancel to ~-600 (D = 1e-3, V = 5), so the kernel (terms from
# PlumeParams.constants) and the twin (terms from D, tau, V, chi) legitimately differ by about
# (sum of |terms|) * 1e-16 in the exponent; fast_exp's own error (tests/test_fastmath.py) is smaller.
RTOL_PER_EXPONENT = 1e-15


def _assert_close(got, ref, scale):
    big = ref > 1e-300
    assert np.all(np.abs(got[~big]) <= 1e-300)  # underflowed values: flushed to 0 or tiny
    rel = np.abs(got[big] - ref[big]) / ref[big]
    assert np.all(rel <= RTOL_PER_EXPONENT * scale[big]), np.max(rel / scale[big])


def _exponent_magnitude(px, py, xs, ys, p):
    r = np.maximum(np.hypot(px - xs, py - ys), p.r_min)
    wind = p.V / (2 * p.D) * (np.abs((px - xs) * math.sin(p.chi)) + np.abs((py - ys) * math.cos(p.chi)))
    return 1.0 + wind + r / p.lambda_


def _kernel(px, py, xs, ys, qs, plume):
    out = np.empty_like(xs)
    concentration_kernel(px, py, xs, ys, qs, plume.constants(), out)
    return out


def _twin(px, py, xs, ys, qs, p):
    return concentration_np(px, py, xs, ys, qs, p.D, p.tau, p.V, p.chi, p.r_min)


@pytest.mark.parametrize("D", [1e-3, 1.0, 15.0, 1e3])
@pytest.mark.parametrize("tau", [1e-2, 100.0, 1e5])
@pytest.mark.parametrize("V", [0.0, 2.0, 5.0])
def test_kernel_matches_twin(D, tau, V):
    rng = np.random.default_rng(int(D * 7 + tau + V))
    p = PlumeParams(D=D, tau=tau, V=V, chi=rng.uniform(0, 2 * np.pi))
    n = 2000
    xs, ys = rng.uniform(0, 60, n), rng.uniform(0, 60, n)
    qs = rng.uniform(0, 5000, n)
    px, py = rng.uniform(0, 60, 2)
    got = _kernel(px, py, xs, ys, qs, p)
    ref = _twin(px, py, xs, ys, qs, p)
    assert np.all(np.isfinite(got)) and np.all(got >= 0)
    _assert_close(got, ref, _exponent_magnitude(px, py, xs, ys, p))


def test_sensor_on_source_is_finite_and_uses_r_min():
    p = PlumeParams(D=1.0, tau=100.0, V=1.0, chi=0.0, r_min=0.1)
    c = concentration((30.0, 40.0), [30.0], [40.0], [1000.0], p)[0]
    lam = p.lambda_
    expected = 1000.0 / (4 * math.pi * 1.0 * 0.1) * math.exp(-0.1 / lam)
    assert math.isfinite(c)
    assert c == pytest.approx(expected, rel=1e-14)


def test_no_wind_is_isotropic():
    p = PlumeParams(D=2.0, tau=500.0, V=0.0, chi=1.3)
    c = [concentration_at(30.0 + 5 * math.cos(a), 30.0 + 5 * math.sin(a), 30.0, 30.0, 100.0, p.constants())
         for a in np.linspace(0, 2 * np.pi, 9)]
    np.testing.assert_allclose(c, c[0], rtol=1e-14)


def test_huge_q_and_far_upwind_no_nan():
    p = PlumeParams(D=1e-3, tau=1e5, V=5.0, chi=0.0)
    # chi = 0 advects to -y, so +y is upwind: the literal three-exponential product is inf * 0 here.
    xs = np.array([0.0, 0.0, 0.0])
    ys = np.array([0.0, -1000.0, 1000.0])
    qs = np.array([1e12, 1e12, 1e12])
    c = concentration((0.0, 500.0), xs, ys, qs, p)
    assert np.all(np.isfinite(c)) and np.all(c >= 0)
    with np.errstate(over="ignore", invalid="ignore"):
        e1 = np.exp(5.0 * 1000.0 / (2e-3))  # the literal form's first factor overflows
    assert np.isinf(e1)


def test_chi_zero_advects_toward_minus_y():
    p = PlumeParams(D=1.0, tau=400.0, V=1.0, chi=0.0)
    k = p.constants()
    down = concentration_at(30.0, 25.0, 30.0, 30.0, 1000.0, k)
    up = concentration_at(30.0, 35.0, 30.0, 30.0, 1000.0, k)
    assert down > up


def test_chi_quarter_turn_advects_toward_plus_x():
    p = PlumeParams(D=1.0, tau=400.0, V=1.0, chi=math.pi / 2)
    k = p.constants()
    assert concentration_at(35.0, 30.0, 30.0, 30.0, 1.0, k) > concentration_at(25.0, 30.0, 30.0, 30.0, 1.0, k)


def test_scalar_matches_kernel():
    p = PlumeParams(D=3.0, tau=300.0, V=2.0, chi=0.7)
    rng = np.random.default_rng(3)
    xs, ys, qs = rng.uniform(0, 60, 50), rng.uniform(0, 60, 50), rng.uniform(0, 5000, 50)
    vec = concentration((12.0, 20.0), xs, ys, qs, p)
    sca = [concentration_at(12.0, 20.0, a, b, c, p.constants()) for a, b, c in zip(xs, ys, qs, strict=True)]
    np.testing.assert_array_equal(vec, sca)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"D": -1.0}, "diffusivity"),
        ({"D": 0.0}, "diffusivity"),
        ({"tau": 0.0}, "lifetime"),
        ({"V": -0.1}, "wind speed"),
        ({"r_min": 0.0}, "r_min"),
        ({"chi": float("nan")}, "finite"),
    ],
)
def test_plume_params_validation(kwargs, match):
    base = {"D": 1.0, "tau": 100.0, "V": 1.0, "chi": 0.0}
    with pytest.raises(ValueError, match=match):
        PlumeParams(**{**base, **kwargs})


def test_public_function_validates_shapes_and_position():
    p = PlumeParams(D=1.0, tau=100.0, V=1.0, chi=0.0)
    with pytest.raises(ValueError, match="equal length"):
        concentration((0.0, 0.0), [1.0, 2.0], [1.0], [1.0], p)
    with pytest.raises(ValueError, match="finite"):
        concentration((np.nan, 0.0), [1.0], [1.0], [1.0], p)
