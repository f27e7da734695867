"""cascade-nmpc's receding-horizon problem (controllers/nmpc_kind.py states it) by multiple
shooting, built once per run and solved by IPOPT from the previous plan shifted in time.

Decision variables w = (X_0 .. X_N, U_0 .. U_{N-1}), X_j (5,) the state at node j, U_j (2,)
the wheel torques held over interval j. Parameters: the measured state and the reference
pose (x_r, y_r, theta_r) at nodes 1 .. N.
"""

from __future__ import annotations

import math
import time

import numpy as np

from syntrack.casadi_plant import rk4_period
from syntrack.robot import P_HALF_TRACK, P_MAX_WHEEL_TORQUE, P_WHEEL_RADIUS

N_STATE, N_INPUT = 5, 2
NO_NOISE = (0.0, 0.0)  # (d1 [N], d2 [N m]): the believed model has no disturbance
IPOPT_OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                 "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4, "ipopt.max_iter": 100,
                 "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                 "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                 "expand": True}
# CasADi's SQP with its own QP solver, the alternative measured in docs/nmpc.md (slower here)
SQP_OPTIONS = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False,
                                                  "error_on_fail": False},
               "print_time": False, "print_header": False, "print_iteration": False,
               "print_status": False, "max_iter": 50, "expand": True}
METHODS = {"ipopt": IPOPT_OPTIONS, "sqpmethod": SQP_OPTIONS}


def node_stride(horizon_s: float, nodes: int, dt_s: float) -> int:
    """Control steps per shooting interval: horizon_s / nodes rounded, at least 1."""
    return max(1, round(horizon_s / (nodes * dt_s)))


class HorizonSolver:
    """The problem for one robot; `solve` returns the plan's first torques and keeps the plan
    for the next solve's warm start. solve_times_s: the wall time of each solve [s];
    failures: the solves IPOPT did not report successful (their plan is still used: the
    torque bounds are variable bounds, which IPOPT keeps at every iterate). model_row: the
    believed model, a packed RobotParams (its torque limit the torques' bound); method: a
    key of METHODS, CasADi's nlpsol plugin (IPOPT unless measuring the alternative)."""

    def __init__(self, ca, model_row, *, nodes: int, interval_s: float,
                 heading_weight_m2: float, torque_weight_m2_per_Nm2: float,
                 max_wheel_speed_rad_s: float = math.inf, method: str = "ipopt"):
        self.nodes, self.interval_s = int(nodes), float(interval_s)
        n, h = self.nodes, self.interval_s
        step = rk4_period(ca, model_row, h)  # the simulator's RK4 step of eq. (9)
        x = ca.SX.sym("X", N_STATE, n + 1)
        u = ca.SX.sym("U", N_INPUT, n)
        p = ca.SX.sym("p", N_STATE + 3 * n)
        ref = ca.reshape(p[N_STATE:], 3, n)
        cost, gaps, speeds = 0, [x[:, 0] - p[:N_STATE]], []
        r, half_track = float(model_row[P_WHEEL_RADIUS]), float(model_row[P_HALF_TRACK])
        for j in range(n):
            gaps.append(x[:, j + 1] - step(x[:, j], u[:, j], NO_NOISE))
            xj = x[:, j + 1]
            cost += h * ((xj[0] - ref[0, j]) ** 2 + (xj[1] - ref[1, j]) ** 2
                         + heading_weight_m2 * 2 * (1 - ca.cos(xj[2] - ref[2, j]))
                         + torque_weight_m2_per_Nm2 * ca.sumsqr(u[:, j]))
            speeds += [(xj[3] + half_track * xj[4]) / r, (xj[3] - half_track * xj[4]) / r]
        limit_speed = math.isfinite(max_wheel_speed_rad_s)
        g = ca.vertcat(*gaps, *(speeds if limit_speed else []))
        self._n_gaps = N_STATE * (n + 1)
        self._n_w = N_STATE * (n + 1) + N_INPUT * n
        nlp = {"x": ca.vertcat(ca.vec(x), ca.vec(u)), "p": p, "f": cost, "g": g}
        self._solver = ca.nlpsol("cascade_nmpc", method, nlp, METHODS[method])
        tau = float(model_row[P_MAX_WHEEL_TORQUE])
        self._lbx = np.r_[np.full(N_STATE * (n + 1), -np.inf), np.full(N_INPUT * n, -tau)]
        self._ubx = -self._lbx.copy()
        self._ubx[:N_STATE * (n + 1)] = np.inf
        n_speed = g.shape[0] - self._n_gaps
        self._lbg = np.r_[np.zeros(self._n_gaps), np.full(n_speed, -max_wheel_speed_rad_s)]
        self._ubg = np.r_[np.zeros(self._n_gaps), np.full(n_speed, max_wheel_speed_rad_s)]
        self._w = self._lam_x = self._lam_g = None
        self.solve_times_s: list[float] = []
        self.failures = 0

    def plan(self) -> tuple[np.ndarray, np.ndarray]:
        """The last plan: states (N + 1, 5) and torques (N, 2)."""
        n, w = self.nodes, self._w
        return (w[:N_STATE * (n + 1)].reshape(n + 1, N_STATE),
                w[N_STATE * (n + 1):].reshape(n, N_INPUT))

    def _guess(self, state, ref_nodes, shift_intervals: float) -> np.ndarray:
        """The first solve: the reference's poses at the nodes; later ones: the last plan
        moved shift_intervals intervals on (linear between nodes, the end held)."""
        n = self.nodes
        if self._w is None:
            xs = np.zeros((n + 1, N_STATE))
            xs[0] = state
            xs[1:, :3] = ref_nodes
            xs[1:, 3:] = state[3:]
            return np.r_[xs.ravel(), np.zeros(N_INPUT * n)]
        xs, us = self.plan()
        at = np.minimum(np.arange(n + 1) + shift_intervals, n)
        xs = np.stack([np.interp(at, np.arange(n + 1), xs[:, i]) for i in range(N_STATE)], 1)
        xs[0] = state
        us = us[np.minimum(np.floor(at[:n] + 1e-9).astype(int), n - 1)]
        return np.r_[xs.ravel(), us.ravel()]

    def solve(self, state, ref_nodes, shift_intervals: float) -> tuple[float, float, bool]:
        """(tau_R, tau_L, ok): the plan's first torques from the measured state (5,) and the
        reference poses at nodes 1 .. N, ref_nodes (N, 3); shift_intervals: the time since the
        last solve, in intervals (the warm start's shift). ok False: a non-finite plan."""
        state = np.asarray(state, float)
        w0 = self._guess(state, ref_nodes, shift_intervals)
        warm = {} if self._lam_x is None else {"lam_x0": self._lam_x, "lam_g0": self._lam_g}
        started = time.perf_counter()
        out = self._solver(x0=w0, p=np.r_[state, np.asarray(ref_nodes, float).ravel()],
                           lbx=self._lbx, ubx=self._ubx, lbg=self._lbg, ubg=self._ubg, **warm)
        self.solve_times_s.append(time.perf_counter() - started)
        if not self._solver.stats()["success"]:
            self.failures += 1
        w = np.asarray(out["x"]).ravel()
        if not np.all(np.isfinite(w)):
            return math.nan, math.nan, False
        self._w = w
        self._lam_x = np.asarray(out["lam_x"]).ravel()
        self._lam_g = np.asarray(out["lam_g"]).ravel()
        first = N_STATE * (self.nodes + 1)
        return float(w[first]), float(w[first + 1]), True
