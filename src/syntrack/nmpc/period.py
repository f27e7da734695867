"""cascade-nmpc's controller side of a control period, episode.compiled_period's contract
(period(k, truth) -> (ok, tau_right, tau_left, d1, d2, v_cmd, omega_cmd, e_pos)), so that
episode.run_episode drives it: the stages before and after the controller are closed_loop's
own (torque noise, sensors; delay, actuators, metrics, log), as in deploy/sil.py's c_period,
with a HorizonSolver solve in place of the compiled controller every hold_periods periods.

The logged command: e_x, e_y, e_theta and V (17) of controllers.kinematic.outer_loop (what
every kind logs, and what the metrics' heading error reads), v_cmd, omega_cmd the plan's
velocities at its first node, and the torques the plan's first ones (held between solves).
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.actuators import A_MAX_WHEEL_SPEED
from syntrack.casadi_plant import import_casadi
from syntrack.closed_loop import (
    ActuationRows,
    Command,
    SensingRows,
    after_control,
    before_control,
    period_memory,
    step_clock,
)
from syntrack.controllers.kinematic import outer_loop
from syntrack.controllers.layout import C_K_THETA, C_K_X, C_K_Y, C_MODEL, C_SHAPE
from syntrack.controllers.nmpc_kind import (
    C_NMPC_HEADING_WEIGHT,
    C_NMPC_HOLD,
    C_NMPC_HORIZON,
    C_NMPC_NODES,
    C_NMPC_TORQUE_WEIGHT,
)
from syntrack.nmpc import EXTRA_MISSING
from syntrack.nmpc.solver import HorizonSolver, node_stride
from syntrack.robot import P_MAX_WHEEL_TORQUE


def horizon_solver(cp, dt_s: float, max_wheel_speed_rad_s: float) -> HorizonSolver:
    """The problem of a packed cascade-nmpc row cp (N_CTRL_PARAMS,): its believed model and
    gains, at the run's control step."""
    nodes = int(cp[C_NMPC_NODES])
    stride = node_stride(float(cp[C_NMPC_HORIZON]), nodes, dt_s)
    return HorizonSolver(import_casadi(EXTRA_MISSING), cp[C_MODEL:C_SHAPE], nodes=nodes,
                         interval_s=stride * dt_s,
                         heading_weight_m2=float(cp[C_NMPC_HEADING_WEIGHT]),
                         torque_weight_m2_per_Nm2=float(cp[C_NMPC_TORQUE_WEIGHT]),
                         max_wheel_speed_rad_s=max_wheel_speed_rad_s)


def nmpc_period(ref, params, rng, settings, acc, log):
    """(period, solver): the controller side of one robot, episode.compiled_period's
    arguments less the kind code (params.cp is a cascade-nmpc row), and its HorizonSolver
    (solve_times_s, failures). ref: the whole reference table (n_steps + 1, N_REF)."""
    clock, dt_s, n_steps = step_clock(settings), float(settings.dt_s), int(settings.n_steps)
    cp = params.cp
    solver = horizon_solver(cp, dt_s, float(params.ap[A_MAX_WHEEL_SPEED]))
    stride, hold = round(solver.interval_s / dt_s), int(cp[C_NMPC_HOLD])
    memory = period_memory(rng, params.sp)
    sensing = SensingRows(params.sp, memory.es)
    actuation = ActuationRows(params.sp, params.ap, memory.delay_buffer)
    limit, flat_log, dp = params.pp[P_MAX_WHEEL_TORQUE], log.reshape(-1), params.dp
    k_x, k_y, k_theta = cp[C_K_X], cp[C_K_Y], cp[C_K_THETA]
    offsets = stride * np.arange(1, solver.nodes + 1)
    held = [math.nan, math.nan, 0.0, 0.0]  # tau_R, tau_L, v and omega at the plan's node 1

    def period(k, truth):
        noise, seen = before_control(k, clock, dp, rng, truth, sensing)
        r = ref[k]
        if k % hold == 0:
            nodes = ref[np.minimum(k + offsets, n_steps), :3]
            tau_r, tau_l, ok = solver.solve(seen, nodes, hold / stride if k else 0.0)
            if not ok:
                return False, 0.0, 0.0, noise[0], noise[1], 0.0, 0.0, 0.0
            xs, _ = solver.plan()
            held[:] = tau_r, tau_l, float(xs[1, 3]), float(xs[1, 4])
        e_x, e_y, e_theta, _, _, _, _, lyap = outer_loop(
            seen[0], seen[1], seen[2], r[0], r[1], r[2], r[3], r[4], k_x, k_y, k_theta, False)
        command = Command(e_x, e_y, e_theta, held[2], held[3], lyap, held[0], held[1])
        tau_r, tau_l, v_cmd, omega_cmd, e_pos = after_control(
            k, clock, limit, actuation, truth, (r[0], r[1], r[2]), noise, seen, command, None,
            acc, flat_log)
        return True, tau_r, tau_l, noise[0], noise[1], v_cmd, omega_cmd, e_pos

    return period, solver
