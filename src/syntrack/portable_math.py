"""Elementwise functions with the same bits on every CPU, for the numbers computed outside the
compiled loop (references and their derivatives, the expression language).

numpy's float64 ufuncs are not that: `np.sin`, `np.exp`, `np.arctan2`, `np.tanh`, `np.hypot`,
`np.power`, ... dispatch to a SIMD kernel chosen by the CPU at import (SVML-based AVX-512
kernels, numpy's own AVX2 kernels) or to glibc's libm, which itself picks an FMA or an SSE2
build by CPU; their last bits differ, and a reference's last bits reach every result. These
are numpy ufuncs compiled by numba from `fdlibm` and `poly_trig` kernels (IEEE basic operations,
no fast-math), so they broadcast like numpy's and take floats or arrays of any shape, float64.
Each is compiled (or loaded from numba's cache) when first called, not at import.
"""

from __future__ import annotations

from numba import vectorize

from syntrack import fdlibm, fdlibm_exp
from syntrack.poly_trig import sincos_poly


@vectorize(cache=True)
def sin(x):
    """sin x, x [rad]."""
    return sincos_poly(x)[0]


@vectorize(cache=True)
def cos(x):
    """cos x, x [rad]."""
    return sincos_poly(x)[1]


@vectorize(cache=True)
def arctan(x):
    """arctan x [rad]."""
    return fdlibm.atan(x)


@vectorize(cache=True)
def arctan2(y, x):
    """The angle of (x, y) [rad], in [-pi, pi]."""
    return fdlibm.atan2(y, x)


@vectorize(cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2), without overflow or underflow."""
    return fdlibm.hypot(x, y)


@vectorize(cache=True)
def tan(x):
    """tan x, x [rad]."""
    return fdlibm.tan(x)


@vectorize(cache=True)
def arcsin(x):
    """arcsin x [rad], nan outside [-1, 1]."""
    return fdlibm.asin(x)


@vectorize(cache=True)
def arccos(x):
    """arccos x [rad], nan outside [-1, 1]."""
    return fdlibm.acos(x)


@vectorize(cache=True)
def exp(x):
    """e^x."""
    return fdlibm_exp.exp(x)


@vectorize(cache=True)
def log(x):
    """The natural logarithm, nan below 0, -inf at 0."""
    return fdlibm_exp.log(x)


@vectorize(cache=True)
def power(x, y):
    """x^y, with C99's special values."""
    return fdlibm_exp.pow(x, y)


@vectorize(cache=True)
def sinh(x):
    """sinh x."""
    return fdlibm_exp.sinh(x)


@vectorize(cache=True)
def cosh(x):
    """cosh x."""
    return fdlibm_exp.cosh(x)


@vectorize(cache=True)
def tanh(x):
    """tanh x."""
    return fdlibm_exp.tanh(x)
