"""A path planned once: its geometry, its time law, and the unicycle reference it gives.

`plan_path` builds the geometry (geometry.py), the raw profile (toppra for a smooth path,
rest-to-rest trapezoids for a stop-and-turn one), the smoothed time law (timing.py), and the
uniform slow-down that makes the smoothed law respect every limit (limits.py) on a grid of
CHECK_STEP_S over the first lap and one steady lap (an open path: all of it).

Evaluation is exact: a smooth path's position is g(sigma(t)) with g's derivatives in sigma
composed with sigma's time derivatives (Faa di Bruno, `jet.compose`), then
trajectories.unicycle_reference; a stop path's legs are p0 + e sigma(t) and its turns rotate
the heading by sigma(t) on the spot, so its table is written directly (a position alone
cannot say where the heading turns). Which piece moves is told by the raw time, not by
sigma: each piece's rest lasts window_s, so the window holds one piece's motion at a time
and hands over where a rest ends, while sigma (a difference of large integrals) rounds
across a piece's end microseconds early, the last of a turn then read as a leg's v and v'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from syntrack.errors import UserError
from syntrack.jet import Jet, compose
from syntrack.paths import geometry
from syntrack.paths.limits import PathLimits
from syntrack.paths.timing import RawProfile, TimeLaw, trapezoid
from syntrack.trajectories import UnicycleReference, unicycle_reference

CHECK_STEP_S = 1e-3
MAX_CHECK_SAMPLES = 400_000
RELIEF_PASSES = 3
TURN_ACCEL_SHARE = 0.8
SLOW_DOWN_SLACK = 1.0 + 1e-3  # 0.1 % slower (0.2 % less torque): covers the times between samples


@dataclass(frozen=True)
class StopPieces:
    """The pieces of a stop-and-turn lap in progress order: where each starts (shape (n,)),
    its kind (True: a leg, False: a turn), its start point (n, 2), its direction (n, 2; a
    leg), its heading at the start and the sign of its turn; once its profile is planned,
    the raw time [s] each piece starts within a lap (n,)."""

    start: np.ndarray
    is_leg: np.ndarray
    origin_m: np.ndarray
    direction: np.ndarray
    heading_rad: np.ndarray
    turn_sign: np.ndarray
    total: float
    start_s: np.ndarray | None = None


@dataclass(frozen=True)
class PathPlan:
    """A planned path: the limits it respects, its time law, and its geometry (a smooth curve
    or the pieces of a stop-and-turn path)."""

    limits: PathLimits
    law: TimeLaw
    curve: geometry.SmoothCurve | None
    pieces: StopPieces | None
    waypoints_m: np.ndarray

    def position(self, t: Jet) -> tuple[Jet, Jet]:
        """(x, y) [m] as jets of the time jet t (t.d1 = 1, higher zero: a time grid)."""
        s = Jet(*self.law.progress(t.d0))
        if self.curve is not None:
            g = self.curve.derivatives(s.d0)
            return tuple(compose(s, *(d[:, axis] for d in g)) for axis in (0, 1))
        j, local = self._piece(t.d0, s.d0)
        p, along = self.pieces, Jet(local, s.d1, s.d2, s.d3)
        return tuple(along * np.where(p.is_leg[j], p.direction[j, axis], 0.0)
                     + p.origin_m[j, axis] for axis in (0, 1))

    def slow_down(self) -> float:
        """The time scale that makes this plan's law respect every limit on check_times."""
        ref = self.evaluate(check_times(self.law))
        alpha = self.limits.slow_down(ref.v_m_s, ref.omega_rad_s, ref.dv_m_s2,
                                      ref.domega_rad_s2)
        return self.law.time_scale * alpha * SLOW_DOWN_SLACK

    def _piece(self, t_s: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The piece moving at final times t_s (shape (n,)), by raw time, and sigma (n,)
        from its start."""
        p, law = self.pieces, self.law
        tau, laps = law.raw_time(t_s)
        if law.period_s:
            later = tau >= law.period_s  # the raw profile's second lap: the next lap
            tau = np.where(later, tau - law.period_s, tau)
            within = np.mod(sigma, p.total)
            # where sigma rounds across its lap's end or start: in the lap the raw time says
            within = within + (np.floor_divide(sigma, p.total) - laps - later) * p.total
        else:
            within = np.minimum(sigma, p.total)
        j = np.clip(np.searchsorted(p.start_s, tau, side="right") - 1, 0, len(p.start) - 1)
        return j, within - p.start[j]

    def evaluate(self, t_s: np.ndarray, theta_start_rad: float = 0.0) -> UnicycleReference:
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.curve is not None:
            return unicycle_reference(t_s, *self.position(Jet.variable(t_s)),
                                      theta_start_rad=theta_start_rad)
        s, ds, dds, _ = self.law.progress(t_s)
        j, local = self._piece(t_s, s)
        p = self.pieces
        leg = p.is_leg[j]
        x, y = (p.origin_m[j, axis] + np.where(leg, local * p.direction[j, axis], 0.0)
                for axis in (0, 1))
        theta = p.heading_rad[j] + np.where(leg, 0.0, p.turn_sign[j] * local)
        theta = np.mod(theta + math.pi, 2.0 * math.pi) - math.pi
        zero = np.zeros_like(t_s)
        return UnicycleReference(
            t_s, x, y, theta, np.where(leg, ds, zero), np.where(leg, zero, p.turn_sign[j] * ds),
            np.where(leg, dds, zero), np.where(leg, zero, p.turn_sign[j] * dds))


def stop_pieces(legs: geometry.Polyline) -> StopPieces:
    """The legs and the non-zero turns of a stop-and-turn path, one after the other."""
    starts, is_leg, origin, direction, heading, sign = [], [], [], [], [], []
    at, theta = 0.0, float(np.arctan2(legs.directions[0, 1], legs.directions[0, 0]))
    for i, length in enumerate(legs.lengths_m):
        starts.append(at), is_leg.append(True), origin.append(legs.starts_m[i])
        direction.append(legs.directions[i]), heading.append(theta), sign.append(0.0)
        at += float(length)
        turn = float(legs.turns_rad[i])
        if turn:
            starts.append(at), is_leg.append(False)
            origin.append(legs.starts_m[i] + legs.directions[i] * length)
            direction.append(np.zeros(2)), heading.append(theta), sign.append(math.copysign(
                1.0, turn))
            at += abs(turn)
            theta += turn
    return StopPieces(np.array(starts), np.array(is_leg), np.array(origin), np.array(direction),
                      np.array(heading), np.array(sign), at)


def _stop_profile(pieces: StopPieces, limits: PathLimits,
                  window_s: float) -> tuple[RawProfile, np.ndarray]:
    """A stop-and-turn lap's raw profile, a trapezoid and a rest of window_s a piece, and
    the raw time [s] each piece starts (shape (n,))."""
    r = limits.robot
    two_tau = 2.0 * limits.inertial_torque_bound_Nm  # the viscous part: plan_path's slow-down
    speed = limits.speed_bound_m_s
    accel = min(limits.max_accel_m_s2, two_tau / (r.wheel_radius_m * r.linear_inertia_kg))
    # a turn on the spot at rate w needs tau_v = -R m_c d w^2 as well (eq. 9): at the end of
    # its ramp, w and w' both peak; TURN_ACCEL_SHARE of the torque goes to w', the rest to w^2
    mcd = r.chassis_mass_kg * r.com_offset_m
    turn_rate = min(r.wheel_radius_m * limits.max_wheel_speed_rad_s / r.half_track_m,
                    math.sqrt(two_tau * (1.0 - TURN_ACCEL_SHARE) / (r.wheel_radius_m * mcd)))
    turn_accel = (TURN_ACCEL_SHARE * two_tau * r.half_track_m
                  / (r.wheel_radius_m * r.angular_inertia_kgm2))
    ends = np.append(pieces.start[1:], pieces.total)
    parts = []
    for is_leg, size in zip(pieces.is_leg, ends - pieces.start, strict=True):
        rate, acc = (speed, accel) if is_leg else (turn_rate, turn_accel)
        if not math.isfinite(rate):
            raise UserError("trajectory: a stop-and-turn path needs a speed bound on its legs "
                            "and its turns: set max_speed_m_s and the actuator's "
                            "max_wheel_speed_rad_s")
        if not math.isfinite(acc):
            acc = rate / window_s  # the smoothing alone bounds the acceleration
        parts.append(trapezoid(float(size), rate, acc, window_s))
    lap = RawProfile.join(parts)
    first_breakpoint = np.cumsum([0] + [len(part.accel) for part in parts[:-1]])
    return lap, lap.t_s[first_breakpoint]


def _smooth_law(curve: geometry.SmoothCurve, limits: PathLimits, window_s: float) -> TimeLaw:
    """The smoothed time-optimal law of a smooth path. Where the moving average of the
    time-optimal profile exceeds a bound (it mixes states within window_s: near a switch of
    the acceleration, at a speed minimum), the bounds there are tightened by the excess and
    the profile solved again, RELIEF_PASSES times at most; what is left is removed by the
    uniform slow-down in plan_path."""
    from scipy.ndimage import minimum_filter1d

    from syntrack.paths import topp

    u_grid = topp.grid(curve)
    relief = np.ones_like(u_grid)
    step = u_grid[1] - u_grid[0]
    n_lap = int(round(curve.u_end / step))
    for attempt in range(RELIEF_PASSES + 1):
        raw, period_start, period = topp.time_optimal(curve, limits, relief)
        law = TimeLaw(raw, window_s, 1.0, period_start, period,
                      curve.u_end if curve.loop else 0.0)
        if attempt == RELIEF_PASSES:
            return law
        plan = PathPlan(limits, law, curve, None, np.zeros((0, 2)))
        t = check_times(law)
        ref = plan.evaluate(t)
        excess = limits.excess(ref.v_m_s, ref.omega_rad_s, ref.dv_m_s2, ref.domega_rad_s2)
        if excess.max() <= 1.0:
            return law
        # each sample's excess, at the grid points its window mixes (a lap on from the first,
        # for a loop's steady laps: the second and third laps alike)
        sigma, rate = law.progress(t)[:2]
        index = np.minimum(np.rint(sigma / step).astype(int), len(u_grid) - 1)
        need = np.ones_like(u_grid)
        np.minimum.at(need, index, 1.0 / np.maximum(excess, 1.0))
        if curve.loop:
            steady = np.minimum(need[n_lap: 2 * n_lap], need[2 * n_lap: 3 * n_lap])
            need[n_lap: 2 * n_lap] = need[2 * n_lap: 3 * n_lap] = steady
        reach = int(np.ceil(float(rate.max()) * window_s / step)) + 1
        relief *= minimum_filter1d(need, 2 * reach + 1, mode="nearest")
    return law


def plan_path(points_m: np.ndarray, loop: bool, corners: str, tolerance_m: float,
              limits: PathLimits, window_s: float, min_duration_s: float = 0.0) -> PathPlan:
    """The planned path through checked waypoints (shape (n, 2)); `min_duration_s`: the
    least time for the path (a loop: its lap), from a file's t_s column (0: none)."""
    if corners == "smooth":
        if not math.isfinite(limits.speed_bound_m_s):
            raise UserError("trajectory: a path needs a speed bound: set max_speed_m_s or the "
                            "actuator's max_wheel_speed_rad_s")
        curve = geometry.smooth_curve(points_m, loop, tolerance_m)
        law = _smooth_law(curve, limits, window_s)
        pieces = None
    else:
        curve = None
        pieces = stop_pieces(geometry.polyline(points_m, loop))
        lap, start_s = _stop_profile(pieces, limits, window_s)
        pieces = replace(pieces, start_s=start_s)
        if loop:
            law = TimeLaw(RawProfile.join([lap, lap]), window_s, 1.0, 0.0, lap.duration_s,
                          pieces.total)
        else:
            law = TimeLaw(lap, window_s)
    if loop and window_s >= law.period_s:
        raise UserError(f"trajectory: the loop is too short for its limits: a lap takes "
                        f"{law.period_s:.3g} s, not more than smoothing_s = {window_s:g} s")
    plan = PathPlan(limits, law, curve, pieces, points_m)
    alpha = plan.slow_down()
    duration = law.period_s if loop else law.raw_end_s
    if min_duration_s > alpha * duration:
        alpha = min_duration_s / duration
    return PathPlan(limits, law.scaled(alpha), curve, pieces, points_m)


def check_times(law: TimeLaw) -> np.ndarray:
    """The grid [s] on which a law is checked: its first lap and one steady lap, or all of
    an open path, every CHECK_STEP_S (at most MAX_CHECK_SAMPLES)."""
    n = min(MAX_CHECK_SAMPLES, int(math.ceil(law.end_s / CHECK_STEP_S)) + 1)
    return np.linspace(0.0, law.end_s, n)


