"""The optimal-control problem on a case with a known answer: a straight-line recovery along
the track, where eq. 9 with equal wheel torques and no turning torque is a double integrator
that RK4 steps exactly, so the problem is a bound-constrained linear least-squares problem
that scipy solves exactly (lsq_linear, bounded-variable least squares)."""

import numpy as np
from scipy.optimize import lsq_linear

from syntrack.optimal.problem import TrackingProblem, solve
from syntrack.robot import P_LINEAR_INERTIA, P_WHEEL_RADIUS, RobotParams

DT_S, N, STEADY = 0.05, 60, 10
LIMIT_NM = 1.0  # per wheel: 0.75 m/s^2 at most, so the limit binds while catching up
D1_N = 0.3
SPEED_M_S = 0.5
SLIP_STEP, SLIP_DX_M = 30, -0.2
WEIGHT = 1e-3


def _problem() -> TrackingProblem:
    robot = RobotParams(max_wheel_torque_Nm=LIMIT_NM)
    t = np.arange(N + 1) * DT_S
    jumps = np.zeros((N + 1, 2))
    jumps[SLIP_STEP, 0] = SLIP_DX_M
    return TrackingProblem(
        dt_s=DT_S, robot_row=robot.pack(), initial_state=np.zeros(5),
        reference_xy_m=np.column_stack([SPEED_M_S * t, np.zeros(N + 1)]),
        noise=np.column_stack([np.full(N, D1_N), np.zeros(N)]), jumps_m=jumps,
        steady_step=STEADY, max_wheel_torque_Nm=LIMIT_NM, max_wheel_speed_rad_s=np.inf,
        regularisation=WEIGHT)


def _least_squares(problem: TrackingProblem) -> tuple[np.ndarray, np.ndarray]:
    """The optimal torque per wheel u_k (both wheels alike) and the x_k it gives, exactly:
    x = x_free + G u, with x_(k+1) = x_k + dt v_k + dt^2 a_k / 2, v_(k+1) = v_k + dt a_k,
    a_k = (2 u_k / R - d1) / M_v.
    """
    p = problem.robot_row
    gain, drift = 2.0 / (p[P_WHEEL_RADIUS] * p[P_LINEAR_INERTIA]), -D1_N / p[P_LINEAR_INERTIA]
    x_free, g = np.zeros(N + 1), np.zeros((N + 1, N))
    x, v = 0.0, 0.0
    gx, gv = np.zeros(N), np.zeros(N)
    for k in range(N):
        x, v = x + DT_S * v + 0.5 * DT_S**2 * drift, v + DT_S * drift
        gx = gx + DT_S * gv
        gx[k] += 0.5 * DT_S**2 * gain
        gv = gv.copy()
        gv[k] += DT_S * gain
        x_free[k + 1] = x + problem.jumps_m[: k + 2, 0].sum()
        g[k + 1] = gx
    rows = slice(STEADY, N + 1)
    a = np.vstack([g[rows], np.sqrt(2.0 * WEIGHT * DT_S) * np.eye(N)])
    b = np.r_[problem.reference_xy_m[rows, 0] - x_free[rows], np.zeros(N)]
    u = lsq_linear(a, b, bounds=(-LIMIT_NM, LIMIT_NM), method="bvls", tol=1e-14).x
    return u, x_free + g @ u


def test_straight_line_recovery_matches_the_exact_least_squares_optimum(casadi):
    problem = _problem()
    exact, exact_x = _least_squares(problem)
    assert np.sum(np.abs(exact) >= LIMIT_NM - 1e-9) >= 5  # the torque limit binds
    warm_states = np.zeros((N + 1, 5))
    warm_states[:, 0] = problem.reference_xy_m[:, 0]
    solution = solve(casadi, problem, warm_states, np.zeros((N, 2)), tolerance=1e-12)
    assert solution.success, solution.status
    np.testing.assert_allclose(solution.torques[:, 0], exact, atol=1e-6)
    np.testing.assert_allclose(solution.torques[:, 1], exact, atol=1e-6)
    np.testing.assert_allclose(solution.states[:, [1, 2, 4]], 0.0, atol=1e-9)  # no turning
    np.testing.assert_allclose(solution.states[:, 0], exact_x, atol=1e-8)
    tracking, effort = problem.costs(solution.states, solution.torques)
    exact_states = np.zeros((N + 1, 5))
    exact_states[:, 0] = exact_x
    exact_objective = problem.objective(
        *problem.costs(exact_states, np.column_stack([exact, exact])))
    np.testing.assert_allclose(problem.objective(tracking, effort), exact_objective, rtol=1e-8)


def test_minimum_time_to_close_a_gap_is_full_torque_all_the_way(casadi):
    """From rest, 0.5 m behind a reference at rest: the error falls below 0.1 m first at the
    sample n where full torque (both wheels at the limit, a = 2 tau / (R M_v)) has carried the
    robot past 0.4 m, x_n = a (n dt)^2 / 2 (RK4 is exact for a held acceleration)."""
    from syntrack.models import INTEGRATORS
    from syntrack.optimal.recovery import minimum_periods

    robot = RobotParams(max_wheel_torque_Nm=LIMIT_NM)
    p = robot.pack()
    n_max, gap_m, threshold_m = 40, 0.5, 0.1
    problem = TrackingProblem(
        dt_s=DT_S, robot_row=p, initial_state=np.zeros(5),
        reference_xy_m=np.tile([gap_m, 0.0], (n_max + 1, 1)), noise=np.zeros((n_max, 2)),
        jumps_m=np.zeros((n_max + 1, 2)), steady_step=0, max_wheel_torque_Nm=LIMIT_NM,
        max_wheel_speed_rad_s=np.inf)
    accel = 2.0 * LIMIT_NM / (p[P_WHEEL_RADIUS] * p[P_LINEAR_INERTIA])
    reach = 0.5 * accel * (np.arange(n_max + 1) * DT_S) ** 2
    expected = int(np.flatnonzero(gap_m - reach < threshold_m)[0])
    assert 10 < expected < n_max and gap_m - reach[expected - 1] > threshold_m + 1e-3
    found = minimum_periods(casadi, problem, threshold_m, np.zeros((n_max + 1, 5)),
                            np.zeros((n_max, 2)), n_max, INTEGRATORS["rk4"], 1e-9, 1000)
    assert found == expected
