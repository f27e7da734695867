"""The finite-horizon tracking problem of one run and its multiple-shooting solve by IPOPT.

Samples k = 0 .. n (t_k = k dt), periods k = 0 .. n - 1. The decision variables are the
state at every sample, X (5, n + 1), as the run sees it at t_k (after a slip scheduled at k),
and the wheel torques held over every period, U (2, n) (right, left). The constraints:

    X_0 = s_init + J_0,   X_(k+1) = F(X_k, U_k, D_k) + J_(k+1),
    |U| <= max_wheel_torque,   |(v +- l omega) / R| <= max_wheel_speed (where finite),

F one RK4 period of eq. 9 (casadi_plant.rk4_period, mapped over the periods), D_k the torque
noise held over period k, J_k the slip's pose jump at sample k (zero elsewhere). The
objective, the steady-window metric's sum plus a stated regularisation:

    sum over k >= steady_step of |p_r(t_k) - p_k|^2  +  weight * sum_k (tau_R^2 + tau_L^2) dt,

divided by the number of steady samples for IPOPT (the same minimiser), so that
sqrt(tracking sum / count) is the steady position RMSE the simulator reports
(metrics.window_metrics). A local optimum, found from the warm start given.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from syntrack.casadi_plant import rk4_period
from syntrack.optimal import DEFAULT_MAX_ITERATIONS, DEFAULT_REGULARISATION, DEFAULT_TOLERANCE
from syntrack.robot import P_HALF_TRACK, P_WHEEL_RADIUS


@dataclass(frozen=True, eq=False)  # its arrays have no one truth value
class TrackingProblem:
    """One run's problem, known in advance (see the module docstring).

    dt_s: the control period [s]; robot_row: the true robot, packed (robot.P_* layout);
    initial_state (5,); reference_xy_m (n + 1, 2): the reference position at each sample;
    noise (n, 2): (d1 [N], d2 [N m]) held over each period; jumps_m (n + 1, 2): the slip's
    (dx, dy) at each sample (zeros where none); steady_step: the first sample of the steady
    window; max_wheel_torque_Nm, max_wheel_speed_rad_s: the limits (inf: none);
    regularisation: the effort's weight [m^2 / (N^2 m^2 s)].
    """

    dt_s: float
    robot_row: np.ndarray
    initial_state: np.ndarray
    reference_xy_m: np.ndarray
    noise: np.ndarray
    jumps_m: np.ndarray
    steady_step: int
    max_wheel_torque_Nm: float
    max_wheel_speed_rad_s: float
    regularisation: float = DEFAULT_REGULARISATION

    @property
    def n_periods(self) -> int:
        return self.noise.shape[0]

    @property
    def steady_count(self) -> int:
        """The samples of the steady window (the RMSE's denominator)."""
        return self.n_periods + 1 - self.steady_step

    def costs(self, states: np.ndarray, torques: np.ndarray) -> tuple[float, float]:
        """(tracking sum [m^2], effort [N^2 m^2 s]) of a trajectory: states (n + 1, 5),
        torques (n, 2)."""
        error = self.reference_xy_m[self.steady_step:] - states[self.steady_step:, :2]
        tracking = float(np.sum(error * error))
        effort = float(np.sum(torques * torques) * self.dt_s)
        return tracking, effort

    def objective(self, tracking_m2: float, effort: float) -> float:
        """The objective the solver minimises, unscaled [m^2]."""
        return tracking_m2 + self.regularisation * effort


@dataclass(frozen=True, eq=False)
class Solution:
    """What IPOPT returned: states (n + 1, 5), torques (n, 2), its objective (unscaled
    [m^2]), status (IPOPT's return status), success, iterations, solve_s (wall time of the
    solve alone [s]), build_s (building the problem [s]) and the options it ran with."""

    states: np.ndarray
    torques: np.ndarray
    objective_m2: float
    status: str
    success: bool
    iterations: int
    solve_s: float
    build_s: float
    options: dict


def solve(casadi, problem: TrackingProblem, warm_states: np.ndarray, warm_torques: np.ndarray,
          tolerance: float = DEFAULT_TOLERANCE,
          max_iterations: int = DEFAULT_MAX_ITERATIONS, print_level: int = 0) -> Solution:
    """Solve the problem by multiple shooting from the warm start (warm_states (n + 1, 5),
    warm_torques (n, 2), e.g. a controller's own run)."""
    started = time.perf_counter()
    p, n = problem, problem.n_periods
    step = rk4_period(casadi, p.robot_row, p.dt_s).expand()
    states = casadi.MX.sym("X", 5, n + 1)
    torques = casadi.MX.sym("U", 2, n)
    noise = casadi.DM(np.ascontiguousarray(p.noise.T))
    jumps = np.zeros((5, n + 1))
    jumps[:2] = p.jumps_m.T
    after = step.map(n, "serial")(states[:, :n], torques, noise)
    defects = states[:, 1:] - after - casadi.DM(jumps[:, 1:])
    constraints = [casadi.vec(defects)]
    bounds_low, bounds_high = [np.zeros(5 * n)], [np.zeros(5 * n)]
    if math.isfinite(p.max_wheel_speed_rad_s):
        r, half_track = p.robot_row[P_WHEEL_RADIUS], p.robot_row[P_HALF_TRACK]
        v, omega = states[3, :], states[4, :]
        wheels = casadi.vertcat((v + half_track * omega) / r, (v - half_track * omega) / r)
        constraints.append(casadi.vec(wheels))
        bounds_low.append(np.full(2 * (n + 1), -p.max_wheel_speed_rad_s))
        bounds_high.append(np.full(2 * (n + 1), p.max_wheel_speed_rad_s))
    reference = casadi.DM(np.ascontiguousarray(p.reference_xy_m[p.steady_step:].T))
    error = states[:2, p.steady_step:] - reference
    objective = (casadi.sumsqr(error)
                 + p.regularisation * p.dt_s * casadi.sumsqr(torques)) / p.steady_count
    unknowns = casadi.vertcat(casadi.vec(states), casadi.vec(torques))
    start = np.asarray(p.initial_state, float) + np.r_[p.jumps_m[0], 0.0, 0.0, 0.0]
    low = np.full((5, n + 1), -np.inf)
    high = np.full((5, n + 1), np.inf)
    low[:, 0] = high[:, 0] = start
    limit = p.max_wheel_torque_Nm
    options = {"ipopt.tol": tolerance, "ipopt.max_iter": max_iterations,
               "ipopt.print_level": print_level, "ipopt.sb": "yes", "print_time": False,
               "ipopt.bound_relax_factor": 0.0, "ipopt.linear_solver": "mumps"}
    solver = casadi.nlpsol("bound", "ipopt",
                           {"x": unknowns, "f": objective, "g": casadi.vertcat(*constraints)},
                           options)
    guess_states = np.array(warm_states, float).T.copy()
    guess_states[:, 0] = start
    guess_torques = np.clip(np.asarray(warm_torques, float).T, -limit, limit)
    build_s = time.perf_counter() - started
    started = time.perf_counter()
    result = solver(x0=np.r_[guess_states.ravel("F"), guess_torques.ravel("F")],
                    lbx=np.r_[low.ravel("F"), np.full(2 * n, -limit)],
                    ubx=np.r_[high.ravel("F"), np.full(2 * n, limit)],
                    lbg=np.concatenate(bounds_low), ubg=np.concatenate(bounds_high))
    solve_s = time.perf_counter() - started
    stats = solver.stats()
    w = np.asarray(result["x"]).ravel()
    found_states = w[:5 * (n + 1)].reshape(n + 1, 5)
    found_torques = np.clip(w[5 * (n + 1):].reshape(n, 2), -limit, limit)
    return Solution(
        states=found_states, torques=found_torques,
        objective_m2=float(result["f"]) * p.steady_count,
        status=str(stats["return_status"]), success=bool(stats["success"]),
        iterations=int(stats["iter_count"]), solve_s=solve_s, build_s=build_s,
        options={k.removeprefix("ipopt."): v for k, v in options.items()
                 if k.startswith("ipopt.")})
