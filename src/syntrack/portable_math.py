"""Elementwise functions with the same bits on every CPU, for the numbers computed outside the
compiled loop (references and their derivatives, the expression language).

numpy's float64 ufuncs are not that: `np.sin`, `np.exp`, `np.arctan2`, `np.tanh`, `np.hypot`,
`np.power`, ... dispatch to a SIMD kernel chosen by the CPU at import (SVML-based AVX-512
kernels, numpy's own AVX2 kernels) or to glibc's libm, which itself picks an FMA or an SSE2
build by CPU; their last bits differ, and a reference's last bits reach every result. These
are numpy ufuncs compiled by numba from `fdlibm` and `poly_trig` kernels (IEEE basic operations,
no fast-math), so they broadcast like numpy's and take floats or arrays of any shape, float64.
"""

from __future__ import annotations

from numba import vectorize

from syntrack import fdlibm
from syntrack.poly_trig import sincos_poly

_UNARY = ["float64(float64)"]
_BINARY = ["float64(float64, float64)"]


@vectorize(_UNARY, cache=True)
def sin(x):
    """sin x, x [rad]."""
    return sincos_poly(x)[0]


@vectorize(_UNARY, cache=True)
def cos(x):
    """cos x, x [rad]."""
    return sincos_poly(x)[1]


@vectorize(_UNARY, cache=True)
def arctan(x):
    """arctan x [rad]."""
    return fdlibm.atan(x)


@vectorize(_BINARY, cache=True)
def arctan2(y, x):
    """The angle of (x, y) [rad], in [-pi, pi]."""
    return fdlibm.atan2(y, x)


@vectorize(_BINARY, cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2), without overflow or underflow."""
    return fdlibm.hypot(x, y)
