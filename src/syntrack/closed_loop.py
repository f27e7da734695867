"""One control period, controller side: everything between the plant's state and its input.

Order within the period at t_k, in three stages: before the controller (`before_control`),
the torque noise for [t_k, t_k+1) is drawn (from its own stream) and the sensors turn the true
state into what the controller sees (their noise from their own stream); the controller
(`controlled`: controllers.dispatch.control_step; deploy/sil.py puts the C library's syn_step
here) computes its command; after it (`after_control`), the delay line releases the command
of delay_steps ago, each wheel's actuator turns it into the applied torque at the wheel's true
speed, metrics accumulate and the sample is logged. The compiled plants (scalar_loop.py) and
the plants stepped from Python (episode.py) call `control_period_at`, the three in a row, so
controllers, sensing, actuation and metrics are the same code whatever the plant; the C
controller in the loop calls the same first and last stage.

The values passed between the stages are tuples: truth, the true state (x, y, theta, v, omega
[m, m, rad, m/s, rad/s], wheel angles right, left [rad], wheel speeds right, left [rad/s]),
the order of episode.PlantEpisode.state; seen, what the controller sees (x, y, theta, v,
omega); noise, the torque noise held over the step (d1 [N], d2 [N m]); the controller's
output a Command, the actuators' an Applied.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from syntrack.actuators import A_MAX_WHEEL_SPEED, A_MOTOR, actuate, clip_torque
from syntrack.angles import wrap_angle
from syntrack.controllers.dispatch import control_step
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.disturbances import draw_torque_noise
from syntrack.metrics import accumulate_windows
from syntrack.models import wheel_torques
from syntrack.pcg64 import STREAM_SENSORS, STREAM_TORQUE_NOISE
from syntrack.results import N_LOG, write_log_row
from syntrack.sensors import N_ESTIMATOR_STATE, SEN_DELAY, SEN_ESTIMATE, delayed, sense


class LoopParams(NamedTuple):
    """The packed parameter rows of N robots, each (N, width), or one robot's rows, each
    (width,): the plant's robot (pp), the controller (cp), the torque noise (dp), the sensors
    (sp) and the actuators (ap). A record the compiled kernels take as one argument (numba
    caches functions of named tuples)."""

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


class PeriodMemory(NamedTuple):
    """What one robot's controller side carries from one period to the next, updated in place:
    rng, its PCG64 streams (N_STREAMS, 4) uint64 (the torque noise and the sensors draw from
    their own rows); cs, the controller's memory (N_CTRL_STATE,); es, the estimator's
    (N_ESTIMATOR_STATE,); delay_buffer (max(1, delay), 4), the delay line."""

    rng: np.ndarray
    cs: np.ndarray
    es: np.ndarray
    delay_buffer: np.ndarray


class Command(NamedTuple):
    """The controller's output at a step: the tracking errors in the robot's frame, its
    velocity command, V of eq. (17) and the wheel torques it commands (before delay and
    limits)."""

    e_x_m: float
    e_y_m: float
    e_theta_rad: float
    v_cmd_m_s: float
    omega_cmd_rad_s: float
    lyapunov: float
    tau_right_cmd_Nm: float
    tau_left_cmd_Nm: float


class Applied(NamedTuple):
    """What the actuators apply over the step: the wheel torques, the motor voltages (0
    without a motor model) and the saturation flags (actuators.SAT_*)."""

    tau_right_Nm: float
    tau_left_Nm: float
    voltage_right_V: float
    voltage_left_V: float
    saturation_right: int
    saturation_left: int


class SensingRows(NamedTuple):
    """What the sensing stage (before_control) reads and keeps for one robot: its sensor row
    sp (LoopParams') and its estimator memory es (PeriodMemory's)."""

    sp: np.ndarray
    es: np.ndarray


class ActuationRows(NamedTuple):
    """What the delay line and the actuators (after_control) read and keep for one robot: its
    sensor row sp and actuator row ap (LoopParams') and its delay line delay_buffer
    (PeriodMemory's)."""

    sp: np.ndarray
    ap: np.ndarray
    delay_buffer: np.ndarray


# The stages' kernels take a SensingRows and an ActuationRows, or None for both when no robot
# of the batch uses the sensors' estimate, a delay or an actuator beyond the torque limit:
# None is a type of its own, so the stages' code is then left out at compile time (a
# specialisation of the loop as lean as the paper's), with no reference count on these
# arrays a step. Two records, not one: each inlined function a record passes through costs a
# reference count on its arrays a step, and each of the two stages takes only its own.


@njit(cache=True, error_model="numpy", inline="always")
def step_clock(settings):
    """(n_steps, dt_s, steady_step, record) of a LoopSettings, what the stages read of it (a
    tuple of numbers: the settings' slip_steps array would cost a reference count a step)."""
    return settings.n_steps, settings.dt_s, settings.steady_step, settings.record


@njit(cache=True, error_model="numpy", inline="always")
def before_control(k, clock, dp, rng, truth, sensing):
    """The stage before the controller at step k: returns (noise, seen), the torque noise held
    over [t_k, t_k+1) (zeros at the last sample, whose torques are never applied) and what
    the controller sees. clock: step_clock's; dp: the robot's packed noise row; rng: its
    PCG64 streams (N_STREAMS, 4); truth: the true state; sensing: None or SensingRows."""
    d1 = 0.0
    d2 = 0.0
    if k != clock[0]:
        d1, d2 = draw_torque_noise(dp, rng[STREAM_TORQUE_NOISE])
    # each stage is called only when configured: the default loop stays as lean as the paper's
    if sensing is not None and sensing.sp[SEN_ESTIMATE] != 0.0:
        seen = sense(sensing.sp, sensing.es, rng[STREAM_SENSORS], k, clock[1], truth[0],
                     truth[1], truth[2], truth[3], truth[4], truth[5], truth[6])
    else:
        seen = (truth[0], truth[1], truth[2], truth[3], truth[4])
    return (d1, d2), seen


@njit(cache=True, error_model="numpy", inline="always")
def controlled(ctrl_kind, cp, cs, dt_s, ref, row, seen):
    """The controller stage, the compiled controllers (controllers.dispatch.control_step: cp,
    cs its packed parameters and memory) on row `row` of the reference table ref (n, N_REF)
    and what the controller sees; returns (ok, Command), ok False when its output is not
    finite."""
    e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap = control_step(
        ctrl_kind, cp, cs, dt_s, ref[row, 0], ref[row, 1], ref[row, 2], ref[row, 3],
        ref[row, 4], ref[row, 5], ref[row, 6], seen[0], seen[1], seen[2], seen[3], seen[4],
    )
    ok = (math.isfinite(v_c) and math.isfinite(omega_c) and math.isfinite(tau_v)
          and math.isfinite(tau_omega))
    tau_r_cmd, tau_l_cmd = wheel_torques(tau_v, tau_omega)
    return ok, Command(e_x, e_y, e_theta, v_c, omega_c, lyap, tau_r_cmd, tau_l_cmd)


@njit(cache=True, error_model="numpy", inline="always")
def after_control(k, clock, limit, actuation, truth, pose_r, noise, seen, command, limited,
                  acc, log):
    """The stage after the controller at step k: the delay line, the actuators, the position
    error, the metrics of both windows (acc (2, N_ACC)) and, when recorded, the log row (log:
    the run's log (n_steps + 1, N_LOG) flattened, log.reshape(-1)). Returns (tau_right,
    tau_left, v_cmd, omega_cmd, e_pos): the applied wheel torques [N m], the velocity command
    after the delay (what a kinematic plant follows) and |p_r - p| [m].

    clock: step_clock's; limit: the robot's wheel torque limit [N m]; actuation: None or
    ActuationRows (the delay line holds the commanded wheel torques and velocity command);
    pose_r: the reference pose (x_r, y_r, theta_r); noise, seen, command: the stages' before
    (module docstring). limited: None, or the controller's own torque-limited output (tau_r,
    tau_l, sat_r, sat_l), applied where neither a delay nor an actuator stage acts (the C
    library's own limit, deploy/sil.py).
    """
    n_steps, dt_s, steady_step, record = clock
    tau_r_cmd, tau_l_cmd = command.tau_right_cmd_Nm, command.tau_left_cmd_Nm
    # (the None tests written out, not in a variable or a function: numba's compile-time
    # pruning of a branch sees them only there)
    if actuation is not None and actuation.sp[SEN_DELAY] != 0.0:
        req_r, req_l, v_cmd, omega_cmd = delayed(actuation.delay_buffer, actuation.sp[SEN_DELAY], k,
                                                 tau_r_cmd, tau_l_cmd, command.v_cmd_m_s,
                                                 command.omega_cmd_rad_s)
    else:
        req_r, req_l = tau_r_cmd, tau_l_cmd
        v_cmd, omega_cmd = command.v_cmd_m_s, command.omega_cmd_rad_s
    if actuation is not None and (actuation.ap[A_MOTOR] != 0.0
                                  or actuation.ap[A_MAX_WHEEL_SPEED] < math.inf):
        tau_r, volt_r, sat_r = actuate(actuation.ap, limit, req_r, truth[7])
        tau_l, volt_l, sat_l = actuate(actuation.ap, limit, req_l, truth[8])
    elif limited is not None and (actuation is None or actuation.sp[SEN_DELAY] == 0.0):
        tau_r, tau_l, sat_r, sat_l = limited
        volt_r = 0.0
        volt_l = 0.0
    else:  # the torque limit alone
        tau_r, sat_r = clip_torque(req_r, limit)
        tau_l, sat_l = clip_torque(req_l, limit)
        volt_r = 0.0
        volt_l = 0.0
    e_pos = math.hypot(pose_r[0] - truth[0], pose_r[1] - truth[1])
    if actuation is not None and actuation.sp[SEN_ESTIMATE] != 0.0:
        e_theta_true = wrap_angle(pose_r[2] - truth[2])
    else:
        e_theta_true = command.e_theta_rad
    t = k * dt_s
    step = 0.0 if k == n_steps else dt_s
    saturated = (sat_r | sat_l) != 0
    accumulate_windows(acc, k >= steady_step, t, step, e_pos, e_theta_true, tau_r, tau_l,
                       tau_r_cmd, tau_l_cmd, saturated)
    if record:
        write_log_row(log, k * N_LOG, 1, truth, seen, command,
                      Applied(tau_r, tau_l, volt_r, volt_l, sat_r, sat_l), noise, e_pos,
                      (truth[5], truth[6], truth[7], truth[8]))
    return tau_r, tau_l, v_cmd, omega_cmd, e_pos


def period_memory(rng, sp) -> PeriodMemory:
    """One robot's PeriodMemory at the start of its run: its PCG64 streams rng (advanced in
    place from then on), the controller's and the estimator's memory and the delay line
    zeroed (sp: its sensor row, for the delay)."""
    return PeriodMemory(rng, np.zeros(N_CTRL_STATE), np.zeros(N_ESTIMATOR_STATE),
                        np.zeros((max(1, int(sp[SEN_DELAY])), 4)))


@njit(cache=True, error_model="numpy")
def control_period(k, ref, ctrl_kind, limit, cp, dp, rng, cs, clock, truth, acc, log, sp, ap,
                   es, delay_buffer):
    """control_period_at with the whole reference table (n_steps + 1, N_REF), row k, every
    stage called where its robot configures it: the entry for callers in Python
    (episode.compiled_period), which pass arrays and plain tuples, not records (a named tuple
    costs a call from Python about 0.6 us to type, a plain tuple of arrays 0.1 us)."""
    return control_period_at(k, k, ref, ctrl_kind, limit, cp, dp, rng, cs, clock, truth, acc,
                             log, SensingRows(sp, es), ActuationRows(sp, ap, delay_buffer))


@njit(cache=True, error_model="numpy", inline="always")
def control_period_at(k, row, ref, ctrl_kind, limit, cp, dp, rng, cs, clock, truth, acc, log,
                      sensing, actuation):
    """Run the controller side of step k, the three stages; returns
    (ok, tau_right, tau_left, d1, d2, v_cmd, omega_cmd, e_pos).

    ref: a window of the reference table (n, N_REF) whose `row` is step k's; limit: the
    robot's wheel torque limit [N m]; cp, dp: its packed controller and noise rows; rng, cs:
    its PCG64 streams and its controller's memory; clock: step_clock's (n_steps, dt_s,
    steady_step, record); truth: the true state (module docstring); acc: (2, N_ACC); log:
    (n_steps + 1) * N_LOG, the run's log flattened, row k written when recorded; sensing,
    actuation: None, or SensingRows and ActuationRows (see there).
    Arrays, not records of them: a record an inlined function takes costs a reference count
    on each of its arrays, each step. (Rows are indexed, not sliced: a view per step would
    cost one on arrays every robot of a batch shares.)
    v_cmd, omega_cmd are the (delayed) velocity commands, which drive a kinematic plant.
    ok is False when the controller's output is not finite (nothing is logged then).
    """
    noise, seen = before_control(k, clock, dp, rng, truth, sensing)
    ok, command = controlled(ctrl_kind, cp, cs, clock[1], ref, row, seen)
    if not ok:
        return False, 0.0, 0.0, noise[0], noise[1], 0.0, 0.0, 0.0
    tau_r, tau_l, v_cmd, omega_cmd, e_pos = after_control(
        k, clock, limit, actuation, truth, (ref[row, 0], ref[row, 1], ref[row, 2]), noise,
        seen, command, None, acc, log)
    return True, tau_r, tau_l, noise[0], noise[1], v_cmd, omega_cmd, e_pos
