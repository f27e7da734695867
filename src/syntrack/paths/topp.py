"""The time-optimal profile of a smooth path under its limits, by toppra's reachability analysis.

The path is the curve g(u) of geometry.SmoothCurve; toppra's path is u itself (one degree of
freedom), and every limit is written in toppra's canonical linear form in x = u'^2 and
a = u'' at each grid point. With g' = dg/du, speed |g'| and c = (g' x g'') / |g'|^2
(the turn rate per unit of u'):

    v = |g'| u',  w = c u',  v' = (g'.g'' / |g'|) x + |g'| a,  w' = c_u x + c a,

so eq. 9's wheel torques (limits.py) and the tangential acceleration are linear in (x, a),
and the speed, wheel-speed and lateral-acceleration bounds are bounds on x alone. toppra
returns u' at the grid points with a constant u'' between them: a RawProfile (timing.py).
Wheel friction is not linear in (x, a): the torques' bound is what the Coulomb friction
leaves (PathLimits.inertial_torque_bound_Nm), and the viscous friction is left to the
relief and the uniform slow-down (plan.py), which check the torques with all of it.
A loop is solved over LAPS_SOLVED laps from rest to rest; its second lap is the periodic one.
"""

from __future__ import annotations

import numpy as np
import toppra
import toppra.algorithm
from toppra.constraint import DiscretizationType, LinearConstraint

from syntrack.errors import UserError
from syntrack.paths.geometry import SmoothCurve
from syntrack.paths.limits import PathLimits
from syntrack.paths.timing import RawProfile

GRID_PER_SPAN = 3  # toppra grid points per knot span of the curve
LAPS_SOLVED = 3
SPEED_CAP_M_S = 1e3  # toppra needs a finite bound on x
PERIODIC_RATE_TOLERANCE = 1e-3  # relative mismatch of u' between the start and end of lap 2


class _PathConstraint(LinearConstraint):
    """toppra's canonical linear constraint from precomputed coefficients: a u + b x = v,
    -bound <= v <= bound (one column per bounded quantity), 0 <= x <= x_max."""

    def __init__(self, a, b, bound, x_max):
        super().__init__()
        self.a, self.b, self.x_max = a, b, x_max
        self.bound = bound
        self.dof = 1
        self.identical = True
        self.discretization_type = DiscretizationType.Collocation

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        n = len(gridpoints)
        xbound = np.column_stack([np.zeros(n), self.x_max])
        if self.a.shape[1] == 0:
            return None, None, None, None, None, None, xbound
        m = self.a.shape[1]
        f = np.vstack([np.eye(m), -np.eye(m)])
        g = np.concatenate([self.bound, self.bound])
        return self.a, self.b, np.zeros_like(self.a), f, g, None, xbound


def coefficients(curve: SmoothCurve, limits: PathLimits, u: np.ndarray):
    """(a, b, bound, x_max) of the path's constraints at the grid u (shape (n,)); see the
    module's docstring."""
    _, g1, g2, g3 = curve.derivatives(u)
    speed = np.hypot(g1[:, 0], g1[:, 1])
    cross12 = g1[:, 0] * g2[:, 1] - g1[:, 1] * g2[:, 0]
    cross13 = g1[:, 0] * g3[:, 1] - g1[:, 1] * g3[:, 0]
    dot12 = g1[:, 0] * g2[:, 0] + g1[:, 1] * g2[:, 1]
    s2 = speed * speed
    turn = cross12 / s2
    turn_u = cross13 / s2 - 2.0 * cross12 * dot12 / (s2 * s2)
    speed_u = dot12 / speed
    r = limits.robot
    columns_a, columns_b, bounds = [], [], []
    if np.isfinite(limits.torque_bound_Nm):
        radius, mcd = r.wheel_radius_m, r.chassis_mass_kg * r.com_offset_m
        ratio = radius / r.half_track_m
        tau_v = (radius * r.linear_inertia_kg * speed, radius * r.linear_inertia_kg * speed_u
                 - radius * mcd * turn * turn)
        tau_w = (ratio * r.angular_inertia_kgm2 * turn,
                 ratio * (r.angular_inertia_kgm2 * turn_u + mcd * speed * turn))
        for sign in (1.0, -1.0):
            columns_a.append(0.5 * (tau_v[0] + sign * tau_w[0]))
            columns_b.append(0.5 * (tau_v[1] + sign * tau_w[1]))
            bounds.append(limits.inertial_torque_bound_Nm)
    if np.isfinite(limits.max_accel_m_s2):
        columns_a.append(speed)
        columns_b.append(speed_u)
        bounds.append(limits.max_accel_m_s2)
    with np.errstate(divide="ignore"):
        x_max = np.minimum.reduce([
            (min(limits.max_speed_m_s, SPEED_CAP_M_S) / speed) ** 2,
            (r.wheel_radius_m * limits.max_wheel_speed_rad_s
             / (speed + r.half_track_m * np.abs(turn))) ** 2,
            limits.max_lateral_accel_m_s2 / (speed * np.abs(turn)),
        ])
    empty = np.zeros((len(u), 0))
    return (np.column_stack(columns_a) if columns_a else empty,
            np.column_stack(columns_b) if columns_b else empty, np.array(bounds), x_max)


def grid(curve: SmoothCurve) -> np.ndarray:
    """toppra's grid in u: GRID_PER_SPAN points a knot span, over LAPS_SOLVED laps (a loop)."""
    laps = LAPS_SOLVED if curve.loop else 1
    n_lap = max(int(np.ceil(GRID_PER_SPAN * curve.u_end)), 8)
    return np.linspace(0.0, curve.u_end * laps, n_lap * laps + 1)


def time_optimal(curve: SmoothCurve, limits: PathLimits,
                 relief: np.ndarray | None = None) -> tuple[RawProfile, float, float]:
    """The time-optimal raw profile of u: (profile, raw time where the periodic part starts,
    raw period); an open path from rest to rest (period 0), a loop's first lap from rest and
    its second lap, the periodic one. `relief` (shape of `grid(curve)`, in (0, 1]): a factor
    on every bound of order 2 (accelerations, torques) and on the bound on u'^2 there."""
    u = grid(curve)
    n_lap = (len(u) - 1) // (LAPS_SOLVED if curve.loop else 1)
    a, b, bound, x_max = coefficients(curve, limits, u)
    if relief is not None:
        a, b, x_max = a / relief[:, None], b / relief[:, None], x_max * relief
    path = toppra.SplineInterpolator(u, u)  # the identity: u is the path coordinate
    solver = toppra.algorithm.TOPPRA([_PathConstraint(a, b, bound, x_max)], path,
                                     gridpoints=u, solver_wrapper="seidel")
    _, rate, _ = solver.compute_parameterization(0.0, 0.0)
    if rate is None or not np.isfinite(rate).all():
        raise UserError("trajectory: the path cannot be time-parameterised under its limits "
                        "(toppra found no feasible profile)")
    if not curve.loop:
        return RawProfile.from_rates(u, rate), 0.0, 0.0
    start, end = rate[n_lap], rate[2 * n_lap]
    if abs(end - start) > PERIODIC_RATE_TOLERANCE * max(rate.max(), 1e-12):
        raise UserError("trajectory: the loop is too short for its limits: the robot does not "
                        "reach its steady lap speed within one lap; lengthen the loop or relax "
                        "the limits")
    first = RawProfile.from_rates(u[: n_lap + 1], rate[: n_lap + 1])
    lap_rate = rate[n_lap: 2 * n_lap + 1].copy()
    lap_rate[-1] = lap_rate[0]  # exactly periodic
    lap = RawProfile.from_rates(u[n_lap: 2 * n_lap + 1] - u[n_lap], lap_rate)
    return RawProfile.join([first, lap, lap]), first.duration_s, lap.duration_s
