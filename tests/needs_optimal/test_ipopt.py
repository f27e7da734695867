"""The optimal extra's solver: CasADi's IPOPT finds a constrained optimum known in closed form."""

import numpy as np


def test_ipopt_solves_a_bound_constrained_least_squares_problem(casadi):
    """min (x - 3)^2 + (y + 1)^2 subject to x + y <= 1, y >= 0: the optimum is (1, 0)."""
    x = casadi.MX.sym("x", 2)
    problem = {"x": x, "f": (x[0] - 3) ** 2 + (x[1] + 1) ** 2, "g": x[0] + x[1]}
    solver = casadi.nlpsol("s", "ipopt", problem,
                           {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10})
    solution = solver(x0=[0.0, 0.5], lbx=[-np.inf, 0.0], ubx=[np.inf, np.inf], ubg=1.0)
    assert solver.stats()["success"]
    np.testing.assert_allclose(np.asarray(solution["x"]).ravel(), [1.0, 0.0], atol=1e-7)
