"""poly_trig's polynomial sin, cos and hypot against libm and mpmath: the error bounds its
docstring states (1 ulp within POLY_EXACT_RANGE_RAD), its edge cases, and libm bit for bit
when poly is False."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from numba import njit

from syntrack.poly_trig import POLY_EXACT_RANGE_RAD, hypot, hypot_poly, sincos, sincos_poly


@njit(cache=True)
def _sincos_all(xs, poly):
    s = np.empty_like(xs)
    c = np.empty_like(xs)
    for i in range(xs.shape[0]):
        if poly:
            s[i], c[i] = sincos(xs[i], True)
        else:
            s[i], c[i] = sincos(xs[i], False)
    return s, c


def _ulps(got, want):
    """|got - want| in units of the last place of want (of the smallest normal near 0)."""
    return np.abs(got - want) / np.spacing(np.maximum(np.abs(want), 2.2250738585072014e-308))


def _grid():
    rng = np.random.default_rng(16)
    return np.concatenate([
        np.linspace(-20.0, 20.0, 400_001),  # dense where the loop's angles live
        rng.uniform(-POLY_EXACT_RANGE_RAD, POLY_EXACT_RANGE_RAD, 100_000),
        np.pi / 2 * np.arange(-64, 65),  # the reduction's quadrant boundaries
        np.pi / 4 * np.arange(-64, 65, 2),
        [1e-300, -1e-300, 5e-324, 1e-8, -1e-8, POLY_EXACT_RANGE_RAD, -POLY_EXACT_RANGE_RAD],
    ])


def test_within_one_ulp_of_libm_over_a_dense_grid():
    xs = _grid()
    s, c = _sincos_all(xs, True)
    assert _ulps(s, np.sin(xs)).max() <= 1.0
    assert _ulps(c, np.cos(xs)).max() <= 1.0
    assert np.mean(s == np.sin(xs)) > 0.9  # mostly the same double


def test_within_one_ulp_of_the_exact_value():
    mpmath.mp.prec = 120
    xs = np.random.default_rng(3).choice(_grid(), 3000, replace=False)
    s, c = _sincos_all(xs, True)
    for x, si, ci in zip(xs, s, c, strict=True):
        exact_s, exact_c = mpmath.sin(mpmath.mpf(x)), mpmath.cos(mpmath.mpf(x))
        assert abs(mpmath.mpf(si) - exact_s) <= np.spacing(abs(float(exact_s))), x
        assert abs(mpmath.mpf(ci) - exact_c) <= np.spacing(abs(float(exact_c))), x


def test_libm_when_poly_is_false_bit_for_bit():
    xs = np.random.default_rng(5).uniform(-1e3, 1e3, 10_000)
    s, c = _sincos_all(xs, False)
    assert np.array_equal(s, np.sin(xs)) and np.array_equal(c, np.cos(xs))


def test_edge_cases():
    s, c = sincos_poly(-0.0)
    assert (s, c) == (0.0, 1.0) and math.copysign(1.0, s) == -1.0
    s, c = sincos_poly(0.0)
    assert math.copysign(1.0, s) == 1.0
    for bad in (math.nan, math.inf, -math.inf):
        assert all(math.isnan(v) for v in sincos_poly(bad))
    assert sincos_poly(5e-324) == (5e-324, 1.0)


@pytest.mark.parametrize("x", [1e7, -3.3e9, 1e12])
def test_beyond_the_exact_range_the_error_is_that_of_x_itself(x):
    mpmath.mp.prec = 200
    s, c = sincos_poly(x)
    bound = 4 * abs(x) * 2.0**-53  # a few ulps of x, absolute
    assert abs(mpmath.mpf(s) - mpmath.sin(mpmath.mpf(x))) <= bound
    assert abs(mpmath.mpf(c) - mpmath.cos(mpmath.mpf(x))) <= bound


def test_hypot_within_one_ulp_of_libm():
    rng = np.random.default_rng(7)
    d = rng.normal(size=(20_000, 2)) * 10.0 ** rng.integers(-8, 8, size=(20_000, 1))
    got = np.array([hypot_poly(a, b) for a, b in d[:2000]])
    want = np.hypot(d[:2000, 0], d[:2000, 1])
    assert _ulps(got, want).max() <= 1.0
    assert all(hypot(a, b, False) == np.hypot(a, b) for a, b in d[:200])  # libm's (C) hypot
