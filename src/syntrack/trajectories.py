"""Reference trajectories with exact derivatives, and the unicycle reference derived from them.

A reference is a planar position p(t) = (x(t), y(t)) written with `Jet` arithmetic, so its first
three derivatives are exact. From them `unicycle_reference` builds what the controller needs:
x_r, y_r, theta_r, v_r, omega_r, v_r', omega_r'.

Rule where the reference speed vanishes (|p'| <= 1e-12 m/s: the square's corners, a start at
rest), so that nothing is NaN or infinite:
  - theta_r is the direction of the lowest-order non-zero derivative (p'', else p'''), which is
    the direction the reference is about to move; if all vanish, the previous sample's heading
    is held (0 rad for the first sample). Where |p'| is tiny but not zero and p' . p'' < 0,
    the time is within rounding before a stop (p' = -p'' (t_stop - t)): the heading is then
    that of -p'', the direction of the motion still under way, and v_r' = -|p''|;
  - if p'' != 0: v_r' = |p''| (the right-sided limit of d|p'|/dt), omega_r =
    (p'' x p''') / (2 |p''|^2) (its limit), and omega_r' = 0 (its limit needs p'''');
  - if p' = p'' = 0: v_r' = omega_r = omega_r' = 0.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from syntrack import portable_math as pm
from syntrack.constraints import FINITE, POSITIVE, check_fields, ruled, ruled_each
from syntrack.errors import UserError
from syntrack.expressions import compile_formula
from syntrack.jet import Jet, absolute, as_jet, cos, sin

# Columns of the reference table that the simulator reads, shape (n_samples, N_REF).
REF_X, REF_Y, REF_THETA, REF_V, REF_OMEGA, REF_DV, REF_DOMEGA = range(7)
N_REF = 7
SPEED_EPS_M_S = 1e-12
CONSTANT = FINITE  # each value of an expression's [trajectory.constants]
SIZE_M = POSITIVE.within(1e-3, 1e6, "m")
RATE_RAD_S = POSITIVE.within(1e-6, 1e3, "rad/s")
SIGNED_RATE_RAD_S = FINITE.within(-1e3, 1e3, "rad/s")
POSITION_M = FINITE.within(-1e7, 1e7, "m")
ANGLE_RAD = FINITE.within(-1e3, 1e3, "rad")


@dataclass(frozen=True)
class UnicycleReference:
    """The unicycle reference sampled at times t_s; every array has shape (n,)."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    v_m_s: np.ndarray
    omega_rad_s: np.ndarray
    dv_m_s2: np.ndarray
    domega_rad_s2: np.ndarray

    def table(self) -> np.ndarray:
        """Shape (n, N_REF), columns REF_X .. REF_DOMEGA, C-contiguous."""
        return np.ascontiguousarray(
            np.stack(
                [self.x_m, self.y_m, self.theta_rad, self.v_m_s, self.omega_rad_s,
                 self.dv_m_s2, self.domega_rad_s2],
                axis=1,
            )
        )


def _as_array_jet(j, n: int) -> Jet:
    j = as_jet(j)
    return Jet(*(np.broadcast_to(np.asarray(d, dtype=float), (n,)).copy() for d in j.derivatives))


def unicycle_reference(t_s: np.ndarray, px: Jet, py: Jet,
                       theta_start_rad: float = 0.0) -> UnicycleReference:
    """Unicycle reference from position jets at times t_s (shape (n,)), with the v_r = 0 rule;
    `theta_start_rad` is held where no earlier sample defines the heading."""
    t_s = np.asarray(t_s, dtype=float)
    n = t_s.shape[0]
    px, py = _as_array_jet(px, n), _as_array_jet(py, n)
    x1, y1, x2, y2, x3, y3 = px.d1, py.d1, px.d2, py.d2, px.d3, py.d3
    with np.errstate(all="ignore"):
        v = pm.hypot(x1, y1)
        moving = v > SPEED_EPS_M_S
        acc = pm.hypot(x2, y2)
        accelerating = ~moving & (acc > SPEED_EPS_M_S)
        jerking = ~moving & ~accelerating & (pm.hypot(x3, y3) > 0.0)
        v2 = v * v
        cross12 = x1 * y2 - y1 * x2
        dot12 = x1 * x2 + y1 * y2
        # Within rounding before a stop, p' = -p'' (t_stop - t): still moving along -p''.
        stopping = np.where(dot12 < 0.0, -1.0, 1.0)
        theta = np.where(
            moving, pm.arctan2(y1, x1),
            np.where(accelerating, pm.arctan2(stopping * y2, stopping * x2),
                     pm.arctan2(y3, x3)),
        )
        omega = np.where(
            moving, cross12 / v2,
            np.where(accelerating, (x2 * y3 - y2 * x3) / (2.0 * acc * acc), 0.0),
        )
        dv = np.where(moving, dot12 / v, np.where(accelerating, stopping * acc, 0.0))
        domega = np.where(
            moving, (x1 * y3 - y1 * x3) / v2 - 2.0 * cross12 * dot12 / (v2 * v2), 0.0
        )
    defined = moving | accelerating | jerking
    if not defined.all():
        idx = np.where(defined, np.arange(n), -1)
        np.maximum.accumulate(idx, out=idx)
        theta = np.where(idx >= 0, theta[np.maximum(idx, 0)], theta_start_rad)
    ref = UnicycleReference(t_s, px.d0, py.d0, theta, v, omega, dv, domega)
    names = ("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s", "dv_m_s2", "domega_rad_s2")
    bad = ~np.isfinite(np.stack([getattr(ref, name) for name in names]))
    if bad.any():
        k = int(np.argmax(bad.any(axis=0)))  # the earliest sample with a non-finite value
        name = names[int(np.argmax(bad[:, k]))]
        raise UserError(
            f"trajectory: the reference's {name} is not finite at t = {t_s[k]:g} s "
            f"({float(getattr(ref, name)[k])!r}); the formula or its derivatives are undefined "
            "there"
        )
    return ref


class Reference(ABC):
    """A planar reference position p(t); subclasses define `position` with Jet arithmetic."""

    kind: str = "reference"

    @abstractmethod
    def position(self, t: Jet) -> tuple[Jet, Jet]:
        """(x(t), y(t)) [m] as jets of the time jet t."""

    def position_jets(self, t_s) -> tuple[Jet, Jet]:
        """Position jets at times t_s (array, shape (n,))."""
        t = Jet.variable(np.atleast_1d(np.asarray(t_s, dtype=float)))
        return self.position(t)

    def evaluate(self, t_s, theta_start_rad: float = 0.0) -> UnicycleReference:
        """The unicycle reference at times t_s [s], shape (n,); callable one sample at a time;
        `theta_start_rad`: the heading before t_s[0], held where the heading is undefined."""
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        with np.errstate(all="ignore"):  # non-finite values are reported, with their time
            jets = self.position_jets(t_s)
        return unicycle_reference(t_s, *jets, theta_start_rad=theta_start_rad)

    def __post_init__(self):
        check_fields(self, "trajectory")

    def to_dict(self) -> dict:
        """Scenario keys of this reference (for the resolved scenario file): its kind and its
        fields (a dataclass's)."""
        return {"kind": self.kind, **{f.name: getattr(self, f.name) for f in fields(self)
                                      if f.init}}


@dataclass(frozen=True)
class PaperCurve(Reference):
    """The paper's references: x and y are the amplitude a times polynomials in s = sin wt and
    c = cos wt (`curve`)."""

    amplitude_m: float = ruled(10.0, SIZE_M)
    frequency_rad_s: float = ruled(0.2, RATE_RAD_S)

    def position(self, t):
        s, c = sin(self.frequency_rad_s * t), cos(self.frequency_rad_s * t)
        return self.curve(self.amplitude_m, s, c)

    @abstractmethod
    def curve(self, a: float, s: Jet, c: Jet) -> tuple[Jet, Jet]:
        """(x, y) [m] from the amplitude a [m], s = sin wt and c = cos wt."""


@dataclass(frozen=True)
class Square(PaperCurve):
    """The paper's square, eq. (26): x = a |sin wt| sin wt, y = a |cos wt| cos wt.

    A square with corners (0, +-a), (+-a, 0); the reference stops at each corner (v_r = 0).
    """

    kind: str = field(default="square", init=False, repr=False)

    def curve(self, a, s, c):
        return a * absolute(s) * s, a * absolute(c) * c


@dataclass(frozen=True)
class FigureEight(PaperCurve):
    """The paper's figure-eight, eq. (27): x = a sin wt, y = a sin wt cos wt."""

    kind: str = field(default="figure-eight", init=False, repr=False)

    def curve(self, a, s, c):
        return a * s, a * s * c


@dataclass(frozen=True)
class Circle(Reference):
    """x = cx + r cos(w t + phi), y = cy + r sin(w t + phi): counter-clockwise for w > 0."""

    radius_m: float = ruled(5.0, SIZE_M)
    frequency_rad_s: float = ruled(0.2, SIGNED_RATE_RAD_S)
    center_x_m: float = ruled(0.0, POSITION_M)
    center_y_m: float = ruled(0.0, POSITION_M)
    phase_rad: float = ruled(0.0, ANGLE_RAD)
    kind: str = field(default="circle", init=False, repr=False)

    def position(self, t):
        angle = self.frequency_rad_s * t + self.phase_rad
        return self.center_x_m + self.radius_m * cos(angle), self.center_y_m + self.radius_m * sin(
            angle
        )


@dataclass(frozen=True)
class Line(Reference):
    """A straight line at constant speed: p = p0 + speed t (cos heading, sin heading)."""

    speed_m_s: float = ruled(1.0, FINITE.within(-1e3, 1e3, "m/s"))
    heading_rad: float = ruled(0.0, ANGLE_RAD)
    start_x_m: float = ruled(0.0, POSITION_M)
    start_y_m: float = ruled(0.0, POSITION_M)
    kind: str = field(default="line", init=False, repr=False)

    def position(self, t):
        s = self.speed_m_s * t
        return (self.start_x_m + float(pm.cos(self.heading_rad)) * s,
                self.start_y_m + float(pm.sin(self.heading_rad)) * s)


@dataclass(frozen=True)
class ExpressionReference(Reference):
    """A reference given as two formulas of t (see `syntrack.expressions` for the language)."""

    x: str
    y: str
    constants: Mapping[str, float] = ruled_each(CONSTANT)
    kind: str = field(default="expression", init=False, repr=False)

    def __post_init__(self):
        consts = {name: CONSTANT.check(f"trajectory.constants.{name}", value)
                  for name, value in dict(self.constants).items()}
        object.__setattr__(self, "constants", consts)
        object.__setattr__(self, "_fx", compile_formula(self.x, consts, "trajectory.x"))
        object.__setattr__(self, "_fy", compile_formula(self.y, consts, "trajectory.y"))

    def __hash__(self):
        return hash((self.x, self.y, tuple(sorted(self.constants.items()))))

    def position(self, t):
        return as_jet(self._fx(t)), as_jet(self._fy(t))

    def to_dict(self):
        return {"kind": self.kind, "x": self.x, "y": self.y, "constants": dict(self.constants)}


@dataclass(frozen=True)
class FunctionReference(Reference):
    """A reference given as a Python function `f(t) -> (x, y)`.

    `f` receives a time `Jet` and must compute with numpy ufuncs (`np.sin`, ...) or the
    functions of `syntrack.jet`; derivatives then come out exact. It is evaluated once per run
    on the whole time grid, never inside the compiled loop.
    """

    function: Callable[[Jet], tuple]
    kind: str = field(default="function", init=False, repr=False)

    def position(self, t):
        x, y = self.function(t)
        return as_jet(x), as_jet(y)

    def to_dict(self):
        raise NotImplementedError  # a Python function is no scenario key


WINDOW_STEPS = 32768  # samples per window of the reference table (1.8 MB): see reference_window


def windows(n_steps: int) -> list[tuple[int, int]]:
    """The windows (first, last) of k = 0 .. n_steps, inclusive, WINDOW_STEPS samples each (the
    last one shorter): they depend on n_steps alone, so a run is the same alone or in a batch."""
    return [(k, min(k + WINDOW_STEPS - 1, n_steps)) for k in range(0, n_steps + 1, WINDOW_STEPS)]


@functools.lru_cache(maxsize=8)  # at most 15 MB of windows
def _cached_window(reference: Reference, dt_s: float, first: int, last: int,
                   theta_start_rad: float) -> np.ndarray:
    return _window(reference, dt_s, first, last, theta_start_rad)


def _window(reference, dt_s, first, last, theta_start_rad) -> np.ndarray:
    table = reference.evaluate(np.arange(first, last + 1) * dt_s, theta_start_rad).table()
    table.flags.writeable = False
    return table


def reference_window(reference: Reference, dt_s: float, first: int, last: int,
                     theta_start_rad: float = 0.0) -> np.ndarray:
    """The reference at t_k = k dt_s, k = first .. last: shape (last - first + 1, N_REF),
    read-only. `theta_start_rad` is the heading before `first` (held where the reference's
    heading is undefined; see the module's rule).

    A long run evaluates its reference window by window, so memory does not grow with its
    duration. References are pure functions of time (evaluated elementwise), so a window is
    computed once per (reference, grid) and shared by every robot of a batch (memoised).
    """
    try:
        hash(reference)
    except TypeError:
        return _window(reference, dt_s, first, last, theta_start_rad)
    return _cached_window(reference, float(dt_s), int(first), int(last), float(theta_start_rad))


def reference_table(reference: Reference, dt_s: float, n_steps: int) -> np.ndarray:
    """The reference at t_k = k dt_s, k = 0 .. n_steps: shape (n_steps + 1, N_REF), read-only;
    the windows the simulator evaluates, joined."""
    parts, theta = [], 0.0
    for first, last in windows(n_steps):
        parts.append(reference_window(reference, dt_s, first, last, theta))
        theta = float(parts[-1][-1, REF_THETA])
    table = parts[0] if len(parts) == 1 else np.concatenate(parts)
    table.flags.writeable = False
    return table
