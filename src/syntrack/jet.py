"""Taylor-mode automatic differentiation to the third order: exact derivatives of references.

A `Jet` holds a value and its first three time derivatives, each a float or a numpy array (one
entry per time sample). Arithmetic and the elementary functions propagate them exactly (to
rounding) by the Leibniz rule and Faa di Bruno's formula, so any reference written with them,
as a formula or a Python function, has exact x', x'', x''' without symbolic algebra or finite
differences. numpy ufuncs (`np.sin(t)`, ...) dispatch here through `__array_ufunc__`.

The elementary functions' values come from `syntrack.portable_math` (the same bits on every
CPU), never from numpy's ufuncs; integer powers are products and the others
`portable_math.power`, never `np.power`: a reference's last bits must not depend on the machine
(see portable_math's docstring).

Non-smooth points: `abs` uses the sign of the first non-zero Taylor coefficient, so derivatives
at a kink are the right-sided ones (the direction the reference is about to move).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from syntrack import portable_math as pm

Number = float | np.ndarray


class Jet:
    """(value, d/dt, d2/dt2, d3/dt3) of a signal, each a float or an array of equal shape."""

    __slots__ = ("d0", "d1", "d2", "d3")
    __array_priority__ = 1000

    def __init__(self, d0: Number, d1: Number = 0.0, d2: Number = 0.0, d3: Number = 0.0):
        self.d0, self.d1, self.d2, self.d3 = d0, d1, d2, d3

    @staticmethod
    def variable(t: Number) -> Jet:
        """The independent variable t itself: t' = 1."""
        t = np.asarray(t, dtype=float)
        return Jet(t, np.ones_like(t), np.zeros_like(t), np.zeros_like(t))

    @property
    def derivatives(self) -> tuple[Number, Number, Number, Number]:
        return self.d0, self.d1, self.d2, self.d3

    def __repr__(self) -> str:
        return f"Jet({self.d0!r}, {self.d1!r}, {self.d2!r}, {self.d3!r})"

    # --- arithmetic -------------------------------------------------------------------------
    def __add__(self, other):
        o = as_jet(other)
        return Jet(self.d0 + o.d0, self.d1 + o.d1, self.d2 + o.d2, self.d3 + o.d3)

    __radd__ = __add__

    def __sub__(self, other):
        o = as_jet(other)
        return Jet(self.d0 - o.d0, self.d1 - o.d1, self.d2 - o.d2, self.d3 - o.d3)

    def __rsub__(self, other):
        return as_jet(other) - self

    def __neg__(self):
        return Jet(-self.d0, -self.d1, -self.d2, -self.d3)

    def __pos__(self):
        return self

    def __mul__(self, other):
        if not isinstance(other, Jet):
            c = np.float64(other) if np.isscalar(other) else np.asarray(other, dtype=float)
            return Jet(self.d0 * c, self.d1 * c, self.d2 * c, self.d3 * c)
        u, v = self, other
        return Jet(
            u.d0 * v.d0,
            u.d1 * v.d0 + u.d0 * v.d1,
            u.d2 * v.d0 + 2.0 * u.d1 * v.d1 + u.d0 * v.d2,
            u.d3 * v.d0 + 3.0 * (u.d2 * v.d1 + u.d1 * v.d2) + u.d0 * v.d3,
        )

    __rmul__ = __mul__

    def __truediv__(self, other):
        if not isinstance(other, Jet):
            return self * (1.0 / np.float64(other) if np.isscalar(other) else 1.0 / other)
        return self * reciprocal(other)

    def __rtruediv__(self, other):
        return as_jet(other) * reciprocal(self)

    def __pow__(self, exponent):
        if isinstance(exponent, Jet):
            return exp(exponent * log(self))
        return power(self, float(exponent))

    def __rpow__(self, base):
        return exp(self * pm.log(np.float64(base)))

    def __abs__(self):
        return absolute(self)

    # --- numpy interop ----------------------------------------------------------------------
    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            return NotImplemented
        fn = _UFUNCS.get(ufunc.__name__)
        if fn is None:
            return NotImplemented
        return fn(*inputs)


def as_jet(x) -> Jet:
    """Constants become jets with zero derivatives."""
    if isinstance(x, Jet):
        return x
    x = np.float64(x) if np.isscalar(x) else np.asarray(x, dtype=float)
    zero = np.zeros_like(x)
    return Jet(x, zero, zero, zero)


def compose(u: Jet, f0, f1, f2, f3) -> Jet:
    """f(u) from f and its first three derivatives at u's value (Faa di Bruno, third order)."""
    return Jet(
        f0,
        f1 * u.d1,
        f2 * (u.d1 * u.d1) + f1 * u.d2,
        f3 * (u.d1 * u.d1 * u.d1) + 3.0 * f2 * u.d1 * u.d2 + f1 * u.d3,
    )


def sin(u) -> Jet:
    u = as_jet(u)
    s, c = pm.sin(u.d0), pm.cos(u.d0)
    return compose(u, s, c, -s, -c)


def cos(u) -> Jet:
    u = as_jet(u)
    s, c = pm.sin(u.d0), pm.cos(u.d0)
    return compose(u, c, -s, -c, s)


def tan(u) -> Jet:
    u = as_jet(u)
    t = pm.tan(u.d0)
    sec2 = 1.0 + t * t
    return compose(u, t, sec2, 2.0 * t * sec2, 2.0 * sec2 * (sec2 + 2.0 * t * t))


def exp(u) -> Jet:
    u = as_jet(u)
    e = pm.exp(u.d0)
    return compose(u, e, e, e, e)


def log(u) -> Jet:
    u = as_jet(u)
    inv = 1.0 / u.d0
    return compose(u, pm.log(u.d0), inv, -inv * inv, 2.0 * inv * inv * inv)


def sqrt(u) -> Jet:
    u = as_jet(u)
    s = np.sqrt(u.d0)
    inv = 1.0 / u.d0
    return compose(u, s, 0.5 / s, -0.25 / s * inv, 0.375 / s * inv * inv)


def sinh(u) -> Jet:
    u = as_jet(u)
    s, c = pm.sinh(u.d0), pm.cosh(u.d0)
    return compose(u, s, c, s, c)


def cosh(u) -> Jet:
    u = as_jet(u)
    s, c = pm.sinh(u.d0), pm.cosh(u.d0)
    return compose(u, c, s, c, s)


def tanh(u) -> Jet:
    u = as_jet(u)
    th = pm.tanh(u.d0)
    g = 1.0 - th * th
    return compose(u, th, g, -2.0 * th * g, g * (6.0 * th * th - 2.0))


def arctan(u) -> Jet:
    u = as_jet(u)
    x = u.d0
    q = 1.0 / (1.0 + x * x)
    return compose(u, pm.arctan(x), q, -2.0 * x * q * q, (6.0 * x * x - 2.0) * q * q * q)


def arcsin(u) -> Jet:
    u = as_jet(u)
    x = u.d0
    g = 1.0 / np.sqrt(1.0 - x * x)  # (1 - x^2)^(-1/2)
    g3 = g * g * g
    return compose(u, pm.arcsin(x), g, x * g3, (1.0 + 2.0 * x * x) * g3 * g * g)


def arccos(u) -> Jet:
    u = as_jet(u)
    a = arcsin(u)
    return Jet(pm.arccos(u.d0), -a.d1, -a.d2, -a.d3)


def reciprocal(u) -> Jet:
    u = as_jet(u)
    inv = 1.0 / u.d0
    inv2 = inv * inv
    return compose(u, inv, -inv2, 2.0 * inv2 * inv, -6.0 * inv2 * inv2)


def power(u, c: float) -> Jet:
    """u**c for a constant c; exact repeated products for small non-negative integers."""
    u = as_jet(u)
    if c == int(c) and 0 <= c <= 16:
        result = as_jet(np.ones_like(u.d0) if isinstance(u.d0, np.ndarray) else 1.0)
        for _ in range(int(c)):
            result = result * u
        return result
    if c == int(c) and -16 <= c < 0:
        return reciprocal(power(u, -c))
    x = u.d0
    return compose(
        u,
        pm.power(x, c),
        c * pm.power(x, c - 1.0),
        c * (c - 1.0) * pm.power(x, c - 2.0),
        c * (c - 1.0) * (c - 2.0) * pm.power(x, c - 3.0),
    )


def absolute(u) -> Jet:
    """|u| with right-sided derivatives at u = 0 (sign of the first non-zero coefficient)."""
    u = as_jet(u)
    s = np.sign(u.d0)
    for higher in (u.d1, u.d2, u.d3):
        s = np.where(s == 0, np.sign(higher), s)
    if np.ndim(s) == 0:
        s = float(s)
    return Jet(u.d0 * s, u.d1 * s, u.d2 * s, u.d3 * s)


ELEMENTARY = (sin, cos, tan, exp, log, sqrt, sinh, cosh, tanh, arctan, arcsin, arccos, absolute)
"""The elementary functions, each named as the numpy ufunc it stands for."""

_LANGUAGE_NAMES = {"arctan": "atan", "arcsin": "asin", "arccos": "acos", "absolute": "abs"}

FUNCTIONS: dict[str, Callable[[Jet], Jet]] = {_LANGUAGE_NAMES.get(f.__name__, f.__name__): f
                                             for f in ELEMENTARY}
"""Elementary functions of the expression language, by name: numpy's, but atan, asin, acos and
abs."""

_UFUNCS: dict[str, Callable] = {
    "add": lambda a, b: as_jet(a) + b,
    "subtract": lambda a, b: as_jet(a) - b,
    "multiply": lambda a, b: as_jet(a) * b,
    "true_divide": lambda a, b: as_jet(a) / b,
    "divide": lambda a, b: as_jet(a) / b,
    "power": lambda a, b: as_jet(a) ** b,
    "negative": lambda a: -as_jet(a),
    "positive": lambda a: as_jet(a),
    **{f.__name__: f for f in ELEMENTARY},
    "square": lambda a: power(a, 2.0),
    "reciprocal": reciprocal,
}
