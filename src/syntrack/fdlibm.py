"""Scalar elementary functions from IEEE basic operations alone (fdlibm's algorithms).

Each kernel is straight arithmetic (+ - * /, sqrt, comparisons, copysign, and scaling by powers
of two, all exact or correctly rounded), compiled by numba without fast-math: LLVM then may
neither contract a*b + c into a fused multiply-add nor reorder a sum, so a kernel gives the same
bits on every IEEE-754 CPU, whatever its vector extensions. That is what numpy's ufuncs (SIMD
kernels chosen by CPU) and glibc's libm (an FMA or an SSE2 build chosen by CPU) do not give.

The algorithms and coefficients are fdlibm's (Sun Microsystems, 1993: "Developed at SunPro, a
Sun Microsystems, Inc. business. Permission to use, copy, modify, and distribute this software
is freely granted, provided that this notice is preserved."); their error is below 1 ulp,
measured against mpmath in tests/test_fdlibm.py. sin and cos are `poly_trig.sincos_poly`.
"""

from __future__ import annotations

import math

from numba import njit

_ATAN_HI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
            9.82793723247329054082e-01, 1.57079632679489655800e+00)  # atan(0.5, 1, 1.5, inf)
_ATAN_LO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
            1.39033110312309984516e-17, 6.12323399573676603587e-17)
_AT0, _AT1, _AT2, _AT3 = (3.33333333333329318027e-01, -1.99999999998764832476e-01,
                          1.42857142725034663711e-01, -1.11111104054623557880e-01)
_AT4, _AT5, _AT6, _AT7 = (9.09088713343650656196e-02, -7.69187620504482999495e-02,
                          6.66107313738753120669e-02, -5.83357013379057348645e-02)
_AT8, _AT9, _AT10 = (4.97687799461593236017e-02, -3.65315727442169155270e-02,
                     1.62858201153657823623e-02)
_PI = 3.1415926535897931160e+00
_PI_LO = 1.2246467991473531772e-16  # pi - _PI
_PI_O_2 = 1.5707963267948965580e+00
_PI_O_4 = 7.8539816339744827900e-01


@njit(cache=True, error_model="numpy")
def atan(x):
    """arctan x [rad] in [-pi/2, pi/2] (fdlibm s_atan.c); nan gives nan, +-0 gives +-0."""
    ax = abs(x)
    if not ax < 7.378697629483821e19:  # 2**66: atan is pi/2 to rounding (or x is nan)
        if ax != ax:
            return x + x
        return math.copysign(_ATAN_HI[3] + _ATAN_LO[3], x)
    if ax < 0.4375:
        if ax < 7.450580596923828e-09:  # 2**-27: atan x = x to rounding
            return x
        part = -1
        r = x
    else:
        if ax < 1.1875:
            if ax < 0.6875:
                part, r = 0, (2.0 * ax - 1.0) / (2.0 + ax)
            else:
                part, r = 1, (ax - 1.0) / (ax + 1.0)
        elif ax < 2.4375:
            part, r = 2, (ax - 1.5) / (1.0 + 1.5 * ax)
        else:
            part, r = 3, -1.0 / ax
    z = r * r
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if part < 0:
        return r - r * (s1 + s2)
    z = _ATAN_HI[part] - ((r * (s1 + s2) - _ATAN_LO[part]) - r)
    return math.copysign(z, x)


@njit(cache=True, error_model="numpy")
def atan2(y, x):
    """The angle of (x, y) [rad] in [-pi, pi] (fdlibm e_atan2.c), signed zeros and infinities
    as C99's atan2."""
    if x != x or y != y:
        return x + y
    if x == 1.0:
        return atan(y)
    y_negative = math.copysign(1.0, y) < 0.0
    x_negative = math.copysign(1.0, x) < 0.0
    if y == 0.0:
        if not x_negative:
            return y
        return -_PI if y_negative else _PI
    if x == 0.0:
        return -_PI_O_2 if y_negative else _PI_O_2
    if math.isinf(x):
        if math.isinf(y):
            z = 3.0 * _PI_O_4 if x_negative else _PI_O_4
        else:
            z = _PI if x_negative else 0.0
        return -z if y_negative else z
    if math.isinf(y):
        return -_PI_O_2 if y_negative else _PI_O_2
    z = atan(abs(y / x))  # y / x may round to 0 or inf: atan then gives 0 or pi/2
    if not x_negative:
        return -z if y_negative else z
    if y_negative:
        return (z - _PI_LO) - _PI
    return _PI - (z - _PI_LO)


_SCALE_UP = 2.0**600
_SCALE_DOWN = 2.0**-600


@njit(cache=True, error_model="numpy")
def hypot(x, y):
    """sqrt(x^2 + y^2) without overflow or underflow: the squares are summed at a scale, a
    power of two (exact), at which they cannot overflow or vanish; within 1 ulp."""
    ax, ay = abs(x), abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if ax != ax or ay != ay:
        return math.nan
    big = ax if ax > ay else ay
    if big > 1e150:
        ax, ay = ax * _SCALE_DOWN, ay * _SCALE_DOWN
        return math.sqrt(ax * ax + ay * ay) * _SCALE_UP
    if big < 1e-150:
        ax, ay = ax * _SCALE_UP, ay * _SCALE_UP
        return math.sqrt(ax * ax + ay * ay) * _SCALE_DOWN
    return math.sqrt(ax * ax + ay * ay)
