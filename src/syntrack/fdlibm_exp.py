"""exp, log, pow and the hyperbolic functions from IEEE basic operations alone (fdlibm's
algorithms and coefficients: e_exp.c, s_expm1.c, e_log.c, e_pow.c, e_sinh.c, e_cosh.c,
s_tanh.c; Sun Microsystems, 1993 and 2004: "Permission to use, copy, modify, and distribute
this software is freely granted, provided that this notice is preserved.").

Scalar float64 kernels, compiled by numba without fast-math, so the same bits on every CPU (see
`fdlibm`'s docstring for why). C99's special values: nan in gives nan (pow(1, nan) and
pow(nan, 0) give 1), a domain error (log of a negative, pow of a negative to a non-integer)
gives nan, log(+-0) = -inf, overflow gives +-inf, underflow gives +-0 or a subnormal; each
function keeps the sign of a zero it returns unchanged (sinh, tanh). Error: exp, log and pow
within 1 ulp; sinh and cosh within 2, tanh within 2.5 (expm1 or exp, within 1, rounded a few
times more); measured against mpmath in tests/test_fdlibm.py.
"""

from __future__ import annotations

import math

from numba import njit

from syntrack.fdlibm_bits import clear_low_word, from_words, high_word, low_word

_LN2_HI = 6.93147180369123816490e-01  # ln 2's top 32 bits: k * _LN2_HI is exact for |k| < 2**20
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
_EXP_OVERFLOW = 7.09782712893383973096e+02  # ln(largest double)
_EXP_UNDERFLOW = -7.45133219101941108420e+02  # ln(smallest subnormal / 2)
_TWO_M1000 = 2.0**-1000
_P1, _P2, _P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
_P4, _P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08


@njit(cache=True, error_model="numpy")
def exp(x):
    """e**x (fdlibm e_exp.c): x = k ln2 + r with |r| <= ln2 / 2, a rational in r, times 2**k."""
    hx = high_word(x)
    negative = hx < 0
    hx &= 0x7FFFFFFF
    if hx >= 0x40862E42:  # |x| >= 709.78, or inf or nan
        if x != x:
            return x + x
        if hx >= 0x7FF00000:
            return 0.0 if negative else x
        if x > _EXP_OVERFLOW:
            return math.inf
        if x < _EXP_UNDERFLOW:
            return 0.0
    if hx > 0x3FD62E42:  # |x| > ln2 / 2
        if hx < 0x3FF0A2B2:  # and |x| < 1.5 ln2: k = +-1
            k = -1 if negative else 1
        else:
            k = int(_INV_LN2 * x + (-0.5 if negative else 0.5))  # truncation, as C's (int)
        hi, lo = x - k * _LN2_HI, k * _LN2_LO
        r = hi - lo
    elif hx < 0x3E300000:  # |x| < 2**-28: e**x = 1 + x to rounding
        return 1.0 + x
    else:
        k, hi, lo, r = 0, 0.0, 0.0, x
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    if k == 0:
        return 1.0 - ((r * c) / (c - 2.0) - r)
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    if k >= -1021:  # 2**k y by adding k to y's exponent field
        return from_words(high_word(y) + (k << 20), low_word(y))
    return from_words(high_word(y) + ((k + 1000) << 20), low_word(y)) * _TWO_M1000


_Q1, _Q2, _Q3 = -3.33333333333331316428e-02, 1.58730158725481460165e-03, -7.93650757867487942473e-05
_Q4, _Q5 = 4.00821782732936239552e-06, -2.01099218183624371326e-07


@njit(cache=True, error_model="numpy")
def _expm1(x):
    """e**x - 1 without cancellation near 0 (fdlibm s_expm1.c), for sinh, cosh and tanh."""
    hx = high_word(x)
    negative = hx < 0
    hx &= 0x7FFFFFFF
    if hx >= 0x4043687A:  # |x| >= 56 ln2, or inf or nan
        if x != x:
            return x + x
        if hx >= 0x7FF00000:
            return -1.0 if negative else x
        if x > _EXP_OVERFLOW:
            return math.inf
        if negative:
            return -1.0
    if hx > 0x3FD62E42:  # |x| > ln2 / 2
        if hx < 0x3FF0A2B2:
            k = -1 if negative else 1
        else:
            k = int(_INV_LN2 * x + (-0.5 if negative else 0.5))
        hi, lo = x - k * _LN2_HI, k * _LN2_LO
        r = hi - lo
        c = (hi - r) - lo
    elif hx < 0x3C900000:  # |x| < 2**-54
        return x
    else:
        k, r, c = 0, x, 0.0
    hfx = 0.5 * r
    hxs = r * hfx
    r1 = 1.0 + hxs * (_Q1 + hxs * (_Q2 + hxs * (_Q3 + hxs * (_Q4 + hxs * _Q5))))
    t = 3.0 - r1 * hfx
    e = hxs * ((r1 - t) / (6.0 - r * t))
    if k == 0:
        return r - (r * e - hxs)
    e = (r * (e - c) - c) - hxs
    if k == -1:
        return 0.5 * (r - e) - 0.5
    if k == 1:
        if r < -0.25:
            return -2.0 * (e - (r + 0.5))
        return 1.0 + 2.0 * (r - e)
    if k <= -2 or k > 56:
        y = 1.0 - (e - r)
        return from_words(high_word(y) + (k << 20), low_word(y)) - 1.0
    if k < 20:
        t = from_words(0x3FF00000 - (0x200000 >> k), 0)  # 1 - 2**-k
        y = t - (e - r)
    else:
        t = from_words((0x3FF - k) << 20, 0)  # 2**-k
        y = (r - (e + t)) + 1.0
    return from_words(high_word(y) + (k << 20), low_word(y))


_LG1, _LG2, _LG3 = 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01
_LG4, _LG5, _LG6 = 2.222219843214978396e-01, 1.818357216161805012e-01, 1.531383769920937332e-01
_LG7, _TWO54 = 1.479819860511658591e-01, 2.0**54


@njit(cache=True, error_model="numpy")
def log(x):
    """ln x (fdlibm e_log.c): x = 2**k (1 + f) with sqrt(2)/2 < 1 + f < sqrt(2), then
    ln(1 + f) by a polynomial in s = f / (2 + f), plus k ln2."""
    hx = high_word(x)
    k = 0
    if hx < 0x00100000:  # x < 2**-1022: zero, negative or subnormal
        if x == 0.0:
            return -math.inf
        if hx < 0:
            return math.nan  # a negative number, -inf, or a nan with its sign bit set
        k = -54
        x *= _TWO54
        hx = high_word(x)
    if hx >= 0x7FF00000:
        return x + x
    k += (hx >> 20) - 1023
    hx &= 0x000FFFFF
    i = (hx + 0x95F64) & 0x100000  # the mantissa is above sqrt(2): take x / 2
    x = from_words(hx | (i ^ 0x3FF00000), low_word(x))
    k += i >> 20
    f = x - 1.0
    dk = float(k)
    if (0x000FFFFF & (2 + hx)) < 3:  # |f| < 2**-20
        if f == 0.0:
            return 0.0 if k == 0 else dk * _LN2_HI + dk * _LN2_LO
        r = f * f * (0.5 - 0.33333333333333333 * f)
        if k == 0:
            return f - r
        return dk * _LN2_HI - ((r - dk * _LN2_LO) - f)
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    r = t2 + t1
    if ((hx - 0x6147A) | (0x6B851 - hx)) > 0:  # f far from 0: the better-rounded form
        hfsq = 0.5 * f * f
        if k == 0:
            return f - (hfsq - s * (hfsq + r))
        return dk * _LN2_HI - ((hfsq - (s * (hfsq + r) + dk * _LN2_LO)) - f)
    if k == 0:
        return f - s * (f - r)
    return dk * _LN2_HI - ((s * (f - r) - dk * _LN2_LO) - f)


_L1, _L2, _L3 = 5.99999999999994648725e-01, 4.28571428578550184252e-01, 3.33333329818377432918e-01
_L4, _L5, _L6 = 2.72728123808534006489e-01, 2.30660745775561754067e-01, 2.06975017800338417784e-01
_DP_H, _DP_L = (0.0, 5.84962487220764160156e-01), (0.0, 1.35003920212974897128e-08)  # log2 1.5
_LN2_P, _LN2_P_H, _LN2_P_L = 6.931471805599453e-01, 6.931471824645996e-01, -1.904654299957768e-09
_OVT = 8.0085662595372944372e-17  # -(1024 - log2(largest double + ulp / 2))
# 2 / (3 ln2) and 1 / ln2: the value, its top 24 bits and the rest
_CP, _CP_H, _CP_L = 9.617966939259756e-01, 9.61796700954437255859e-01, -7.028461650952758e-09
_INV_LN2_H, _INV_LN2_L = 1.44269502162933349609e+00, 1.92596299112661746887e-08
_HW_M1075 = 0xC090CC00 - (1 << 32)  # the high word of -1075, signed


@njit(cache=True, error_model="numpy")
def _y_parity(hy, ly):
    """For y with words hy, ly: 0 if y is not an integer, 1 if an odd one, 2 if even."""
    iy = hy & 0x7FFFFFFF
    if iy >= 0x43400000:  # |y| >= 2**53
        return 2
    if iy < 0x3FF00000:
        return 0
    k = (iy >> 20) - 1023
    if k > 20:
        j = ly >> (52 - k)
        return 2 - (j & 1) if (j << (52 - k)) == ly else 0
    if ly != 0:
        return 0
    j = iy >> (20 - k)
    return 2 - (j & 1) if (j << (20 - k)) == iy else 0


@njit(cache=True, error_model="numpy")
def pow(x, y):
    """x**y (fdlibm e_pow.c): log2|x| in extra precision (two doubles), times y, then 2**that;
    integer powers of integers are exact where representable. C99's special values."""
    hx, lx, hy, ly = high_word(x), low_word(x), high_word(y), low_word(y)
    ix, iy = hx & 0x7FFFFFFF, hy & 0x7FFFFFFF
    if (iy | ly) == 0:
        return 1.0
    if x != x or y != y:
        return 1.0 if x == 1.0 else x + y
    yisint = _y_parity(hy, ly) if hx < 0 else 0
    if ly == 0:
        if iy == 0x7FF00000:  # y = +-inf
            if ((ix - 0x3FF00000) | lx) == 0:
                return 1.0
            if ix >= 0x3FF00000:
                return y if hy >= 0 else 0.0
            return -y if hy < 0 else 0.0
        if iy == 0x3FF00000:
            return 1.0 / x if hy < 0 else x
        if hy == 0x40000000:
            return x * x
        if hy == 0x3FE00000 and hx >= 0:
            return math.sqrt(x)
    ax = abs(x)
    if lx == 0 and (ix == 0x7FF00000 or ix == 0 or ix == 0x3FF00000):  # +-0, +-inf, +-1
        z = 1.0 / ax if hy < 0 else ax
        if hx < 0:
            if ix == 0x3FF00000 and yisint == 0:
                return math.nan
            if yisint == 1:
                return -z
        return z
    if hx < 0 and yisint == 0:
        return math.nan
    sign = -1.0 if hx < 0 and yisint == 1 else 1.0
    if iy > 0x41E00000:  # |y| > 2**31
        if iy > 0x43F00000:  # |y| > 2**64 (an even integer): over- or underflow
            if ix <= 0x3FEFFFFF:
                return math.inf if hy < 0 else 0.0
            if ix >= 0x3FF00000:
                return math.inf if hy > 0 else 0.0
        # the sign of (-x)**odd kept here too (FreeBSD's fix of fdlibm)
        if ix < 0x3FEFFFFF:
            return sign * math.inf if hy < 0 else sign * 0.0
        if ix > 0x3FF00000:
            return sign * math.inf if hy > 0 else sign * 0.0
        t = ax - 1.0  # |1 - x| <= 2**-20: log by its series
        w = (t * t) * (0.5 - t * (0.3333333333333333333333 - t * 0.25))
        u, v = _INV_LN2_H * t, t * _INV_LN2_L - w * _INV_LN2
        t1 = clear_low_word(u + v)
        t2 = v - (t1 - u)
    else:
        n = 0
        if ix < 0x00100000:  # subnormal x
            ax *= 2.0**53
            n -= 53
            ix = high_word(ax)
        n += (ix >> 20) - 1023
        j = ix & 0x000FFFFF
        ix = j | 0x3FF00000
        if j <= 0x3988E:  # |x| < sqrt(3/2)
            k = 0
        elif j < 0xBB67A:  # |x| < sqrt(3)
            k = 1
        else:
            k = 0
            n += 1
            ix -= 0x00100000
        ax = from_words(ix, low_word(ax))
        bp = 1.5 if k == 1 else 1.0
        u = ax - bp  # s = s_h + s_l = (x - 1) / (x + 1) or (x - 1.5) / (x + 1.5)
        v = 1.0 / (ax + bp)
        ss = u * v
        s_h = clear_low_word(ss)
        t_h = from_words(((ix >> 1) | 0x20000000) + 0x00080000 + (k << 18), 0)
        t_l = ax - (t_h - bp)
        s_l = v * ((u - s_h * t_h) - s_h * t_l)
        s2 = ss * ss
        r = s2 * s2 * (_L1 + s2 * (_L2 + s2 * (_L3 + s2 * (_L4 + s2 * (_L5 + s2 * _L6)))))
        r += s_l * (s_h + ss)
        s2 = s_h * s_h
        t_h = clear_low_word(3.0 + s2 + r)
        t_l = r - ((t_h - 3.0) - s2)
        u, v = s_h * t_h, s_l * t_h + t_l * ss
        p_h = clear_low_word(u + v)
        p_l = v - (p_h - u)
        z_h = _CP_H * p_h
        z_l = _CP_L * p_h + p_l * _CP + _DP_L[k]
        t = float(n)  # log2|x| = n + dp_h + z_h + z_l
        t1 = clear_low_word(((z_h + z_l) + _DP_H[k]) + t)
        t2 = z_l - (((t1 - t) - _DP_H[k]) - z_h)
    y1 = clear_low_word(y)  # (y1 + y2) (t1 + t2)
    p_l = (y - y1) * t1 + y * t2
    p_h = y1 * t1
    z = p_l + p_h
    j, i = high_word(z), low_word(z)
    if j >= 0x40900000:  # z >= 1024
        if ((j - 0x40900000) | i) != 0 or p_l + _OVT > z - p_h:
            return sign * math.inf
    elif (j & 0x7FFFFFFF) >= 0x4090CC00:  # z <= -1075
        if ((j - _HW_M1075) | i) != 0 or p_l <= z - p_h:
            return sign * 0.0
    i = j & 0x7FFFFFFF
    k = (i >> 20) - 1023
    n = 0
    if i > 0x3FE00000:  # |z| > 0.5: n = [z + 0.5]
        n = j + (0x00100000 >> (k + 1))
        k = ((n & 0x7FFFFFFF) >> 20) - 1023
        t = from_words(n & ~(0x000FFFFF >> k), 0)
        n = ((n & 0x000FFFFF) | 0x00100000) >> (20 - k)
        if j < 0:
            n = -n
        p_h -= t
    t = clear_low_word(p_l + p_h)  # 2**(p_h + p_l)
    u, v = t * _LN2_P_H, (p_l - (t - p_h)) * _LN2_P + t * _LN2_P_L
    z = u + v
    w = v - (z - u)
    t = z * z
    t1 = z - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    r = (z * t1) / (t1 - 2.0) - (w + z * w)
    z = 1.0 - (r - z)
    j = high_word(z) + (n << 20)
    if (j >> 20) <= 0:  # a subnormal result: one rounding
        return sign * math.ldexp(z, n)
    return sign * from_words(j, low_word(z))


@njit(cache=True, error_model="numpy")
def sinh(x):
    """(e**x - e**-x) / 2 (fdlibm e_sinh.c): by expm1 below 22, by exp above."""
    jx = high_word(x)
    ix = jx & 0x7FFFFFFF
    if ix >= 0x7FF00000:
        return x + x
    h = -0.5 if jx < 0 else 0.5
    ax = abs(x)
    if ix < 0x40360000:  # |x| < 22
        if ix < 0x3E300000:  # |x| < 2**-28
            return x
        t = _expm1(ax)
        if ix < 0x3FF00000:
            return h * (2.0 * t - t * t / (t + 1.0))
        return h * (t + t / (t + 1.0))
    if ix < 0x40862E42:  # |x| < ln(largest double)
        return h * exp(ax)
    if ix < 0x408633CE or (ix == 0x408633CE and low_word(x) <= 0x8FB9F87D):
        w = exp(0.5 * ax)  # e**|x| / 2 overflows no earlier than its value
        return (h * w) * w
    return x * 1.0e307  # +-inf


@njit(cache=True, error_model="numpy")
def cosh(x):
    """(e**x + e**-x) / 2 (fdlibm e_cosh.c)."""
    ix = high_word(x) & 0x7FFFFFFF
    if ix >= 0x7FF00000:
        return x * x
    ax = abs(x)
    if ix < 0x3FD62E43:  # |x| < ln2 / 2
        t = _expm1(ax)
        w = 1.0 + t
        return w if ix < 0x3C800000 else 1.0 + (t * t) / (w + w)
    if ix < 0x40360000:  # |x| < 22
        t = exp(ax)
        return 0.5 * t + 0.5 / t
    if ix < 0x40862E42:
        return 0.5 * exp(ax)
    if ix < 0x408633CE or (ix == 0x408633CE and low_word(x) <= 0x8FB9F87D):
        w = exp(0.5 * ax)
        return (0.5 * w) * w
    return math.inf


@njit(cache=True, error_model="numpy")
def tanh(x):
    """(e**x - e**-x) / (e**x + e**-x) (fdlibm s_tanh.c): by expm1 below 22, +-1 above."""
    jx = high_word(x)
    ix = jx & 0x7FFFFFFF
    if ix >= 0x7FF00000:
        return 1.0 / x + 1.0 if jx >= 0 else 1.0 / x - 1.0  # +-1, or nan
    if x == 0.0:
        return x
    if ix < 0x40360000:  # |x| < 22
        if ix < 0x3C800000:  # |x| < 2**-55
            return x * (1.0 + x)
        if ix >= 0x3FF00000:
            t = _expm1(2.0 * abs(x))
            z = 1.0 - 2.0 / (t + 2.0)
        else:
            t = _expm1(-2.0 * abs(x))
            z = -t / (t + 2.0)
    else:
        z = 1.0
    return z if jx >= 0 else -z
