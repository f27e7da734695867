"""The solver's torques replayed through the simulator's own plant: the compiled step
models.step_compiled_plant (the dynamic plant, the scenario's integrator), with the slips
applied at their samples before the position error is taken, as scalar_loop.simulate_one
does, and the steady window's metrics accumulated by the simulator's kernel
(metrics.accumulate_series).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.angles import wrap_angle
from syntrack.metrics import N_ACC, accumulate_series, window_metrics
from syntrack.models import PLANT_DYNAMIC, step_compiled_plant


@njit(cache=True, error_model="numpy")
def replay_states(robot_row, initial_state, torques, noise, jumps_m, dt_s, integrator, out):
    """Step the dynamic plant through held torques (n, 2) and noise (n, 2) from initial_state
    (5,), jumping the pose by jumps_m (n + 1, 2) at each sample first; out (n + 1, 5) gets
    the state at each sample (after its jump)."""
    x, y, theta, v, omega = (initial_state[0], initial_state[1], initial_state[2],
                             initial_state[3], initial_state[4])
    n = torques.shape[0]
    for k in range(n + 1):
        x += jumps_m[k, 0]
        y += jumps_m[k, 1]
        out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = x, y, theta, v, omega
        if k == n:
            break
        x, y, theta, v, omega, _ = step_compiled_plant(
            PLANT_DYNAMIC, robot_row, x, y, theta, v, omega, torques[k, 0], torques[k, 1],
            noise[k, 0], noise[k, 1], 0.0, 0.0, dt_s, integrator)


@dataclass(frozen=True, eq=False)
class Replayed:
    """A solution replayed: the replay's steady-window metrics (metrics.json's "steady"), and
    the steady sums [m^2] of the solver's states and of the replay."""

    steady: dict
    solver_tracking_m2: float
    replayed_tracking_m2: float

    @property
    def steady_rmse_m(self) -> float:
        return float(self.steady["rmse_position_m"])

    @property
    def consistency(self) -> float:
        """|replayed - solver's| / solver's steady sum."""
        return abs(self.replayed_tracking_m2 - self.solver_tracking_m2) / max(
            abs(self.solver_tracking_m2), np.finfo(float).tiny)


def replay(problem, torques: np.ndarray, integrator: int, reference_theta_rad: np.ndarray):
    """(states (n + 1, 5), position error (n + 1,), steady-window metrics (dict, as
    metrics.json's "steady"), whole-run metrics) of the torques (n, 2) on the problem
    (problem.TrackingProblem); reference_theta_rad (n + 1,) for the heading error; integrator:
    a models.INTEGRATORS code."""
    p = problem
    n = p.n_periods
    states = np.empty((n + 1, 5))
    replay_states(np.asarray(p.robot_row, float), np.asarray(p.initial_state, float),
                  np.ascontiguousarray(torques, dtype=float),
                  np.ascontiguousarray(p.noise, dtype=float),
                  np.ascontiguousarray(p.jumps_m, dtype=float), float(p.dt_s),
                  np.int64(integrator), states)
    error = p.reference_xy_m - states[:, :2]
    e_pos = np.array([math.hypot(ex, ey) for ex, ey in error])
    e_theta = np.array([wrap_angle(float(a)) for a in reference_theta_rad - states[:, 2]])
    held = np.vstack([torques, np.zeros((1, 2))])  # the last sample's torques never act
    acc = np.zeros((2, N_ACC))
    limit = p.max_wheel_torque_Nm
    saturated = (np.abs(held) >= limit).any(axis=1).astype(np.int64)
    accumulate_series(np.arange(n + 1) * p.dt_s, p.dt_s, e_pos, e_theta, held[:, 0], held[:, 1],
                      held[:, 0], held[:, 1], saturated, np.int64(p.steady_step),
                      np.int64(n - 1), acc)
    return states, e_pos, window_metrics(acc[1]), window_metrics(acc[0])
