"""The limits a path's time law respects, and how close a unicycle reference comes to them.

Every bound is `inf` where there is none. The torque bound is eq. 9's inverse dynamics of the
reference alone (the feedforward torque, no feedback, no disturbance) on each wheel:
    tau_v = R M_v v' - R m_c d w^2,   tau_w = (R / l) (M_w w' + m_c d v w),
    tau_R = (tau_v + tau_w) / 2,       tau_L = (tau_v - tau_w) / 2,
plus, on a robot with wheel friction (b, c), the friction torques the controller's inverse
dynamics adds for it (models.friction_feedforward: b phi' + c tanh(phi' / 0.1 rad/s) on each
wheel, here at the reference's phi'), which must stay within `feedforward_torque_fraction` of
`max_wheel_torque_Nm` (the rest is the feedback's headroom). Wheel speeds are
phi' = (v +- l w) / R (eq. 6).

Every bounded quantity scales with a uniform slow-down of the time law t -> t / alpha as
alpha^-1 (speeds) or alpha^-2 (accelerations, and the torques of a frictionless robot: eq. 9
has no term of order zero), which is how timing.py makes a smoothed profile feasible. A
wheel's friction torque scales as alpha^-1 (b) and no faster than alpha^0 (c): with y =
1 / alpha <= 1, a wheel whose inertial torque T has the sign of phi' (or is 0) needs
|T| y^2 + b |phi'| y + C <= bound, one of the other sign |T| y^2 <= bound and b |phi'| y +
C <= bound, with C = c |tanh(phi' / 0.1 rad/s)| its Coulomb term now (which a slow-down only
shrinks): the least slow-down that meets them is the torque's excess (torque_excess).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.errors import UserError
from syntrack.models import COULOMB_SMOOTHING_RAD_S, friction_feedforward
from syntrack.robot import RobotParams

TORQUE = "feedforward torque"


@njit(cache=True, error_model="numpy")
def _friction_torques(p, v, omega):
    """models.friction_feedforward of the packed robot p at each (v, omega) (n,): (f_v,
    f_omega) [N m], each (n,)."""
    f_v, f_w = np.empty_like(v), np.empty_like(v)
    for i in range(v.shape[0]):
        f_v[i], f_w[i] = friction_feedforward(p, v[i], omega[i])
    return f_v, f_w


def _least_scale(along, opposed, viscous, coulomb, bound):
    """The largest y = 1 / alpha (arrays of one shape) at which a wheel with inertial torque
    of magnitude `along` (order 2), `opposed` where it has the sign opposite to phi', viscous
    torque magnitude `viscous` (order 1) and Coulomb term `coulomb` (at most that for y <= 1)
    keeps within `bound` (the module docstring); inf where every y does."""
    with np.errstate(divide="ignore", invalid="ignore"):
        linear = (bound - coulomb) / viscous  # inf where viscous is 0
        # the quadratic's positive root, in the form that does not cancel where along is small
        same = 2.0 * (bound - coulomb) / (np.sqrt(viscous * viscous + 4.0 * along
                                                  * (bound - coulomb)) + viscous)
        other = np.minimum(np.sqrt(bound / along), linear)
    return np.where(opposed, other, same)


@dataclass(frozen=True)
class PathLimits:
    """The bounds of a path's time law [SI]; inf: none."""

    robot: RobotParams
    max_speed_m_s: float = math.inf
    max_accel_m_s2: float = math.inf
    max_lateral_accel_m_s2: float = math.inf
    max_wheel_speed_rad_s: float = math.inf
    feedforward_torque_fraction: float = 0.8

    def __post_init__(self):
        if self.robot.coulomb_Nm >= self.torque_bound_Nm:
            raise UserError(f"trajectory: the wheels' Coulomb friction robot.coulomb_Nm = "
                            f"{self.robot.coulomb_Nm:g} N m leaves nothing of the "
                            f"feedforward torque bound {self.torque_bound_Nm:g} N m "
                            f"({self.feedforward_torque_fraction:g} of max_wheel_torque_Nm)")

    @property
    def torque_bound_Nm(self) -> float:
        """The per-wheel feedforward torque the profile may use [N m]."""
        return self.feedforward_torque_fraction * self.robot.max_wheel_torque_Nm

    @property
    def inertial_torque_bound_Nm(self) -> float:
        """torque_bound_Nm less the wheel's Coulomb friction c [N m]: what eq. 9's inertial
        terms may use wherever the wheel turns (its viscous friction not taken off)."""
        return self.torque_bound_Nm - self.robot.coulomb_Nm

    @property
    def has_friction(self) -> bool:
        return self.robot.viscous_Nm_s_rad != 0.0 or self.robot.coulomb_Nm != 0.0

    @property
    def speed_bound_m_s(self) -> float:
        """The bound on v along a straight line: max_speed_m_s and the wheels' R w_max."""
        return min(self.max_speed_m_s, self.robot.wheel_radius_m * self.max_wheel_speed_rad_s)

    def inertial_torques(self, v, omega, dv, domega) -> tuple[np.ndarray, np.ndarray]:
        """(tau_R, tau_L) [N m] of eq. 9's inertial terms for the reference alone, no
        friction; arrays of one shape."""
        r = self.robot
        radius, half_track = r.wheel_radius_m, r.half_track_m
        mcd = r.chassis_mass_kg * r.com_offset_m
        tau_v = radius * r.linear_inertia_kg * dv - radius * mcd * omega * omega
        tau_w = radius / half_track * (r.angular_inertia_kgm2 * domega + mcd * v * omega)
        return 0.5 * (tau_v + tau_w), 0.5 * (tau_v - tau_w)

    def friction_torques(self, v, omega) -> tuple[np.ndarray, np.ndarray]:
        """(f_R, f_L) [N m]: the friction feedforward of each wheel at the reference's (v,
        omega) (arrays of one shape), models.friction_feedforward's."""
        v = np.asarray(v, dtype=float)
        f_v, f_w = _friction_torques(self.robot.pack(), v.ravel(),
                                     np.broadcast_to(omega, v.shape).astype(float).ravel())
        return (0.5 * (f_v + f_w)).reshape(v.shape), (0.5 * (f_v - f_w)).reshape(v.shape)

    def feedforward_torques(self, v, omega, dv, domega) -> tuple[np.ndarray, np.ndarray]:
        """(tau_R, tau_L) [N m] of eq. 9 for the reference alone, the friction feedforward
        included; arrays of one shape."""
        tau_r, tau_l = self.inertial_torques(v, omega, dv, domega)
        if not self.has_friction:
            return tau_r, tau_l
        f_r, f_l = self.friction_torques(v, omega)
        return tau_r + f_r, tau_l + f_l

    def torque_excess(self, v, omega, dv, domega) -> np.ndarray:
        """At each sample, alpha^2 for the least slow-down alpha that keeps both wheels'
        feedforward torques, friction included, within torque_bound_Nm (the module
        docstring; 1 or less: within now)."""
        r = self.robot
        inertial = self.inertial_torques(v, omega, dv, domega)
        y = np.inf
        for wheel, sign in zip(inertial, (1.0, -1.0), strict=True):
            phi = (v + sign * r.half_track_m * omega) / r.wheel_radius_m
            coulomb = r.coulomb_Nm * np.abs(np.tanh(phi / COULOMB_SMOOTHING_RAD_S))
            y = np.minimum(y, _least_scale(np.abs(wheel), wheel * phi < 0.0,
                                           r.viscous_Nm_s_rad * np.abs(phi), coulomb,
                                           self.torque_bound_Nm))
        return 1.0 / (y * y)

    def usage(self, v, omega, dv, domega) -> dict[str, tuple[np.ndarray, float, int]]:
        """Each bounded quantity of a reference (arrays of one shape): name -> (|value|,
        bound, order), order 1 for a speed, 2 for an acceleration or a torque (how it scales
        with a slow-down; the torque's is 2 only without friction: see torque_excess); only
        the finite bounds."""
        r = self.robot
        tau_r, tau_l = self.feedforward_torques(v, omega, dv, domega)
        wheel = (np.abs(v) + r.half_track_m * np.abs(omega)) / r.wheel_radius_m
        out = {
            "speed": (np.abs(v), self.max_speed_m_s, 1),
            "wheel speed": (wheel, self.max_wheel_speed_rad_s, 1),
            "acceleration": (np.abs(dv), self.max_accel_m_s2, 2),
            "lateral acceleration": (np.abs(v * omega), self.max_lateral_accel_m_s2, 2),
            TORQUE: (np.maximum(np.abs(tau_r), np.abs(tau_l)), self.torque_bound_Nm, 2),
        }
        return {name: item for name, item in out.items() if math.isfinite(item[1])}

    def excess(self, v, omega, dv, domega) -> np.ndarray:
        """At each sample, the largest of (value / bound)^(2 / order) over the bounds: the
        factor by which u'^2 and u'' would have to shrink there (1 or less: within)."""
        out = np.zeros(np.shape(v))
        for name, (value, bound, order) in self.usage(v, omega, dv, domega).items():
            if name == TORQUE and self.has_friction:
                out = np.maximum(out, self.torque_excess(v, omega, dv, domega))
            else:
                out = np.maximum(out, (value / bound) ** (2.0 / order))
        return out

    def slow_down(self, v, omega, dv, domega) -> float:
        """The least alpha >= 1 such that the reference slowed down by alpha (t -> t / alpha)
        respects every bound at these samples."""
        return max(1.0, math.sqrt(float(np.max(self.excess(v, omega, dv, domega),
                                               initial=0.0))))
