"""The geometry of a waypoint path: checks, the smooth curve and the stop-and-turn polyline.

`corners = "smooth"`: a quintic B-spline (C^4: curvature and its derivative continuous) whose
control polygon is the waypoint polyline densified along each leg. Where five consecutive
control points are collinear the curve is exactly the leg; at a corner it cuts inside, within
`corner_tolerance_m` of the waypoint (checked after the build; the legs next to a waypoint
that is still too far are densified again). The curve's parameter u is the control-point
index (uniform knots), not the arc length: the time law (timing.py) works in u.

`corners = "stop"`: the legs themselves, each traversed from rest to rest, with a turn on the
spot at each waypoint; its progress coordinate is the arc length along the legs plus
`half_track_m` times the angle turned at the corners (timing.stop_profile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from syntrack.errors import UserError

DEGREE = 5
MIN_LEG_M = 1e-6  # consecutive waypoints closer than this are "identical"
MAX_SMOOTH_TURN_RAD = 0.75 * math.pi  # a smooth corner turns by at most 135 degrees
# the quintic uniform B-spline through control points W - 2h e1, W - h e1, W, W + h e2,
# W + 2h e2 passes at (28/120) h |e2 - e1| from W (weights 1, 26, 66, 26, 1 over 120)
CORNER_CUT_PER_SPACING = 28.0 / 120.0
REFINE_ROUNDS = 12
SAMPLES_PER_SPAN = 24  # samples of the curve per knot span, for the tolerance check


def check_waypoints(points_m: np.ndarray, loop: bool) -> np.ndarray:
    """The waypoints (shape (n, 2)) checked: finite, enough of them, no two identical in a
    row; a loop's closing point (equal to the first) is dropped. Raises a one-line UserError."""
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise UserError(f"trajectory.waypoints_m: expected a list of [x, y] pairs, got shape "
                        f"{p.shape}")
    if not np.isfinite(p).all():
        row = int(np.argmax(~np.isfinite(p).all(axis=1)))
        raise UserError(f"trajectory: waypoint {row + 1} is not finite ({p[row].tolist()})")
    if loop and len(p) > 1 and np.hypot(*(p[-1] - p[0])) < MIN_LEG_M:
        p = p[:-1]
    need = 3 if loop else 2
    if len(p) < need:
        raise UserError(f"trajectory: a {'loop' if loop else 'path'} needs at least {need} "
                        f"distinct waypoints, got {len(p)}")
    legs = np.hypot(*np.diff(np.vstack([p, p[:1]]) if loop else p, axis=0).T)
    if (legs < MIN_LEG_M).any():
        i = int(np.argmax(legs < MIN_LEG_M))
        raise UserError(f"trajectory: waypoints {i + 1} and {(i + 1) % len(p) + 1} are the same "
                        f"point ({p[i, 0]:g}, {p[i, 1]:g}); remove one")
    return p


def turning_angles(points_m: np.ndarray, loop: bool) -> np.ndarray:
    """The heading change [rad] at each waypoint (shape (n,), 0 at an open path's ends),
    signed counter-clockwise."""
    p = points_m
    nxt = np.roll(p, -1, axis=0) - p  # leg i: p[i] -> p[i + 1]
    heading = np.arctan2(nxt[:, 1], nxt[:, 0])
    turn = np.angle(np.exp(1j * (heading - np.roll(heading, 1))))
    if not loop:
        turn[0] = turn[-1] = 0.0
    return turn


@dataclass(frozen=True)
class SmoothCurve:
    """The quintic B-spline of a smooth path: `spline` maps u in [0, u_end] to (x, y) [m]."""

    spline: BSpline
    u_end: float
    loop: bool
    waypoint_u: np.ndarray  # shape (n,): where the curve passes closest to each waypoint
    deviation_m: np.ndarray  # shape (n,): that distance

    def derivatives(self, u: np.ndarray) -> list[np.ndarray]:
        """[g, g', g'', g'''] at u (shape (m,)): each shape (m, 2), derivatives in u."""
        u = np.asarray(u, dtype=float)
        if self.loop:
            u = np.mod(u, self.u_end)
        else:
            u = np.clip(u, 0.0, self.u_end)
        return [self.spline(u, nu=order) for order in range(4)]


def _spline(control: np.ndarray, loop: bool) -> tuple[BSpline, float]:
    k = DEGREE
    m = len(control)
    if loop:
        knots = np.arange(-k, m + k + 1, dtype=float)
        coefficients = np.vstack([control, control[:k]])
        base = BSpline(knots, coefficients, k, extrapolate="periodic")
        # control point j's basis function is centred at knot j - k + (k + 1) / 2
        return _Shifted(base, 0.5 * (1 - k), m), float(m)
    inner = np.arange(1, m - k, dtype=float)
    knots = np.concatenate([np.zeros(k + 1), inner, np.full(k + 1, float(m - k))])
    return BSpline(knots, control, k), float(m - k)


class _Shifted:
    """A periodic B-spline evaluated on u in [0, period): knot u + the control points' offset
    (so that u = j is near control point j)."""

    def __init__(self, spline: BSpline, shift: float, period: int):
        self.spline, self.shift, self.period = spline, shift, period

    def __call__(self, u, nu=0):
        return self.spline(np.mod(np.asarray(u, dtype=float) + self.shift, self.period), nu=nu)


def _control_polygon(p: np.ndarray, loop: bool, spacing_m: np.ndarray) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Control points: each leg i divided into ceil(length / spacing_m[i]) equal parts (at
    least 3 on an open path's end legs, so that it starts and ends straight, and DEGREE + 1
    control points in all); and the index of each waypoint's control point."""
    n = len(p)
    ends = np.roll(p, -1, axis=0) if loop else p[1:]
    starts = p if loop else p[:-1]
    rows, index = [], []
    # a quintic needs DEGREE + 1 control points at least (a loop's wrap takes DEGREE of them)
    least = math.ceil((DEGREE + 1) / len(starts)) if loop else 1
    for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
        parts = max(least, math.ceil(np.hypot(*(b - a)) / spacing_m[i] - 1e-9))
        if not loop and i in (0, len(starts) - 1):
            parts = max(parts, DEGREE if len(starts) == 1 else 3)
        index.append(len(rows))
        rows.extend(a + (b - a) * (j / parts) for j in range(parts))
    if not loop:
        index.append(len(rows))
        rows.append(p[-1])
    return np.array(rows), np.array(index[:n])


def smooth_curve(p: np.ndarray, loop: bool, tolerance_m: float) -> SmoothCurve:
    """The smooth curve through the checked waypoints p (shape (n, 2)), within tolerance_m of
    each; refuses corners sharper than MAX_SMOOTH_TURN_RAD."""
    turn = turning_angles(p, loop)
    sharp = np.abs(turn) > MAX_SMOOTH_TURN_RAD
    if sharp.any():
        i = int(np.argmax(sharp))
        raise UserError(
            f"trajectory: the corner at waypoint {i + 1} ({p[i, 0]:g}, {p[i, 1]:g}) turns by "
            f"{math.degrees(abs(turn[i])):.0f} degrees, sharper than corners = \"smooth\" can "
            f"round within corner_tolerance_m (at most {math.degrees(MAX_SMOOTH_TURN_RAD):.0f}); "
            "use corners = \"stop\" or add waypoints that split the corner")
    n_legs = len(p) if loop else len(p) - 1
    # the spacing each corner allows: (28/120) h 2 sin(turn / 2) <= tolerance
    allowed = tolerance_m / (CORNER_CUT_PER_SPACING * 2.0 * np.maximum(
        np.abs(np.sin(0.5 * turn)), 1e-12))
    spacing = np.minimum(allowed[:n_legs], allowed[(np.arange(n_legs) + 1) % len(p)])
    for _ in range(REFINE_ROUNDS):
        control, index = _control_polygon(p, loop, spacing)
        spline, u_end = _spline(control, loop)
        u_near, deviation = _closest(spline, u_end, loop, index, p)
        far = deviation > tolerance_m
        if not far.any():
            return SmoothCurve(spline, u_end, loop, u_near, deviation)
        for i in np.flatnonzero(far):  # the legs on both sides of a waypoint still too far
            legs = [i % n_legs, (i - 1) % n_legs] if loop else [j for j in (i, i - 1)
                                                                 if 0 <= j < n_legs]
            spacing[legs] = np.minimum(spacing[legs], _leg_lengths(p, loop)[legs]) * 0.5
    i = int(np.argmax(deviation))
    raise UserError(f"trajectory: the smooth curve cannot pass within corner_tolerance_m = "
                    f"{tolerance_m:g} m of waypoint {i + 1} ({p[i, 0]:g}, {p[i, 1]:g}); "
                    "raise the tolerance or use corners = \"stop\"")


def _leg_lengths(p: np.ndarray, loop: bool) -> np.ndarray:
    ends = np.roll(p, -1, axis=0) if loop else p[1:]
    return np.hypot(*(ends - (p if loop else p[:-1])).T)


def _closest(spline, u_end: float, loop: bool, index: np.ndarray,
             p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each waypoint: the u near its control point where the curve is closest, and the
    distance [m] (the curve sampled SAMPLES_PER_SPAN times per knot span, 3 spans either
    side, then twice more, finer, around the closest sample)."""
    # control point j's basis function is centred at u = j (a loop, see _Shifted) or
    # u = j - (k - 1) / 2 (an open path's clamped knots): search around it
    centre = index + (0.0 if loop else -0.5 * (DEGREE - 1))
    half, rows, n = 3.0, np.arange(len(p)), 6 * SAMPLES_PER_SPAN + 1
    for _ in range(3):
        offsets = np.linspace(-half, half, n)
        u = centre[:, None] + offsets[None, :]
        u = np.mod(u, u_end) if loop else np.clip(u, 0.0, u_end)
        xy = spline(u.ravel()).reshape(*u.shape, 2)
        d = np.hypot(xy[..., 0] - p[:, None, 0], xy[..., 1] - p[:, None, 1])
        best = np.argmin(d, axis=1)
        centre, half = u[rows, best], 2.0 * half / (n - 1)
    return centre, d[rows, best]


@dataclass(frozen=True)
class Polyline:
    """The legs of a stop-and-turn path: starts (shape (n_legs, 2)), unit directions, lengths
    [m], and the turn [rad] at the end of each leg (0 at an open path's last)."""

    starts_m: np.ndarray
    directions: np.ndarray
    lengths_m: np.ndarray
    turns_rad: np.ndarray
    loop: bool


def polyline(p: np.ndarray, loop: bool) -> Polyline:
    ends = np.roll(p, -1, axis=0) if loop else p[1:]
    starts = p if loop else p[:-1]
    lengths = np.hypot(*(ends - starts).T)
    turn = turning_angles(p, loop)
    after = np.roll(turn, -1)[: len(starts)] if loop else np.append(turn[1:-1], 0.0)
    return Polyline(starts, (ends - starts) / lengths[:, None], lengths, after, loop)
