"""Doubles as text in their shortest round-trip form, exactly as Python's `repr` writes them,
compiled: the digits by Ulf Adams' Ryu algorithm (PLDI 2018, "Ryu: fast float-to-string
conversion"), laid out as `repr` lays them out (fixed notation for decimal exponents -4 .. 15,
else d.ddde+XX; "inf", "-inf", "-0.0"). Both Ryu and `repr` (David Gay's dtoa, mode 0) give the
shortest digit string that reads back to the same double, the nearest one to it and ties to even,
so the bytes agree (tested against `repr` on random bit patterns and the edge cases).

Used by csv_text.py for timeseries.csv and (with integer and text columns, `table_rows`) for a
Monte Carlo study's runs.csv: about 20x faster than `repr` through Python objects.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Ryu's 128-bit tables: 5^i scaled to POW5_BITCOUNT bits, and 2^k / 5^q + 1 (its inverse),
# each as (low, high) uint64 words, computed exactly with Python integers.
POW5_INV_BITCOUNT = 125
POW5_BITCOUNT = 125
_M64 = (1 << 64) - 1


def _tables() -> tuple[np.ndarray, np.ndarray]:
    inv = np.zeros((342, 2), dtype=np.uint64)
    for q in range(342):
        pow5 = 5**q
        value = (1 << (pow5.bit_length() - 1 + POW5_INV_BITCOUNT)) // pow5 + 1
        inv[q] = (value & _M64, value >> 64)
    split = np.zeros((326, 2), dtype=np.uint64)
    for i in range(326):
        pow5 = 5**i
        shift = pow5.bit_length() - POW5_BITCOUNT
        value = pow5 >> shift if shift >= 0 else pow5 << -shift
        split[i] = (value & _M64, value >> 64)
    return inv, split


POW5_INV_SPLIT, POW5_SPLIT = _tables()

# uint64 constants: numba turns a mix of uint64 and int64 into float64, so none are mixed
_U0 = np.uint64(0)
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U4 = np.uint64(4)
_U5 = np.uint64(5)
_U10 = np.uint64(10)
_U32 = np.uint64(32)
_U50 = np.uint64(50)
_U52 = np.uint64(52)
_U63 = np.uint64(63)
_U64 = np.uint64(64)
_U100 = np.uint64(100)
_M32 = np.uint64(0xFFFFFFFF)
_MANTISSA = np.uint64((1 << 52) - 1)
_EXPONENT = np.uint64(0x7FF)
_HIDDEN = np.uint64(1 << 52)
DIGIT_PAIRS = np.frombuffer("".join(f"{i:02d}" for i in range(100)).encode(), dtype=np.uint8)
MAX_CHARS = 24  # the longest repr of a double: "-2.2250738585072014e-308"


@njit(cache=True, error_model="numpy")
def _mul_hi(a, b):
    """High 64 bits of the 128-bit product of two uint64."""
    a0, a1, b0, b1 = a & _M32, a >> _U32, b & _M32, b >> _U32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _U32) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _U32) + (p10 >> _U32) + (mid >> _U32)


@njit(cache=True, error_model="numpy")
def _mul_shift(m, lo, hi, j):
    """(m * (hi 2^64 + lo)) >> j for 64 < j < 128 (Ryu's mulShift64)."""
    carry_in = _mul_hi(m, lo)
    b2_lo = m * hi
    b2_hi = _mul_hi(m, hi)
    s_lo = b2_lo + carry_in
    s_hi = b2_hi + (_U1 if s_lo < carry_in else _U0)
    dist = np.uint64(j - 64)
    return (s_hi << (_U64 - dist)) | (s_lo >> dist)


@njit(cache=True, error_model="numpy")
def _pow5bits(e):
    """Bits of 5**e (1 for e = 0): ceil(log2(5**e))."""
    return ((e * 1217359) >> 19) + 1


@njit(cache=True, error_model="numpy")
def _pow5_factor(value):
    count = 0
    while value % _U5 == _U0:
        value //= _U5
        count += 1
    return count


@njit(cache=True, error_model="numpy", inline="always")
def _drop_digits(vr, vp, vm, base):
    """vr, vp and vm (uint64) divided by base (10 or 100: one or two digits dropped), and the
    digits dropped from vr (vr % base)."""
    return vr // base, vp // base, vm // base, vr % base


@njit(cache=True, error_model="numpy")
def shortest_digits(bits):
    """(digits, exponent, negative) of a finite double given by its bits (uint64): the
    shortest digits d that read back to it, value = d * 10**exponent (Ryu's d2d)."""
    negative = (bits >> _U63) != _U0
    ieee_mantissa = bits & _MANTISSA
    ieee_exponent = np.int64((bits >> _U52) & _EXPONENT)
    if ieee_exponent == 0:
        e2 = 1 - 1023 - 52 - 2
        m2 = ieee_mantissa
    else:
        e2 = ieee_exponent - 1023 - 52 - 2
        m2 = _HIDDEN | ieee_mantissa
    accept_bounds = (m2 & _U1) == _U0
    mv = _U4 * m2
    mm_shift = _U1 if (ieee_mantissa != _U0 or ieee_exponent <= 1) else _U0
    vm_trailing_zeros = False
    vr_trailing_zeros = False
    if e2 >= 0:
        q = ((e2 * 78913) >> 18) - (1 if e2 > 3 else 0)
        e10 = q
        k = POW5_INV_BITCOUNT + _pow5bits(q) - 1
        j = -e2 + q + k
        lo, hi = POW5_INV_SPLIT[q, 0], POW5_INV_SPLIT[q, 1]
        vr = _mul_shift(mv, lo, hi, j)
        vp = _mul_shift(mv + _U2, lo, hi, j)
        vm = _mul_shift(mv - _U1 - mm_shift, lo, hi, j)
        if q <= 21:
            if mv % _U5 == _U0:
                vr_trailing_zeros = _pow5_factor(mv) >= q
            elif accept_bounds:
                vm_trailing_zeros = _pow5_factor(mv - _U1 - mm_shift) >= q
            elif _pow5_factor(mv + _U2) >= q:
                vp -= _U1
    else:
        q = ((-e2 * 732923) >> 20) - (1 if -e2 > 1 else 0)
        e10 = q + e2
        i = -e2 - q
        k = _pow5bits(i) - POW5_BITCOUNT
        j = q - k
        lo, hi = POW5_SPLIT[i, 0], POW5_SPLIT[i, 1]
        vr = _mul_shift(mv, lo, hi, j)
        vp = _mul_shift(mv + _U2, lo, hi, j)
        vm = _mul_shift(mv - _U1 - mm_shift, lo, hi, j)
        if q <= 1:
            vr_trailing_zeros = True
            if accept_bounds:
                vm_trailing_zeros = mm_shift == _U1
            else:
                vp -= _U1
        elif q < 63:
            vr_trailing_zeros = (mv & ((_U1 << np.uint64(q)) - _U1)) == _U0
    removed = 0
    last_removed = _U0
    if vm_trailing_zeros or vr_trailing_zeros:
        while vp // _U10 > vm // _U10:
            vm_trailing_zeros &= vm % _U10 == _U0
            vr_trailing_zeros &= last_removed == _U0
            vr, vp, vm, last_removed = _drop_digits(vr, vp, vm, _U10)
            removed += 1
        if vm_trailing_zeros:
            while vm % _U10 == _U0:
                vr_trailing_zeros &= last_removed == _U0
                vr, vp, vm, last_removed = _drop_digits(vr, vp, vm, _U10)
                removed += 1
        if vr_trailing_zeros and last_removed == _U5 and vr % _U2 == _U0:
            last_removed = _U4  # an exact tie: round to even
        up = (vr == vm and (not accept_bounds or not vm_trailing_zeros)) or last_removed >= _U5
        output = vr + (_U1 if up else _U0)
    else:
        round_up = False
        if vp // _U100 > vm // _U100:
            vr, vp, vm, dropped = _drop_digits(vr, vp, vm, _U100)
            round_up = dropped >= _U50
            removed += 2
        while vp // _U10 > vm // _U10:
            vr, vp, vm, dropped = _drop_digits(vr, vp, vm, _U10)
            round_up = dropped >= _U5
            removed += 1
        output = vr + (_U1 if (vr == vm or round_up) else _U0)
    return output, e10 + removed, negative


@njit(cache=True, error_model="numpy")
def _put(out, at, text):
    for c in text:
        out[at] = ord(c)
        at += 1
    return at


@njit(cache=True, error_model="numpy")
def write_repr(value, bits, out, at, buf):
    """Write repr(value) of a non-NaN double (bits: the same as uint64) into the uint8 buffer
    out from index at (room for MAX_CHARS needed); buf: uint8 scratch of 17. Returns the index
    after it."""
    if np.isinf(value):
        return _put(out, at, "-inf" if value < 0 else "inf")
    if (bits << _U1) == _U0:  # +-0
        return _put(out, at, "-0.0" if bits != _U0 else "0.0")
    digits, exponent, negative = shortest_digits(bits)
    if negative:
        out[at] = 45  # '-'
        at += 1
    n = 0  # the digits into buf, most significant first, two at a time
    while digits >= _U10:
        pair = 2 * np.int64(digits % _U100)
        digits //= _U100
        buf[15 - n] = DIGIT_PAIRS[pair]
        buf[16 - n] = DIGIT_PAIRS[pair + 1]
        n += 2
    if digits > _U0:
        buf[16 - n] = 48 + np.uint8(digits)
        n += 1
    first = 17 - n
    point = exponent + n  # digits d1 d2 ... dn = 0.d1..dn * 10**point
    if -4 < point <= 16:  # fixed notation (repr: decimal exponent point-1 in -4 .. 15)
        if point <= 0:
            at = _put(out, at, "0.")
            for _ in range(-point):
                out[at] = 48
                at += 1
            for i in range(n):
                out[at] = buf[first + i]
                at += 1
        elif point >= n:
            for i in range(n):
                out[at] = buf[first + i]
                at += 1
            for _ in range(point - n):
                out[at] = 48
                at += 1
            at = _put(out, at, ".0")
        else:
            for i in range(n):
                if i == point:
                    out[at] = 46  # '.'
                    at += 1
                out[at] = buf[first + i]
                at += 1
        return at
    out[at] = buf[first]
    at += 1
    if n > 1:
        out[at] = 46
        at += 1
        for i in range(1, n):
            out[at] = buf[first + i]
            at += 1
    e = point - 1
    out[at] = 101  # 'e'
    out[at + 1] = 45 if e < 0 else 43  # '-' or '+'
    at += 2
    e = -e if e < 0 else e
    if e >= 100:
        out[at] = 48 + e // 100
        at += 1
    out[at] = 48 + (e // 10) % 10
    out[at + 1] = 48 + e % 10
    return at + 2


@njit(cache=True, error_model="numpy")
def write_int(value, out, at, buf):
    """Write str(value) of an int64 into the uint8 buffer out from index at (room for 20
    needed); buf: uint8 scratch of 20. Returns the index after it."""
    if value < 0:
        out[at] = 45  # '-'
        at += 1
    magnitude = np.uint64(-(value + 1)) + _U1 if value < 0 else np.uint64(value)  # int64 min
    n = 0
    while True:
        buf[19 - n] = 48 + np.uint8(magnitude % _U10)
        magnitude //= _U10
        n += 1
        if magnitude == _U0:
            break
    for i in range(20 - n, 20):
        out[at] = buf[i]
        at += 1
    return at


FLOAT, INT, TEXT = 0, 1, 2  # the kinds of a table_rows column
MAX_INT_CHARS = 20  # "-9223372036854775808"


@njit(cache=True, error_model="numpy")
def table_rows(kinds, slots, floats, float_bits, ints, texts, text_starts, start, stop,
               empty_quoted, out):
    """Rows start .. stop-1 of a table of typed columns as CSV lines into the uint8 buffer
    out (room for every field, a "," after each and "\n" a line): column c (of kinds,
    slots: (n_columns,) int64) is row slots[c] of floats (n_float, n_rows) float64, bits the
    same viewed as uint64 (FLOAT: repr, NaN an empty field), of ints (n_int, n_rows) int64
    (INT: decimal), or the code in that row of ints (TEXT: the bytes texts[text_starts[code]:
    text_starts[code + 1]], a CSV field as written). A line whose only field is empty is '""'
    when empty_quoted. Returns the number of bytes written."""
    at = 0
    buf = np.empty(20, dtype=np.uint8)
    for r in range(start, stop):
        for c in range(kinds.shape[0]):
            if c > 0:
                out[at] = 44  # ','
                at += 1
            field = at
            row = slots[c]
            if kinds[c] == FLOAT:
                value = floats[row, r]
                if not np.isnan(value):
                    at = write_repr(value, float_bits[row, r], out, at, buf)
            elif kinds[c] == INT:
                at = write_int(ints[row, r], out, at, buf)
            else:
                code = ints[row, r]
                for i in range(text_starts[code], text_starts[code + 1]):
                    out[at] = texts[i]
                    at += 1
            if empty_quoted and at == field:
                out[at] = 34
                out[at + 1] = 34
                at += 2
        out[at] = 10
        at += 1
    return at


@njit(cache=True, error_model="numpy")
def csv_rows(columns, bits, start, stop, empty_quoted, out):
    """Rows start .. stop-1 of columns (n_columns, n_rows) float64 (bits: the same viewed as
    uint64) as CSV lines into the uint8 buffer out (room for (stop - start) * n_columns *
    (MAX_CHARS + 1) + 2 bytes): table_rows with every column FLOAT."""
    n_columns = columns.shape[0]
    kinds = np.zeros(n_columns, dtype=np.int64)
    slots = np.arange(n_columns)
    none = np.zeros((0, 0), dtype=np.int64)
    return table_rows(kinds, slots, columns, bits, none, np.zeros(0, dtype=np.uint8),
                      np.zeros(1, dtype=np.int64), start, stop, empty_quoted, out)
