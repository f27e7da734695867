"""The believed model, eq. (9) with no disturbance, as CasADi expressions: the same terms as
models.dynamic_accelerations (models.model_terms of the controller's packed model), stepped
by one classical RK4 step per shooting interval.

State x = (x [m], y [m], theta [rad], v [m/s], omega [rad/s]); input u = (tau_R, tau_L) [N m].
"""

from __future__ import annotations

from syntrack.models import model_terms


def rates(ca, terms, x, u):
    """dx/dt of eq. (9) with d1 = d2 = 0: a CasADi column (5,); terms: models.model_terms."""
    mcd, r, l_over_r, m_v, m_w = terms
    tau_v, tau_omega = u[0] + u[1], u[0] - u[1]  # models.body_torques
    v, omega = x[3], x[4]
    dv = (tau_v / r + mcd * omega * omega) / m_v
    domega = (l_over_r * tau_omega - mcd * v * omega) / m_w
    return ca.vertcat(v * ca.cos(x[2]), v * ca.sin(x[2]), omega, dv, domega)


def rk4_step(ca, model_row, h_s: float):
    """The CasADi Function F(x (5,), u (2,)) -> x after h_s seconds of held u (one RK4 step,
    as models.step_dynamic with "rk4" steps one control period); model_row: a packed
    RobotParams (RobotParams.pack, P_* columns)."""
    terms = tuple(float(t) for t in model_terms(model_row))
    x, u = ca.SX.sym("x", 5), ca.SX.sym("u", 2)
    k1 = rates(ca, terms, x, u)
    k2 = rates(ca, terms, x + 0.5 * h_s * k1, u)
    k3 = rates(ca, terms, x + 0.5 * h_s * k2, u)
    k4 = rates(ca, terms, x + h_s * k3, u)
    return ca.Function("rk4_step", [x, u], [x + h_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)])
