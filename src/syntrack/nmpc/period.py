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
from syntrack.nmpc.casadi_module import require_casadi
from syntrack.nmpc.solver import HorizonSolver, node_stride
from syntrack.robot import P_MAX_WHEEL_TORQUE


def horizon_solver(controller, dt_s: float, max_wheel_speed_rad_s: float) -> HorizonSolver:
    """The controller's problem (its believed model and gains) at the run's control step."""
    stride = node_stride(controller.horizon_s, controller.nodes, dt_s)
    return HorizonSolver(require_casadi(), controller.model, nodes=controller.nodes,
                         interval_s=stride * dt_s,
                         heading_weight_m2=controller.heading_weight_m2,
                         torque_weight_m2_per_Nm2=controller.torque_weight_m2_per_Nm2,
                         max_wheel_speed_rad_s=max_wheel_speed_rad_s)


def nmpc_period(controller, ref, params, rng, settings, acc, log):
    """(period, solver): the controller side of one robot (episode.compiled_period's
    arguments, with the controller object in place of its kind code) and its HorizonSolver
    (solve_times_s, failures). ref: the whole reference table (n_steps + 1, N_REF)."""
    clock, dt_s = step_clock(settings), float(settings.dt_s)
    n_steps = int(settings.n_steps)
    solver = horizon_solver(controller, dt_s, float(params.ap[A_MAX_WHEEL_SPEED]))
    stride, hold = round(solver.interval_s / dt_s), int(controller.hold_periods)
    memory = period_memory(rng, params.sp)
    sensing = SensingRows(params.sp, memory.es)
    actuation = ActuationRows(params.sp, params.ap, memory.delay_buffer)
    limit, flat_log, dp = params.pp[P_MAX_WHEEL_TORQUE], log.reshape(-1), params.dp
    k_x, k_y, k_theta = controller.k_x, controller.k_y, controller.k_theta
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
