"""What the controller sees: the true state, or an estimate from wheel odometry and a noisy
pose source; and a control delay.

Estimate: each wheel's encoder reads its true angle plus Gaussian noise (in ticks), quantised
to `encoder_ticks_per_rev` (0: an ideal encoder); the pose advances along the exact arc of the
measured wheel increments (odometry), and v, omega are the increments over dt. Every
`pose_period_s` a pose fix (true pose plus Gaussian noise) pulls the estimate towards itself by
`pose_gain` (1: replace). Odometry does not see slips (the wheels do not turn); only the pose
source corrects them. Noise draws come from the robot's own sensor stream (pcg64.STREAM_SENSORS),
so turning sensor noise on leaves the torque noise unchanged.

Delay: the control computed at step k acts at step k + delay_steps (zero command before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from syntrack.angles import TWO_PI, wrap_angle
from syntrack.constraints import FRACTION, NON_NEGATIVE, Number, OneOf, check_fields, ruled
from syntrack.errors import UserError
from syntrack.pcg64 import pcg64_next_double

(SEN_ESTIMATE, SEN_TICKS, SEN_ENC_NOISE, SEN_POSE_NOISE_M, SEN_POSE_NOISE_RAD, SEN_POSE_PERIOD,
 SEN_POSE_GAIN, SEN_DELAY, SEN_WHEEL_RADIUS, SEN_HALF_TRACK) = range(10)
N_SENSOR_PARAMS = 10
EST_X, EST_Y, EST_THETA, EST_V, EST_OMEGA, EST_ENC_R, EST_ENC_L, EST_INIT = range(8)
N_ESTIMATOR_STATE = 8
SOURCES = ("true", "estimate")
ESTIMATOR_KEYS = ("encoder_ticks_per_rev", "encoder_noise_ticks", "pose_noise_m", "pose_noise_rad",
                  "pose_period_s", "pose_gain")  # what only the estimate uses


@dataclass(frozen=True)
class Sensors:
    """The controller's view of the robot. Defaults: the true state, no delay."""

    source: str = ruled("true", OneOf(SOURCES))
    # 0: ideal (no quantisation)
    encoder_ticks_per_rev: int = ruled(0, Number(ge=0, integer=True).within(0, 1e9, "ticks"))
    encoder_noise_ticks: float = ruled(0.0, NON_NEGATIVE.within(0, 1e6, "ticks"))
    pose_noise_m: float = ruled(0.0, NON_NEGATIVE.within(0, 1e3, "m"))
    pose_noise_rad: float = ruled(0.0, NON_NEGATIVE.within(0, 10, "rad"))
    pose_period_s: float = ruled(0.0, NON_NEGATIVE.within(0, 1e6, "s"))  # 0: no pose source
    pose_gain: float = ruled(1.0, FRACTION.within(1e-6, 1, "(of the pose innovation)"))
    delay_steps: int = ruled(0, Number(ge=0, le=1000, integer=True))

    def __post_init__(self):
        check_fields(self, "sensor")
        if self.encoder_noise_ticks > 0 and self.encoder_ticks_per_rev == 0:
            raise UserError("sensor.encoder_noise_ticks: needs encoder_ticks_per_rev > 0 "
                            "(noise is counted in ticks; 0 ticks means an ideal encoder)")
        # settings that would silently do nothing
        defaults = {f.name: f.default for f in fields(self)}
        if self.source == "true":
            for name in ESTIMATOR_KEYS:
                if getattr(self, name) != defaults[name]:
                    raise UserError(f"sensor.{name}: has no effect with sensor.source = 'true' "
                                    "(the controller sees the true state); use 'estimate'")
        if self.pose_period_s == 0:
            for name in ("pose_noise_m", "pose_noise_rad", "pose_gain"):
                if getattr(self, name) != defaults[name]:
                    raise UserError(f"sensor.{name}: has no effect without a pose source "
                                    "(sensor.pose_period_s = 0)")

    def pack(self, dt_s: float, wheel_radius_m: float, half_track_m: float) -> np.ndarray:
        """Packed parameters; the odometry uses the given (believed) wheel geometry."""
        period = self.pose_period_s / dt_s
        if self.pose_period_s and abs(period - round(period)) > 1e-9 * max(1.0, period):
            raise UserError(f"sensor.pose_period_s: {self.pose_period_s} s is not a whole "
                            f"number of steps of dt_s = {dt_s} s")
        p = np.zeros(N_SENSOR_PARAMS)
        p[SEN_ESTIMATE] = float(self.source == "estimate")
        p[SEN_TICKS] = self.encoder_ticks_per_rev
        p[SEN_ENC_NOISE] = self.encoder_noise_ticks
        p[SEN_POSE_NOISE_M], p[SEN_POSE_NOISE_RAD] = self.pose_noise_m, self.pose_noise_rad
        p[SEN_POSE_PERIOD] = round(period) if self.pose_period_s else 0.0
        p[SEN_POSE_GAIN] = self.pose_gain
        p[SEN_DELAY] = self.delay_steps
        p[SEN_WHEEL_RADIUS], p[SEN_HALF_TRACK] = wheel_radius_m, half_track_m
        return p


@njit(cache=True, error_model="numpy")
def standard_normal(rng):
    """One N(0, 1) draw by Box-Muller from two PCG64 doubles."""
    u1 = pcg64_next_double(rng)
    u2 = pcg64_next_double(rng)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(TWO_PI * u2)


@njit(cache=True, error_model="numpy")
def encoder_angle(sp, rng, wheel_angle_rad):
    """The angle an encoder reports [rad]: noise in ticks, then quantised to whole ticks."""
    ticks = sp[SEN_TICKS]
    if ticks <= 0.0:
        return wheel_angle_rad
    counts = wheel_angle_rad * ticks / TWO_PI
    if sp[SEN_ENC_NOISE] > 0.0:
        counts += sp[SEN_ENC_NOISE] * standard_normal(rng)
    return math.floor(counts) * TWO_PI / ticks


@njit(cache=True, error_model="numpy")
def odometry_arc(x, y, theta, d_right_rad, d_left_rad, wheel_radius_m, half_track_m):
    """Pose after wheel increments (rad), along the exact arc they describe; and (ds, dtheta)."""
    ds = 0.5 * wheel_radius_m * (d_right_rad + d_left_rad)
    dth = 0.5 * wheel_radius_m * (d_right_rad - d_left_rad) / half_track_m
    if abs(dth) > 1e-9:
        r = ds / dth
        x_new = x + r * (math.sin(theta + dth) - math.sin(theta))
        y_new = y - r * (math.cos(theta + dth) - math.cos(theta))
    else:  # second-order midpoint: the arc's limit for a straight step
        x_new = x + ds * math.cos(theta + 0.5 * dth)
        y_new = y + ds * math.sin(theta + 0.5 * dth)
    return x_new, y_new, theta + dth, ds, dth


@njit(cache=True, error_model="numpy")
def sense(sp, es, rng, k, dt_s, x, y, theta, v, omega, wheel_right_rad, wheel_left_rad):
    """(x, y, theta, v, omega) as the controller sees it at step k; es updated in place."""
    if sp[SEN_ESTIMATE] == 0.0:
        return x, y, theta, v, omega
    enc_r = encoder_angle(sp, rng, wheel_right_rad)
    enc_l = encoder_angle(sp, rng, wheel_left_rad)
    if es[EST_INIT] == 0.0:  # the start pose is known
        es[EST_X], es[EST_Y], es[EST_THETA], es[EST_V], es[EST_OMEGA] = x, y, theta, v, omega
        es[EST_INIT] = 1.0
    else:
        xe, ye, the, ds, dth = odometry_arc(es[EST_X], es[EST_Y], es[EST_THETA],
                                            enc_r - es[EST_ENC_R], enc_l - es[EST_ENC_L],
                                            sp[SEN_WHEEL_RADIUS], sp[SEN_HALF_TRACK])
        es[EST_X], es[EST_Y], es[EST_THETA] = xe, ye, the
        es[EST_V], es[EST_OMEGA] = ds / dt_s, dth / dt_s
    es[EST_ENC_R], es[EST_ENC_L] = enc_r, enc_l
    period = sp[SEN_POSE_PERIOD]
    if period > 0.0 and k % int(period) == 0:
        g = sp[SEN_POSE_GAIN]
        mx = x + sp[SEN_POSE_NOISE_M] * standard_normal(rng)
        my = y + sp[SEN_POSE_NOISE_M] * standard_normal(rng)
        mth = theta + sp[SEN_POSE_NOISE_RAD] * standard_normal(rng)
        es[EST_X] += g * (mx - es[EST_X])
        es[EST_Y] += g * (my - es[EST_Y])
        es[EST_THETA] += g * wrap_angle(mth - es[EST_THETA])
    return es[EST_X], es[EST_Y], es[EST_THETA], es[EST_V], es[EST_OMEGA]


@njit(cache=True, error_model="numpy")
def delayed(buffer, delay_steps, k, a, b, c, d):
    """The 4 values given delay_steps steps ago (zeros before that); buffer (max(1, n), 4)."""
    n = int(delay_steps)
    if n == 0:
        return a, b, c, d
    row = buffer[k % n]
    if k >= n:
        out = (row[0], row[1], row[2], row[3])
    else:
        out = (0.0, 0.0, 0.0, 0.0)
    row[0], row[1], row[2], row[3] = a, b, c, d
    return out
