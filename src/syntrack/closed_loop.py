"""One control period, controller side: everything between the plant's state and its input.

Order within the period at t_k: the torque noise for [t_k, t_k+1) is drawn (from its own
stream); the sensors turn the true state into what the controller sees (their noise from their
own stream); the controller computes its command; the delay line releases the command of
delay_steps ago; each wheel's actuator turns it into the applied torque at the wheel's true
speed; metrics accumulate and the sample is logged. The compiled
plants (simulate.py) and the MuJoCo plant (mujoco_plant.py) both call this one kernel, so
controllers, sensing, actuation and metrics are the same code whatever the plant.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from syntrack.actuators import A_MAX_WHEEL_SPEED, A_MOTOR, actuate, clip_torque
from syntrack.angles import wrap_angle
from syntrack.controllers.dispatch import control_step
from syntrack.disturbances import draw_torque_noise
from syntrack.metrics import accumulate
from syntrack.models import wheel_torques
from syntrack.pcg64 import STREAM_SENSORS, STREAM_TORQUE_NOISE
from syntrack.results import (
    LOG_D1,
    LOG_D2,
    LOG_E_POS,
    LOG_ETHETA,
    LOG_EX,
    LOG_EY,
    LOG_OMEGA,
    LOG_OMEGAC,
    LOG_SAT_L,
    LOG_SAT_R,
    LOG_TAU_L,
    LOG_TAU_L_CMD,
    LOG_TAU_R,
    LOG_TAU_R_CMD,
    LOG_THETA,
    LOG_THETA_EST,
    LOG_V,
    LOG_V_LYAP,
    LOG_VC,
    LOG_VOLT_L,
    LOG_VOLT_R,
    LOG_X,
    LOG_X_EST,
    LOG_Y,
    LOG_Y_EST,
)
from syntrack.robot import P_MAX_WHEEL_TORQUE
from syntrack.sensors import SEN_DELAY, SEN_ESTIMATE, delayed, sense


class LoopParams(NamedTuple):
    """The packed parameter rows of N robots, each (N, width): the plant's robot (pp), the
    controller (cp), the torque noise (dp), the sensors (sp) and the actuators (ap). A record
    the compiled kernels take as one argument (numba caches functions of named tuples)."""

    pp: np.ndarray
    cp: np.ndarray
    dp: np.ndarray
    sp: np.ndarray
    ap: np.ndarray


class LoopSettings(NamedTuple):
    """What every robot of a batch shares: the slips (steps and jump), the time grid, the
    integrator code, where the steady window starts, the recovery threshold, and whether the
    time series are recorded."""

    slip_steps: np.ndarray
    slip_dx_m: float
    slip_dy_m: float
    dt_s: float
    n_steps: np.int64
    integrator: np.int64
    steady_step: np.int64
    recovery_threshold_m: float
    record: bool

@njit(cache=True, error_model="numpy", inline="always")
def control_period(k, n_steps, dt_s, ref, ctrl_kind, cp, cs, dp, sp, es, delay_buffer, ap, pp,
                   rng, x, y, theta, v, omega, wheel_right_rad, wheel_left_rad,
                   wheel_speed_right_rad_s, wheel_speed_left_rad_s, steady_step, acc, record,
                   log):
    """control_period_at with the whole reference table, (n_steps + 1, N_REF): row k."""
    return control_period_at(k, k, n_steps, dt_s, ref, ctrl_kind, cp, cs, dp, sp, es,
                             delay_buffer, ap, pp, rng, x, y, theta, v, omega, wheel_right_rad,
                             wheel_left_rad, wheel_speed_right_rad_s, wheel_speed_left_rad_s,
                             steady_step, acc, record, log, True)


@njit(cache=True, error_model="numpy", inline="always")
def control_period_at(k, row, n_steps, dt_s, ref, ctrl_kind, cp, cs, dp, sp, es, delay_buffer,
                      ap, pp, rng, x, y, theta, v, omega, wheel_right_rad, wheel_left_rad,
                      wheel_speed_right_rad_s, wheel_speed_left_rad_s, steady_step, acc, record,
                      log, stages):
    """Run the controller side of step k; returns
    (ok, tau_right, tau_left, d1, d2, v_cmd, omega_cmd, e_pos).

    ref: a window of the reference table (n, N_REF) whose `row` is step k's; cp, cs: controller
    parameters and memory; dp, sp, ap, pp: packed noise, sensor, actuator and plant-robot
    parameters; es: estimator state;
    delay_buffer: (max(1, delay), 4); rng: the robot's PCG64 streams, (N_STREAMS, 4) uint64
    (torque noise and sensors draw from their own rows); (x .. omega): the true state;
    wheel angles and speeds: the true ones; acc: (2, N_ACC); log: (n_steps + 1, N_LOG), row k
    written when record. (Rows are indexed, not sliced: a view per step would cost a reference
    count on arrays every robot of a batch shares.)
    v_cmd, omega_cmd are the (delayed) velocity commands, which drive a kinematic plant.
    ok is False when the controller's output is not finite (nothing is logged then).
    stages: None when no robot of the batch uses the sensors' estimate, a delay or an actuator
    beyond the torque limit (the stages' code is then left out at compile time: None is a type
    of its own, so this is a separate specialisation), else True (each stage is then called
    when its robot configures it).
    """
    last = k == n_steps
    t = k * dt_s
    d1 = 0.0
    d2 = 0.0
    if not last:
        d1, d2 = draw_torque_noise(dp, rng[STREAM_TORQUE_NOISE])
    # Each stage is called only when configured: the default loop stays as lean as the paper's.
    estimate = stages is not None and sp[SEN_ESTIMATE] != 0.0
    if estimate:
        xm, ym, thm, vm, wm = sense(sp, es, rng[STREAM_SENSORS], k, dt_s, x, y, theta, v,
                                    omega, wheel_right_rad, wheel_left_rad)
    else:
        xm, ym, thm, vm, wm = x, y, theta, v, omega
    x_r = ref[row, 0]
    y_r = ref[row, 1]
    theta_r = ref[row, 2]
    e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap = control_step(
        ctrl_kind, cp, cs, dt_s, x_r, y_r, theta_r, ref[row, 3], ref[row, 4], ref[row, 5],
        ref[row, 6],
        xm, ym, thm, vm, wm,
    )
    if not (math.isfinite(v_c) and math.isfinite(omega_c) and math.isfinite(tau_v)
            and math.isfinite(tau_omega)):
        return False, 0.0, 0.0, d1, d2, 0.0, 0.0, 0.0
    if stages is not None and sp[SEN_DELAY] != 0.0:
        tau_v_now, tau_omega_now, v_cmd, omega_cmd = delayed(delay_buffer, sp[SEN_DELAY], k,
                                                             tau_v, tau_omega, v_c, omega_c)
    else:
        tau_v_now, tau_omega_now, v_cmd, omega_cmd = tau_v, tau_omega, v_c, omega_c
    tau_r_cmd, tau_l_cmd = wheel_torques(tau_v, tau_omega)
    req_r, req_l = wheel_torques(tau_v_now, tau_omega_now)
    limit = pp[P_MAX_WHEEL_TORQUE]
    if stages is not None and (ap[A_MOTOR] != 0.0 or ap[A_MAX_WHEEL_SPEED] < math.inf):
        tau_r, volt_r, sat_r = actuate(ap, limit, req_r, wheel_speed_right_rad_s)
        tau_l, volt_l, sat_l = actuate(ap, limit, req_l, wheel_speed_left_rad_s)
    else:  # the torque limit alone
        tau_r, sat_r = clip_torque(req_r, limit)
        tau_l, sat_l = clip_torque(req_l, limit)
        volt_r = 0.0
        volt_l = 0.0
    e_pos = math.hypot(x_r - x, y_r - y)
    e_theta_true = wrap_angle(theta_r - theta) if estimate else e_theta
    step = 0.0 if last else dt_s
    saturated = (sat_r | sat_l) != 0
    accumulate(acc[0], t, step, e_pos, e_theta_true, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
               saturated)
    if k >= steady_step:
        accumulate(acc[1], t, step, e_pos, e_theta_true, tau_r, tau_l, tau_r_cmd, tau_l_cmd,
                   saturated)
    if record:
        log[k, LOG_X] = x
        log[k, LOG_Y] = y
        log[k, LOG_THETA] = theta
        log[k, LOG_V] = v
        log[k, LOG_OMEGA] = omega
        log[k, LOG_EX] = e_x
        log[k, LOG_EY] = e_y
        log[k, LOG_ETHETA] = e_theta
        log[k, LOG_VC] = v_c
        log[k, LOG_OMEGAC] = omega_c
        log[k, LOG_TAU_R] = tau_r
        log[k, LOG_TAU_L] = tau_l
        log[k, LOG_TAU_R_CMD] = tau_r_cmd
        log[k, LOG_TAU_L_CMD] = tau_l_cmd
        log[k, LOG_D1] = d1
        log[k, LOG_D2] = d2
        log[k, LOG_V_LYAP] = lyap
        log[k, LOG_E_POS] = e_pos
        log[k, LOG_VOLT_R] = volt_r
        log[k, LOG_VOLT_L] = volt_l
        log[k, LOG_SAT_R] = sat_r
        log[k, LOG_SAT_L] = sat_l
        log[k, LOG_X_EST] = xm
        log[k, LOG_Y_EST] = ym
        log[k, LOG_THETA_EST] = thm
    return True, tau_r, tau_l, d1, d2, v_cmd, omega_cmd, e_pos
