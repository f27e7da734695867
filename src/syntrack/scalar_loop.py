"""The scalar compiled loop: each robot of a batch stepped alone, robots in parallel (prange).

simulate_one runs one robot over a window of steps (a slip, the controller side of
closed_loop.control_period_at, the compiled plant's step, the wheel odometry and the
divergence checks); simulate_packed runs a batch's robots over one window; simulate_windows
runs the whole duration window by window (trajectories.windows), or hands the batches the SIMD
lanes cover to lanes.simulate_lanes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from syntrack import lanes
from syntrack.closed_loop import (
    ActuationRows,
    LoopParams,
    SensingRows,
    control_period_at,
    step_clock,
)
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.divergence import CAUSE_NON_FINITE_CONTROL, CAUSE_NONE, RUNNING, divergence_cause
from syntrack.metrics import track_recovery
from syntrack.models import step_compiled_plant, wheel_angles_after, wheel_speeds_of
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE, P_WHEEL_RADIUS
from syntrack.sensors import N_ESTIMATOR_STATE, SEN_DELAY
from syntrack.trajectories import N_REF, REF_THETA, reference_window, windows

N_RUN_STATE = 7  # what simulate_one carries between windows: x, y, theta, v, omega, wheels


@njit(cache=True, error_model="numpy")
def simulate_one(ref, k_first, plant_kind, ctrl_kind, params, memory, settings, log, acc,
                 recovery_s, stages):
    """Simulate one robot over the window of steps k = k_first .. k_first + len(ref) - 1;
    returns (n_valid, cause, diverged_at_s), cause RUNNING if the run goes on after it.

    ref: the window's reference table (len, N_REF), row k - k_first for step k; params: the
    robot's closed_loop.LoopParams rows (packed plant, controller, noise, sensor and actuator
    parameters); memory: its RunMemory rows, carried from one window to the next, updated in
    place (the counters (2,): the next slip and the slip being recovered from, -1: none);
    settings: closed_loop.LoopSettings; acc (2, N_ACC); recovery_s (n_slips,).
    log: (n_steps+1, N_LOG), row k written when settings.record. stages: None when the batch
    uses no sensor, delay or actuator stage (their code compiled out: see closed_loop's
    SensingRows), else True (the robot's SensingRows and ActuationRows passed to each period).
    """
    pp, cp, dp, sp, ap = params
    state, cs, counters = memory.state, memory.cs, memory.counters
    streams = memory.rng.copy()  # the robot's own: a per-step row view touches no shared refcount
    sensing = None if stages is None else SensingRows(sp, memory.es)
    actuation = None if stages is None else ActuationRows(sp, ap, memory.delay_buffer)
    dt_s, n_steps, slip_steps = settings.dt_s, settings.n_steps, settings.slip_steps
    clock = step_clock(settings)
    limit = pp[P_MAX_WHEEL_TORQUE]
    flat_log = log.reshape(-1)
    x, y, theta, v, omega = state[0], state[1], state[2], state[3], state[4]
    wheel_r, wheel_l = state[5], state[6]
    inv_r = 1.0 / pp[P_WHEEL_RADIUS]
    l_half = pp[P_HALF_TRACK]
    n_slips = slip_steps.shape[0]
    next_slip = counters[0]
    pending = counters[1]
    k_last = k_first + ref.shape[0] - 1
    n_valid, cause, diverged_at_s = n_steps + 1, RUNNING, 0.0
    for k in range(k_first, k_last + 1):
        if next_slip < n_slips and slip_steps[next_slip] == k:
            x += settings.slip_dx_m
            y += settings.slip_dy_m
            pending = next_slip
            next_slip += 1
        speed_r, speed_l = wheel_speeds_of(v, omega, l_half, inv_r)
        truth = (x, y, theta, v, omega, wheel_r, wheel_l, speed_r, speed_l)
        ok, tau_r, tau_l, d1, d2, v_cmd, omega_cmd, e_pos = control_period_at(
            k, k - k_first, ref, ctrl_kind, limit, cp, dp, streams, cs, clock, truth, acc,
            flat_log, sensing, actuation)
        if not ok:
            n_valid, cause, diverged_at_s = k, CAUSE_NON_FINITE_CONTROL, k * dt_s
            break
        pending = track_recovery(recovery_s, pending, k, slip_steps, dt_s, e_pos,
                                 settings.recovery_threshold_m)
        if k == n_steps:
            cause = CAUSE_NONE
            break
        theta_before = theta
        x, y, theta, v, omega, travel = step_compiled_plant(
            plant_kind, pp, x, y, theta, v, omega, tau_r, tau_l, d1, d2, v_cmd, omega_cmd, dt_s,
            settings.integrator)
        wheel_r, wheel_l = wheel_angles_after(wheel_r, wheel_l, travel, theta - theta_before,
                                              l_half, inv_r)
        code = divergence_cause(x, y, theta, v, omega)
        if code != CAUSE_NONE:
            n_valid, cause, diverged_at_s = k + 1, code, (k + 1) * dt_s
            break
    memory.rng[:, :] = streams
    state[0], state[1], state[2], state[3], state[4] = x, y, theta, v, omega
    state[5], state[6] = wheel_r, wheel_l
    counters[0], counters[1] = next_slip, pending
    return n_valid, cause, diverged_at_s


class RunMemory(NamedTuple):
    """What N robots carry from one window to the next, updated in place: rng (N, N_STREAMS, 4)
    uint64, state (N, N_RUN_STATE), cs (N, N_CTRL_STATE), es (N, N_ESTIMATOR_STATE),
    delay_buffer (N, D, 4), counters (N, 2) int64 (see simulate_one)."""

    rng: np.ndarray
    state: np.ndarray
    cs: np.ndarray
    es: np.ndarray
    delay_buffer: np.ndarray
    counters: np.ndarray


@njit(cache=True, parallel=True, error_model="numpy")
def simulate_packed(ref, k_first, plant_kind, ctrl_kind, params, memory, settings, outcome,
                    stages):
    """Advance N robots in parallel over one window of steps (see simulate_one); robots whose
    cause is no longer RUNNING are left alone. params: closed_loop.LoopParams, memory:
    RunMemory, settings: closed_loop.LoopSettings, outcome: results.RunOutcome (its cause
    RUNNING until the robot's run ends); per-robot arrays have a leading axis of length N.
    stages: None or True (a robot uses one of robot_stages), a compile-time choice of the
    loop's specialisation.
    """
    # The batch's records are unpacked before the parallel loop and each robot's made of its
    # rows inside it: numba 0.68's parfor lowering does not carry writes through a record's
    # array (outcome.cause[i] = c) out of a prange body, and fails to lower a tuple of records
    # (checked: the golden results, then NUMBA_DEBUG_CACHE shows simulate_packed loaded from
    # the disk cache in a second process).
    pp, cp, dp, sp, ap = params.pp, params.cp, params.dp, params.sp, params.ap
    rng, state, cs, es = memory.rng, memory.state, memory.cs, memory.es
    delay_buffer, counters = memory.delay_buffer, memory.counters
    log, acc, recovery_s = outcome.log, outcome.acc, outcome.recovery_s
    n_valid, cause, diverged_at_s = outcome.n_valid, outcome.cause, outcome.diverged_at_s
    record = settings.record
    n = state.shape[0]
    for i in prange(n):
        if cause[i] != RUNNING:
            continue
        robot_log = log[i] if record else log[0]
        nv, c, td = simulate_one(
            ref, k_first, plant_kind, ctrl_kind, LoopParams(pp[i], cp[i], dp[i], sp[i], ap[i]),
            RunMemory(rng[i], state[i], cs[i], es[i], delay_buffer[i], counters[i]), settings,
            robot_log, acc[i], recovery_s[i], stages,
        )
        n_valid[i] = nv
        cause[i] = c
        diverged_at_s[i] = td


def simulate_windows(reference, plant_kind, ctrl_kind, params, rng, s_init, settings,
                      outcome, uses_stages: bool, lanes_run: bool,
                      transcendentals: str) -> np.ndarray:
    """Run simulate_packed window by window (trajectories.windows), each window's reference
    evaluated only for it, so that memory does not grow with the duration when nothing is
    recorded; or lanes.simulate_lanes, for the batches it covers (lanes_run). Returns the
    whole reference table when recorded, else an empty one."""
    n = s_init.shape[0]
    dt_s, n_steps, record = settings.dt_s, int(settings.n_steps), settings.record
    state = np.zeros((n, N_RUN_STATE))
    state[:, :5] = s_init
    counters = np.zeros((n, 2), dtype=np.int64)
    counters[:, 1] = -1
    memory = RunMemory(
        rng=rng, state=state, cs=np.zeros((n, N_CTRL_STATE)),
        es=np.zeros((n, N_ESTIMATOR_STATE)),
        delay_buffer=np.zeros((n, max(1, int(params.sp[:, SEN_DELAY].max())), 4)),
        counters=counters,
    )
    stages = True if uses_stages else None
    poly_flag = True if transcendentals == "poly" else None
    # with libm the lanes give the scalar loop's results bit for bit, so a lone robot (`syntrack
    # run`) keeps the scalar loop and its one cached entry point; with poly every run takes
    # the lanes, alone or in a batch
    in_lanes = lanes_run and (poly_flag is not None or n > 1)
    parts, theta_r = [], 0.0
    for first, last in windows(n_steps):
        ref = reference_window(reference, dt_s, first, last, theta_r)
        theta_r = float(ref[-1, REF_THETA])
        if in_lanes:
            lanes.simulate_lanes(ref, np.int64(first), params, memory, settings, outcome,
                                 poly_flag)
        else:
            simulate_packed(ref, np.int64(first), plant_kind, ctrl_kind, params, memory,
                            settings, outcome, stages)
        if record:  # the whole table is kept, for the time series
            parts.append(ref)
        elif not (outcome.cause == RUNNING).any():
            break
    if not record:
        return np.zeros((0, N_REF))
    return parts[0] if len(parts) == 1 else np.concatenate(parts)
