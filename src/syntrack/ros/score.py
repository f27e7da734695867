"""`syntrack score`: a recorded bag scored like a simulated run, its reference from the scenario.

The bag's per-step series (bag_series.step_series: the odometry, the wheel speeds, the
controller's command) go through the simulator's own stage after the controller
(closed_loop.after_control, compiled: the delay line, the actuators with the scenario's torque
limit and motor, the position error, the metrics of both windows (metrics.accumulate), the log
row (results.write_log_row)), step by step, and the slips' recovery (metrics.track_recovery),
as the simulator runs them. So a syntrack bag (lockstep, truth sensors) scores to its run's
metrics.json bit for bit: the pose the sim publishes is its true pose (float64, exact), the
command and errors are the controller's own (syntrack/control), and the applied torques are
the same function of them.

What a bag does not hold, and how the log is filled: the true pose (only the state as the
controller saw it: with sensor noise or an estimator, the true pose's columns and the errors
are those of the odometry, and the metrics follow it); the torque noise d1, d2 (0); the wheel
angles where joint_states holds no positions (0; with them, `wheel_angles`: the positions at
each step's time, as ros/joint_states.py reads them). theta_rad comes back from the
quaternion (within a few ulp). A run that ends early (the bag stops) is scored over the steps
it holds; a recorded state that counts as diverged (divergence.divergence_cause) ends the run
there as the simulator's would, and a controller status CONTROL_BAD_OUTPUT ends it as a
non-finite control.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from syntrack.closed_loop import ActuationRows, Command, after_control, step_clock
from syntrack.divergence import CAUSE_NON_FINITE_CONTROL, CAUSE_NONE, divergence_cause
from syntrack.metrics import N_ACC, track_recovery
from syntrack.results import N_LOG, BatchResult, RunResult
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE, P_WHEEL_RADIUS
from syntrack.ros import interface as itf
from syntrack.ros.bag import read_topics
from syntrack.ros.bag_series import StepSeries, step_series
from syntrack.ros.joint_states import ANGLES, stamp_ns, wheel_signals
from syntrack.sensors import SEN_DELAY
from syntrack.trajectories import reference_table

BAD_OUTPUT = itf.CONTROL_BAD_OUTPUT


@dataclass(frozen=True)
class BagTopics:
    """The names of the topics score reads (interface.TOPICS' by default), and the wheel
    joints' names and the effort array's order."""

    odom: str = itf.ODOM
    joint_states: str = itf.JOINT_STATES
    control: str = itf.CONTROL
    effort: str = itf.EFFORT
    cmd_vel: str = itf.CMD_VEL
    wheel_joints: tuple[str, str] = itf.WHEEL_JOINTS
    wheel_order: tuple[str, str] = itf.WHEEL_ORDER

    def names(self) -> dict[str, str]:
        return {"odom": self.odom, "joint_states": self.joint_states, "control": self.control,
                "effort": self.effort, "cmd_vel": self.cmd_vel}


@njit(cache=True, error_model="numpy")
def replay_steps(ref, clock, limit, sp, ap, delay_buffer, state, wheel_angles, wheel_speeds,
                 command, status, slip_steps, recovery_threshold_m, acc, log, recovery_s):
    """after_control and track_recovery for steps k = 0 .. n - 1 of a bag's series (StepSeries'
    arrays, n rows; wheel_angles (n, 2) right, left [rad]); returns (n_valid, cause,
    diverged_at_s). ref (n_steps + 1, N_REF); clock:
    closed_loop.step_clock's; limit: the plant's wheel torque limit [N m]; sp, ap: the robot's
    sensor and actuator rows, delay_buffer its delay line; acc (2, N_ACC), log (n_steps + 1,
    N_LOG) and recovery_s (n_slips,) written."""
    dt_s = clock[1]
    flat_log = log.reshape(-1)
    actuation = ActuationRows(sp, ap, delay_buffer)
    next_slip, pending = 0, -1
    for k in range(state.shape[0]):
        x, y, theta, v, omega = state[k, 0], state[k, 1], state[k, 2], state[k, 3], state[k, 4]
        cause = divergence_cause(x, y, theta, v, omega)
        if cause != CAUSE_NONE:
            return k, cause, k * dt_s
        if status[k] == BAD_OUTPUT:
            return k, CAUSE_NON_FINITE_CONTROL, k * dt_s
        if next_slip < slip_steps.shape[0] and slip_steps[next_slip] == k:
            pending = next_slip
            next_slip += 1
        seen = (x, y, theta, v, omega)
        truth = (x, y, theta, v, omega, wheel_angles[k, 0], wheel_angles[k, 1],
                 wheel_speeds[k, 0], wheel_speeds[k, 1])
        c = command[k]
        cmd = Command(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7])
        e_pos = after_control(k, clock, limit, actuation, truth, (ref[k, 0], ref[k, 1],
                              ref[k, 2]), (0.0, 0.0), seen, cmd, None, acc, flat_log)[4]
        pending = track_recovery(recovery_s, pending, k, slip_steps, dt_s, e_pos,
                                 recovery_threshold_m)
    return state.shape[0], CAUSE_NONE, 0.0


def wheel_angles(messages: dict, topics: BagTopics, n: int, dt_s: float,
                 start_s: float | None) -> np.ndarray | None:
    """(n, 2) right, left [rad]: the wheels' joint_states positions at the steps' times
    start + k dt_s (start: start_s, else the first odometry stamp, as bag_series'), or None
    where the bag's joint_states hold no positions (messages: read_topics' of
    topics.names())."""
    joints = messages[topics.joint_states]
    if not joints or n == 0:
        return None
    start_ns = (stamp_ns(messages[topics.odom][0][1]) if start_s is None
                else round(start_s * 1e9))
    grid_ns = start_ns + np.round(np.arange(n) * dt_s * 1e9).astype(np.int64)
    signals = wheel_signals(joints, topics.joint_states, topics.wheel_joints, grid_ns)
    if ANGLES[0] not in signals:
        return None
    return np.column_stack([signals[name] for name in ANGLES])


def scored(series: StepSeries, batch, reference: np.ndarray,
           angles: np.ndarray | None = None) -> RunResult:
    """The RunResult of a bag's series on the scenario's packed batch (packed_batch.pack_batch
    of one robot, recorded) and reference table (n_steps + 1, N_REF); angles: the wheels'
    (wheel_angles'; None: 0)."""
    pp, _, _, sp, ap = (rows[0] for rows in batch.params)
    settings = batch.settings
    n_steps = int(settings.n_steps)
    log = np.full((1, n_steps + 1, N_LOG), np.nan)
    acc = np.zeros((1, 2, N_ACC))
    recovery_s = np.full((1, settings.slip_steps.shape[0]), np.nan)
    delay_buffer = np.zeros((max(1, int(sp[SEN_DELAY])), 4))  # as closed_loop.period_memory
    n_valid, cause, diverged_at_s = replay_steps(
        reference, step_clock(settings), pp[P_MAX_WHEEL_TORQUE], sp, ap, delay_buffer,
        np.ascontiguousarray(series.state),
        np.zeros_like(series.wheel_speeds) if angles is None else np.ascontiguousarray(angles),
        np.ascontiguousarray(series.wheel_speeds),
        np.ascontiguousarray(series.command), np.ascontiguousarray(series.status),
        settings.slip_steps, settings.recovery_threshold_m, acc[0], log[0], recovery_s[0])
    result = BatchResult(
        t_s=np.arange(n_steps + 1) * batch.dt_s, reference_table=reference, log=log, acc=acc,
        recovery_s=recovery_s, n_valid=np.array([n_valid]), cause=np.array([cause]),
        diverged_at_s=np.array([diverged_at_s]), dt_s=float(batch.dt_s),
        duration_s=float(batch.duration_s), slip_times_s=settings.slip_steps * batch.dt_s,
        steady_from_s=float(batch.steady_from_s), transcendentals=np.array(["libm"]))
    return result.run(0)


def score_bag(bag: Path, setup, topics: BagTopics = BagTopics(),
              start_s: float | None = None) -> tuple[RunResult, list[str]]:
    """Score the bag at `bag` against a scenario's Setup (scenario.Setup.of): its RunResult
    and the notes on what the bag lacked (bag_series.StepSeries.notes)."""
    from syntrack.packed_batch import pack_batch

    s = setup.scenario
    batch = pack_batch(
        setup.controller, setup.plant, record=True, plant_rows=None, noise_rows=None,
        **setup.options())
    reference = reference_table(setup.reference, s.dt_s, setup.n_steps)
    names = topics.names()
    messages = read_topics(bag, names.values())
    pp = batch.params.pp[0]
    series = step_series(messages, names, s.dt_s, setup.n_steps, reference,
                         (pp[P_WHEEL_RADIUS], pp[P_HALF_TRACK]), topics.wheel_joints,
                         topics.wheel_order, start_s)
    if series.state.shape[0] < setup.n_steps + 1:
        series.notes.append(f"the bag ends at step {series.state.shape[0] - 1} of "
                            f"{setup.n_steps}: the metrics are those of its steps")
    angles = wheel_angles(messages, topics, series.state.shape[0], s.dt_s, start_s)
    if angles is None:
        series.notes.append(f"no wheel positions in {topics.joint_states}: the wheel angles "
                            "are logged as 0")
    return scored(series, batch, reference, angles), series.notes
