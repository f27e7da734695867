"""The limits a path's time law respects, and how close a unicycle reference comes to them.

Every bound is `inf` where there is none. The torque bound is eq. 9's inverse dynamics of the
reference alone (the feedforward torque, no feedback, no disturbance) on each wheel:
    tau_v = R M_v v' - R m_c d w^2,   tau_w = (R / l) (M_w w' + m_c d v w),
    tau_R = (tau_v + tau_w) / 2,       tau_L = (tau_v - tau_w) / 2,
which must stay within `feedforward_torque_fraction` of `max_wheel_torque_Nm` (the rest is the
feedback's headroom). Wheel speeds are (v +- l w) / R (eq. 6).

Every bounded quantity scales with a uniform slow-down of the time law t -> t / alpha as
alpha^-1 (speeds) or alpha^-2 (accelerations, torques: eq. 9 has no term of order zero), which
is how timing.py makes a smoothed profile feasible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.robot import RobotParams


@dataclass(frozen=True)
class PathLimits:
    """The bounds of a path's time law [SI]; inf: none."""

    robot: RobotParams
    max_speed_m_s: float = math.inf
    max_accel_m_s2: float = math.inf
    max_lateral_accel_m_s2: float = math.inf
    max_wheel_speed_rad_s: float = math.inf
    feedforward_torque_fraction: float = 0.8

    @property
    def torque_bound_Nm(self) -> float:
        """The per-wheel feedforward torque the profile may use [N m]."""
        return self.feedforward_torque_fraction * self.robot.max_wheel_torque_Nm

    @property
    def speed_bound_m_s(self) -> float:
        """The bound on v along a straight line: max_speed_m_s and the wheels' R w_max."""
        return min(self.max_speed_m_s, self.robot.wheel_radius_m * self.max_wheel_speed_rad_s)

    def feedforward_torques(self, v, omega, dv, domega) -> tuple[np.ndarray, np.ndarray]:
        """(tau_R, tau_L) [N m] of eq. 9 for the reference alone; arrays of one shape."""
        r = self.robot
        radius, half_track = r.wheel_radius_m, r.half_track_m
        mcd = r.chassis_mass_kg * r.com_offset_m
        tau_v = radius * r.linear_inertia_kg * dv - radius * mcd * omega * omega
        tau_w = radius / half_track * (r.angular_inertia_kgm2 * domega + mcd * v * omega)
        return 0.5 * (tau_v + tau_w), 0.5 * (tau_v - tau_w)

    def usage(self, v, omega, dv, domega) -> dict[str, tuple[np.ndarray, float, int]]:
        """Each bounded quantity of a reference (arrays of one shape): name -> (|value|,
        bound, order), order 1 for a speed, 2 for an acceleration or a torque (how it scales
        with a slow-down); only the finite bounds."""
        r = self.robot
        tau_r, tau_l = self.feedforward_torques(v, omega, dv, domega)
        wheel = (np.abs(v) + r.half_track_m * np.abs(omega)) / r.wheel_radius_m
        out = {
            "speed": (np.abs(v), self.max_speed_m_s, 1),
            "wheel speed": (wheel, self.max_wheel_speed_rad_s, 1),
            "acceleration": (np.abs(dv), self.max_accel_m_s2, 2),
            "lateral acceleration": (np.abs(v * omega), self.max_lateral_accel_m_s2, 2),
            "feedforward torque": (np.maximum(np.abs(tau_r), np.abs(tau_l)),
                                   self.torque_bound_Nm, 2),
        }
        return {name: item for name, item in out.items() if math.isfinite(item[1])}

    def excess(self, v, omega, dv, domega) -> np.ndarray:
        """At each sample, the largest of (value / bound)^(2 / order) over the bounds: the
        factor by which u'^2 and u'' would have to shrink there (1 or less: within)."""
        out = np.zeros(np.shape(v))
        for value, bound, order in self.usage(v, omega, dv, domega).values():
            out = np.maximum(out, (value / bound) ** (2.0 / order))
        return out

    def slow_down(self, v, omega, dv, domega) -> float:
        """The least alpha >= 1 such that the reference slowed down by alpha (t -> t / alpha)
        respects every bound at these samples."""
        return max(1.0, math.sqrt(float(np.max(self.excess(v, omega, dv, domega),
                                               initial=0.0))))
