"""x reduced by pi/2, exactly enough for tan (fdlibm e_rem_pio2.c and k_rem_pio2.c; Sun
Microsystems, 1993: "Permission to use, copy, modify, and distribute this software is freely
granted, provided that this notice is preserved.").

`rem_pio2(x)` for finite x gives (odd, y0, y1): x = n pi/2 + y0 + y1 with |y0 + y1| <= pi/4
(about), y1 the tail of y0, odd whether n is. Up to |x| = 2**20 pi/2 (MEDIUM_RANGE_RAD) by n
times pi/2 in up to three 33-bit parts (Cody-Waite, as many parts as the cancellation needs);
beyond it by Payne-Hanek: the bits of 2/pi that matter at x's exponent, from a table, in
24-bit chunks of exact integer arithmetic in doubles. IEEE basic operations only, so the same
bits on every CPU (see `fdlibm`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from syntrack.fdlibm_bits import from_words, high_word, low_word

_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1, _PIO2_1T = 1.57079632673412561417e+00, 6.07710050650619224932e-11  # 33 bits, the rest
_PIO2_2, _PIO2_2T = 6.07710050630396597660e-11, 2.02226624879595063154e-21
_PIO2_3, _PIO2_3T = 2.02226624871116645580e-21, 8.47842766036889956997e-32
MEDIUM_RANGE_RAD = 2.0**20 * math.pi / 2
_TWO52, _TWO24, _TWO_M24 = 2.0**52, 2.0**24, 2.0**-24
# 2/pi in 24-bit chunks (chunk i is bits 24 i + 1 .. 24 i + 24 after the binary point)
_TWO_OVER_PI = np.array([
    0xA2F983, 0x6E4E44, 0x1529FC, 0x2757D1, 0xF534DD, 0xC0DB62, 0x95993C, 0x439041, 0xFE5163,
    0xABDEBB, 0xC561B7, 0x246E3A, 0x424DD2, 0xE00649, 0x2EEA09, 0xD1921C, 0xFE1DEB, 0x1CB129,
    0xA73EE8, 0x8235F5, 0x2EBB44, 0x84E99C, 0x7026B4, 0x5F7E41, 0x3991D6, 0x398353, 0x39F49C,
    0x845F8B, 0xBDF928, 0x3B1FF8, 0x97FFDE, 0x05980F, 0xEF2F11, 0x8B5A0A, 0x6D1F6D, 0x367ECF,
    0x27CB09, 0xB74F46, 0x3F669E, 0x5FEA2D, 0x7527BA, 0xC7EBE5, 0xF17B3D, 0x0739F7, 0x8A5292,
    0xEA6BFB, 0x5FB11F, 0x8D5D08, 0x560330, 0x46FC7B, 0x6BABF0, 0xCFBC20, 0x9AF436, 0x1DA9E3,
    0x91615E, 0xE61B08, 0x659985, 0x5F14A0, 0x68408D, 0xFFD880, 0x4D7327, 0x310606, 0x1556CA,
    0x73A8C9, 0x60E27B, 0xC08C6B], dtype=np.float64)
# pi/2 in 24-bit pieces
_PIO2_24 = np.array([1.57079625129699707031e+00, 7.54978941586159635335e-08,
                     5.39030252995776476554e-15, 3.28200341580791294123e-22,
                     1.27065575308067607349e-29, 1.22933308981111328932e-36,
                     2.73370053816464559624e-44, 2.16741683877804819444e-51])
_JK = 4  # fdlibm's init_jk for 64-bit precision, as its e_rem_pio2.c asks


@njit(cache=True, error_model="numpy", inline="always")
def _floor_nonnegative(v):
    """floor v for v >= 0, as a double (numba's math.floor converts to int64, which
    overflows past 2**63)."""
    if not v < _TWO52:  # already an integer
        return v
    r = (v + _TWO52) - _TWO52  # v rounded to an integer, exactly
    return r - 1.0 if r > v else r


@njit(cache=True, error_model="numpy")
def _products(xs, nx, f, q, first, last):
    """q[i] = sum_j xs[j] f[nx - 1 + i - j] for i in first..last: exact (24-bit chunks)."""
    for i in range(first, last + 1):
        fw = 0.0
        for j in range(nx):
            fw += xs[j] * f[nx - 1 + i - j]
        q[i] = fw


@njit(cache=True, error_model="numpy")
def _rem_pio2_large(x):
    """(odd, y0, y1) for |x| > MEDIUM_RANGE_RAD, finite (fdlibm __kernel_rem_pio2, prec 2)."""
    ix = high_word(x) & 0x7FFFFFFF
    e0 = (ix >> 20) - 1046  # |x| = z 2**e0 with z in [2**23, 2**24)
    z = from_words(ix - (e0 << 20), low_word(x))
    xs = np.zeros(3)
    for i in range(2):
        xs[i] = float(int(z))
        z = (z - xs[i]) * _TWO24
    xs[2] = z
    nx = 3
    while xs[nx - 1] == 0.0:
        nx -= 1
    jx = nx - 1
    jv = max(0, (e0 - 3) // 24)
    q0 = e0 - 24 * (jv + 1)
    f = np.zeros(24)
    q = np.zeros(24)
    iq = np.zeros(24, dtype=np.int64)
    for i in range(jx + _JK + 1):
        f[i] = 0.0 if jv - jx + i < 0 else _TWO_OVER_PI[jv - jx + i]
    _products(xs, nx, f, q, 0, _JK)
    jz = _JK
    while True:
        z = q[jz]  # distill q[] into 24-bit integers iq[], reversed
        for i in range(jz):
            fw = float(int(_TWO_M24 * z))
            iq[i] = int(z - _TWO24 * fw)
            z = q[jz - 1 - i] + fw
        z = math.ldexp(z, q0)
        z -= 8.0 * _floor_nonnegative(z * 0.125)  # n mod 8 is all that matters
        n = int(z)
        z -= float(n)
        ih = 0
        if q0 > 0:
            i = iq[jz - 1] >> (24 - q0)
            n += i
            iq[jz - 1] -= i << (24 - q0)
            ih = iq[jz - 1] >> (23 - q0)
        elif q0 == 0:
            ih = iq[jz - 1] >> 23
        elif z >= 0.5:
            ih = 2
        if ih > 0:  # the fraction is >= 1/2: take 1 - it, n + 1
            n += 1
            carry = 0
            for i in range(jz):
                j = iq[i]
                if carry == 0:
                    if j != 0:
                        carry = 1
                        iq[i] = 0x1000000 - j
                else:
                    iq[i] = 0xFFFFFF - j
            if q0 == 1:
                iq[jz - 1] &= 0x7FFFFF
            elif q0 == 2:
                iq[jz - 1] &= 0x3FFFFF
            if ih == 2:
                z = 1.0 - z
                if carry != 0:
                    z -= math.ldexp(1.0, q0)
        if z == 0.0:
            j = 0
            for i in range(_JK, jz):
                j |= iq[i]
            if j == 0:  # all cancelled: more chunks of 2/pi
                k = 1
                while iq[_JK - k] == 0:
                    k += 1
                for i in range(jz + 1, jz + k + 1):
                    f[jx + i] = _TWO_OVER_PI[jv + i]
                _products(xs, nx, f, q, jz + 1, jz + k)
                jz += k
                continue
        break
    if z == 0.0:  # chop off zero chunks
        jz -= 1
        q0 -= 24
        while iq[jz] == 0:
            jz -= 1
            q0 -= 24
    else:
        z = math.ldexp(z, -q0)
        if z >= _TWO24:
            fw = float(int(_TWO_M24 * z))
            iq[jz] = int(z - _TWO24 * fw)
            jz += 1
            q0 += 24
            iq[jz] = int(fw)
        else:
            iq[jz] = int(z)
    fw = math.ldexp(1.0, q0)
    for i in range(jz, -1, -1):
        q[i] = fw * float(iq[i])
        fw *= _TWO_M24
    fq = np.zeros(24)
    for i in range(jz, -1, -1):  # times pi/2
        fw = 0.0
        for k in range(min(_JK, jz - i) + 1):
            fw += _PIO2_24[k] * q[i + k]
        fq[jz - i] = fw
    fv = 0.0
    for i in range(jz, -1, -1):
        fv += fq[i]
    y0 = fv if ih == 0 else -fv
    fv = fq[0] - fv
    for i in range(1, jz + 1):
        fv += fq[i]
    y1 = fv if ih == 0 else -fv
    return (n & 1) == 1, y0, y1


@njit(cache=True, error_model="numpy")
def rem_pio2(x):
    """(odd, y0, y1) with x = n pi/2 + y0 + y1, |y0 + y1| <= pi/4, odd = n is odd; x finite
    (fdlibm e_rem_pio2.c)."""
    hx = high_word(x)
    ix = hx & 0x7FFFFFFF
    if ix <= 0x3FE921FB:  # |x| <= pi/4
        return False, x, 0.0
    sign = -1.0 if hx < 0 else 1.0
    if ix < 0x4002D97C:  # |x| < 3 pi/4: n = +-1
        z = x - sign * _PIO2_1
        if ix != 0x3FF921FB:  # 33 + 53 bits of pi/2 are enough
            y0 = z - sign * _PIO2_1T
            return True, y0, (z - y0) - sign * _PIO2_1T
        z -= sign * _PIO2_2  # near pi/2: 33 + 33 + 53 bits
        y0 = z - sign * _PIO2_2T
        return True, y0, (z - y0) - sign * _PIO2_2T
    if ix > 0x413921FB:  # |x| > 2**20 pi/2
        odd, y0, y1 = _rem_pio2_large(x)
        return odd, sign * y0, sign * y1
    t = abs(x)
    fn = _floor_nonnegative(t * _INV_PIO2 + 0.5)  # fdlibm's (int)(t * invpio2 + half)
    r = t - fn * _PIO2_1
    w = fn * _PIO2_1T
    y0 = r - w
    j = ix >> 20
    if j - ((high_word(y0) >> 20) & 0x7FF) > 16:  # cancellation: a second part of pi/2
        t = r
        w = fn * _PIO2_2
        r = t - w
        w = fn * _PIO2_2T - ((t - r) - w)
        y0 = r - w
        if j - ((high_word(y0) >> 20) & 0x7FF) > 49:  # and a third
            t = r
            w = fn * _PIO2_3
            r = t - w
            w = fn * _PIO2_3T - ((t - r) - w)
            y0 = r - w
    y1 = (r - y0) - w
    odd = fn - 2.0 * _floor_nonnegative(0.5 * fn) != 0.0
    return odd, sign * y0, sign * y1
