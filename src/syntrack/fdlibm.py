"""Scalar elementary functions from IEEE basic operations alone (fdlibm's algorithms).

Each kernel is straight arithmetic (+ - * /, sqrt, comparisons, copysign, and scaling by powers
of two, all exact or correctly rounded), compiled by numba without fast-math: LLVM then may
neither contract a*b + c into a fused multiply-add nor reorder a sum, so a kernel gives the same
bits on every IEEE-754 CPU, whatever its vector extensions. That is what numpy's ufuncs (SIMD
kernels chosen by CPU) and glibc's libm (an FMA or an SSE2 build chosen by CPU) do not give.

The algorithms and coefficients are fdlibm's (Sun Microsystems, 1993: "Developed at SunPro, a
Sun Microsystems, Inc. business. Permission to use, copy, modify, and distribute this software
is freely granted, provided that this notice is preserved."); their error is within 1 ulp
(atan2 and hypot: within 2 and 1.5, the rounding of y / x or of the squares on top), measured
against mpmath in tests/test_fdlibm.py. sin and cos are `poly_trig.sincos_poly`;
exp, log, pow and the hyperbolic functions are in `fdlibm_exp`.

tan reduces x by pi/2 with `fdlibm_rem_pio2.rem_pio2` (fdlibm's, Payne-Hanek for large |x|),
so it is within 1 ulp for every finite x.
"""

from __future__ import annotations

import math

from numba import njit

from syntrack.fdlibm_bits import clear_low_word, high_word, low_word
from syntrack.fdlibm_rem_pio2 import rem_pio2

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
    power of two (exact), at which they cannot overflow or vanish; within 1.5 ulp."""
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


_T = (3.33333333333334091986e-01, 1.33333333333201242699e-01, 5.39682539762260521377e-02,
      2.18694882948595424599e-02, 8.86323982359930005737e-03, 3.59207910759131235356e-03,
      1.45620945432529025516e-03, 5.88041240820264096874e-04, 2.46463134818469906812e-04,
      7.81794442939557092300e-05, 7.14072491382608190305e-05, -1.85586374855275456654e-05,
      2.59073051863633712884e-05)


@njit(cache=True, error_model="numpy")
def _minus_reciprocal(w, x, r):
    """-1 / w for w = x + r, to within an ulp (fdlibm: -1 / (x + r) alone may err by 2)."""
    z = clear_low_word(w)
    v = r - (z - x)  # z + v = x + r
    a = -1.0 / w
    t = clear_low_word(a)
    s = 1.0 + t * z
    return t + a * (s + t * v)


@njit(cache=True, error_model="numpy")
def _kernel_tan(x, y, odd):
    """tan(x + y) (odd False) or -1 / tan(x + y) (odd True) for |x + y| <= pi/4, y the tail
    of x (fdlibm k_tan.c, 2004, with FreeBSD's careful -1 / (x + y) for tiny x)."""
    hx = high_word(x)
    ix = hx & 0x7FFFFFFF
    if ix < 0x3E300000:  # |x| < 2**-28
        if not odd:
            return x
        if x == 0.0 and y == 0.0:
            return 1.0 / abs(x)  # +inf: cot(+-0) at a pole reached from either side
        return _minus_reciprocal(x + y, x, y)
    big = ix >= 0x3FE59428  # |x| >= 0.6744: tan(pi/4 - x') = (1 - tan x') / (1 + tan x')
    if big:
        if hx < 0:
            x, y = -x, -y
        x = (_PI_O_4 - x) + (_ATAN_LO[1] - y)  # _ATAN_LO[1] = pi/4 - _PI_O_4
        y = 0.0
    z = x * x
    w = z * z
    r = _T[1] + w * (_T[3] + w * (_T[5] + w * (_T[7] + w * (_T[9] + w * _T[11]))))
    v = z * (_T[2] + w * (_T[4] + w * (_T[6] + w * (_T[8] + w * (_T[10] + w * _T[12])))))
    s = z * x
    r = y + z * (s * (r + v) + y)
    r += _T[0] * s
    w = x + r
    if big:
        v = -1.0 if odd else 1.0
        sign = -1.0 if hx < 0 else 1.0
        return sign * (v - 2.0 * (x - (w * w / (w + v) - r)))
    if not odd:
        return w
    return _minus_reciprocal(w, x, r)


@njit(cache=True, error_model="numpy")
def tan(x):
    """tan x [x in rad] (fdlibm s_tan.c); +-0 gives +-0, +-inf and nan give nan."""
    if x != x or math.isinf(x):
        return x - x
    odd, y0, y1 = rem_pio2(x)
    return _kernel_tan(y0, y1, odd)


_PIO2_LO = _ATAN_LO[3]  # pi/2 - _PI_O_2
_PS0, _PS1 = 1.66666666666666657415e-01, -3.25565818622400915405e-01
_PS2, _PS3 = 2.01212532134862925881e-01, -4.00555345006794114027e-02
_PS4, _PS5 = 7.91534994289814532176e-04, 3.47933107596021167570e-05
_QS1, _QS2 = -2.40339491173441421878e+00, 2.02094576023350569471e+00
_QS3, _QS4 = -6.88283971605453293030e-01, 7.70381505559019352791e-02


@njit(cache=True, error_model="numpy")
def _asin_ratio(t):
    """R(t) of asin x = x + x t R(t), t = x^2 (fdlibm's rational fit, |x| <= 0.5)."""
    p = t * (_PS0 + t * (_PS1 + t * (_PS2 + t * (_PS3 + t * (_PS4 + t * _PS5)))))
    q = 1.0 + t * (_QS1 + t * (_QS2 + t * (_QS3 + t * _QS4)))
    return p / q


@njit(cache=True, error_model="numpy")
def asin(x):
    """arcsin x [rad] in [-pi/2, pi/2] (fdlibm e_asin.c); |x| > 1 gives nan, +-0 gives +-0."""
    hx = high_word(x)
    ix = hx & 0x7FFFFFFF
    if ix >= 0x3FF00000:  # |x| >= 1
        if ((ix - 0x3FF00000) | low_word(x)) == 0:
            return x * _PI_O_2 + x * _PIO2_LO
        return math.nan if x == x else x + x
    if ix < 0x3FE00000:  # |x| < 0.5
        if ix < 0x3E400000:  # |x| < 2**-27
            return x
        return x + x * _asin_ratio(x * x)
    t = (1.0 - abs(x)) * 0.5  # asin |x| = pi/2 - 2 asin sqrt((1 - |x|) / 2)
    w = _asin_ratio(t)
    s = math.sqrt(t)
    if ix >= 0x3FEF3333:  # |x| > 0.975
        t = _PI_O_2 - (2.0 * (s + s * w) - _PIO2_LO)
    else:
        f = clear_low_word(s)
        c = (t - f * f) / (s + f)  # f + c = sqrt(t) to twice the precision
        t = _PI_O_4 - ((2.0 * s * w - (_PIO2_LO - 2.0 * c)) - (_PI_O_4 - 2.0 * f))
    return t if hx > 0 else -t


@njit(cache=True, error_model="numpy")
def acos(x):
    """arccos x [rad] in [0, pi] (fdlibm e_acos.c); |x| > 1 gives nan."""
    hx = high_word(x)
    ix = hx & 0x7FFFFFFF
    if ix >= 0x3FF00000:  # |x| >= 1
        if ((ix - 0x3FF00000) | low_word(x)) == 0:
            return 0.0 if hx > 0 else _PI + 2.0 * _PIO2_LO
        return math.nan if x == x else x + x
    if ix < 0x3FE00000:  # |x| < 0.5
        if ix <= 0x3C600000:  # |x| < 2**-57
            return _PI_O_2 + _PIO2_LO
        return _PI_O_2 - (x - (_PIO2_LO - x * _asin_ratio(x * x)))
    if hx < 0:  # acos x = pi - 2 asin sqrt((1 + x) / 2)
        z = (1.0 + x) * 0.5
        s = math.sqrt(z)
        return _PI - 2.0 * (s + (_asin_ratio(z) * s - _PIO2_LO))
    z = (1.0 - x) * 0.5  # acos x = 2 asin sqrt((1 - x) / 2)
    s = math.sqrt(z)
    df = clear_low_word(s)
    c = (z - df * df) / (s + df)
    return 2.0 * (df + (_asin_ratio(z) * s + c))
