"""sin, cos and hypot without library calls, so that a loop over robots vectorises (SIMD lanes).

numba's own math.sin is a call into libm per value, which the loop vectoriser can only
scalarise; these kernels are straight-line arithmetic (one range reduction, two polynomials,
selects), so LLVM packs them into ymm/zmm registers.

`sincos_poly(x)`: Cody-Waite reduction by pi/2 in three parts (fdlibm's __rem_pio2 medium
case, with its second iteration always taken, branch-free) and fdlibm's minimax kernels
__kernel_sin/__kernel_cos on [-pi/4, pi/4] with the reduction's tail. Maximum error, measured
against mpmath (tests/test_poly_trig.py): 1 ulp for |x| <= 2**20 pi/2 (about 1.6e6 rad),
the domain of the three-part reduction; beyond it the error grows like |x| 2**-53 (absolute),
the rounding of x itself. sin(+-0) = +-0, nan and +-inf give nan.
`hypot_poly(dx, dy)`: sqrt(dx^2 + dy^2), within 1 ulp of math.hypot for |dx|, |dy| < 1e150
(no overflow guard: the loop's positions are bounded by its divergence checks).

`sincos(x, poly)` and `hypot(dx, dy, poly)` pick libm (poly False: bit-identical to
math.sin, math.cos, math.hypot) or these kernels; they are inlined into their callers by LLVM
(forceinline=True: its always-inline pass, cheaper to compile than numba's inline="always",
which copies and types the body again at each call site), where poly is a constant, so the
unused branch is left out of the machine code.
"""

from __future__ import annotations

import math

from numba import njit

_TO_INT = 1.5 / 2.220446049250313e-16  # adding and subtracting it rounds to an integer
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00  # first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11  # next 33 bits
_PIO2_2T = 2.02226624879595063154e-21  # pi/2 - (_PIO2_1 + _PIO2_2)
_S1 = -1.66666666666666324348e-01  # fdlibm __kernel_sin
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02  # fdlibm __kernel_cos
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
POLY_EXACT_RANGE_RAD = 2.0**20 * math.pi / 2  # where the reduction is exact to 1 ulp


@njit(cache=True, error_model="numpy", forceinline=True)
def sincos_poly(x):
    """(sin x, cos x) by polynomials, no library call (see the module's error bounds)."""
    fn = (x * _INV_PIO2 + _TO_INT) - _TO_INT
    r = x - fn * _PIO2_1
    w = fn * _PIO2_2
    r2 = r - w
    w = fn * _PIO2_2T - ((r - r2) - w)
    y0 = r2 - w
    y1 = (r2 - y0) - w
    z = y0 * y0
    zz = z * z
    # __kernel_sin(y0, y1)
    rs = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    vs = z * y0
    s = y0 - ((z * (0.5 * y1 - vs * rs) - y1) - vs * _S1)
    # __kernel_cos(y0, y1)
    rc = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    wc = 1.0 - hz
    c = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1))
    # quadrant q = fn mod 4: sin x = s, c, -s, -c and cos x = c, -s, -c, s; by selects and
    # signs, not branches (a switch would keep the loop from vectorising)
    q = int(fn) if fn == fn else 0  # nan: any quadrant (the kernels give nan)
    odd = (q & 1) != 0
    sin_sign = 1.0 - float(q & 2)
    cos_sign = 1.0 - float((q + 1) & 2)
    return sin_sign * (c if odd else s), cos_sign * (s if odd else c)


@njit(cache=True, error_model="numpy", forceinline=True)
def hypot_poly(dx, dy):
    """sqrt(dx^2 + dy^2): math.hypot's value to within 1 ulp, with no library call."""
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True, error_model="numpy", forceinline=True)
def sincos(x, poly):
    """(sin x, cos x): libm's (poly False) or sincos_poly's (poly True)."""
    if poly:
        return sincos_poly(x)
    return math.sin(x), math.cos(x)


@njit(cache=True, error_model="numpy", forceinline=True)
def hypot(dx, dy, poly):
    """math.hypot (poly False) or hypot_poly (poly True)."""
    if poly:
        return hypot_poly(dx, dy)
    return math.hypot(dx, dy)
