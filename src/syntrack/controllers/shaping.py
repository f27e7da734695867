"""Command shaping: a bounded, rate-limited kinematic command with a consistent derivative.

The kinematic law's (v_c, omega_c) is first clipped, v_t = clip(v_c, -v_max, v_max) and
omega_t = clip(omega_c, +-min(omega_max, a_lat / |v_s|)) (a_lat: the lateral acceleration the
tyres can hold), then followed by a shaped command whose rate is bounded too:
    v_s' = a_max tanh(kappa (v_t - v_s) / a_max),   v_s(k+1) = v_s(k) + dt v_s'(k)
with kappa the shaping bandwidth. The inner loop tracks (v_s, omega_s) and uses (v_s', omega_s')
as its feedforward: the exact rate of the command it is given, never larger than the bounds,
so the commanded torques stay within what the limits leave. The shaped command starts at the
robot's measured velocity. What it changes in the Lyapunov argument is in docs/realism.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from syntrack.constraints import FLAG, POSITIVE, POSITIVE_OR_INF, check_fields, ruled
from syntrack.controllers.layout import N_SHAPING_PARAMS, PAPER_INNER_BANDWIDTH_RAD_S
from syntrack.errors import UserError
from syntrack.models import saturate

SH_ENABLED, SH_V_MAX, SH_OMEGA_MAX, SH_A_MAX, SH_ALPHA_MAX, SH_BANDWIDTH, SH_LAT_MAX = range(
    N_SHAPING_PARAMS)
SHARE_V, SHARE_OMEGA = 0.3, 0.5  # of the wheel-torque budget |tau_v| + |tau_w| <= 2 tau_max


@dataclass(frozen=True)
class Shaping:
    """Bounds on the kinematic command [SI]; inf leaves a bound out. Disabled by default."""

    enabled: bool = ruled(False, FLAG)
    max_speed_m_s: float = ruled(math.inf, POSITIVE_OR_INF)
    max_turn_rate_rad_s: float = ruled(math.inf, POSITIVE_OR_INF)
    max_accel_m_s2: float = ruled(math.inf, POSITIVE_OR_INF)
    max_angular_accel_rad_s2: float = ruled(math.inf, POSITIVE_OR_INF)
    bandwidth_rad_s: float = ruled(100.0, POSITIVE.within(1e-3, 1e6, "rad/s"))
    # |v omega|: what the tyres can hold sideways
    max_lateral_accel_m_s2: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-6, 1e6, "m/s^2"))

    def __post_init__(self):
        check_fields(self, "shaping")

    def check_step(self, dt_s: float) -> None:
        """Refuse a follower that would be unstable at this control step (bandwidth dt < 2)."""
        if self.enabled and self.bandwidth_rad_s * dt_s >= 2.0:
            raise UserError(
                f"shaping.bandwidth_rad_s: {self.bandwidth_rad_s} rad/s times dt_s = {dt_s} s "
                "must stay below 2, or the shaped command's follower is unstable"
            )

    @staticmethod
    def limits_from_robot(robot, max_wheel_speed_rad_s: float = math.inf,
                          stall_torque_Nm: float = math.inf) -> dict[str, float]:
        """Bounds derived from the robot's limits (docs/realism.md).

        With tau_max the smaller of the torque limit and the motor's stall torque, the wheels
        give |tau_v| + |tau_w| <= 2 tau_max; the v channel gets SHARE_V of that budget and the
        omega channel SHARE_OMEGA, through the model: a_max = SHARE_V 2 tau_max / (R M_v),
        alpha_max = SHARE_OMEGA 2 tau_max / ((R / l) M_w); the rest is left to feedback. The
        turn rate is bounded so that a full-scale change is followed at the inner loop's
        bandwidth: omega_max = alpha_max / PAPER_INNER_BANDWIDTH_RAD_S; with a wheel-speed limit
        also by 40 % of R phidot_max / l, and v by 60 % of R phidot_max.
        """
        tau = min(robot.max_wheel_torque_Nm, stall_torque_Nm)
        r, l = robot.wheel_radius_m, robot.half_track_m
        alpha = SHARE_OMEGA * 2.0 * tau / (r / l * robot.angular_inertia_kgm2)
        return {
            "max_speed_m_s": 0.6 * r * max_wheel_speed_rad_s,
            "max_turn_rate_rad_s": min(alpha / PAPER_INNER_BANDWIDTH_RAD_S,
                                       0.4 * r * max_wheel_speed_rad_s / l),
            "max_accel_m_s2": SHARE_V * 2.0 * tau / (r * robot.linear_inertia_kg),
            "max_angular_accel_rad_s2": alpha,
        }

    def pack(self) -> tuple[float, ...]:
        return (float(self.enabled), self.max_speed_m_s, self.max_turn_rate_rad_s,
                self.max_accel_m_s2, self.max_angular_accel_rad_s2, self.bandwidth_rad_s,
                self.max_lateral_accel_m_s2)


@njit(cache=True, error_model="numpy")
def _rate(error, kappa, limit):
    return limit * math.tanh(kappa * error / limit) if limit < math.inf else kappa * error


@njit(cache=True, error_model="numpy")
def shaped_command(sh, state, dt_s, v_c, omega_c):
    """(v_s, omega_s, v_s', omega_s') for the raw command (v_c, omega_c); `state` holds
    (v_s, omega_s) and is advanced in place by one step of dt_s."""
    v_s, omega_s = state[0], state[1]
    v_t = saturate(v_c, sh[SH_V_MAX])
    omega_max = sh[SH_OMEGA_MAX]
    if sh[SH_LAT_MAX] < math.inf and v_s != 0.0:  # |v omega| <= a_lat at the current speed
        omega_max = min(omega_max, sh[SH_LAT_MAX] / abs(v_s))
    omega_t = saturate(omega_c, omega_max)
    kappa = sh[SH_BANDWIDTH]
    dv = _rate(v_t - v_s, kappa, sh[SH_A_MAX])
    domega = _rate(omega_t - omega_s, kappa, sh[SH_ALPHA_MAX])
    state[0] = v_s + dt_s * dv
    state[1] = omega_s + dt_s * domega
    return v_s, omega_s, dv, domega
