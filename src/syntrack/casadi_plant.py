"""One control period of the dynamic plant (eq. 9, corrected) as a CasADi Function: the same
RK4 stages, in the same order, as the simulator's models.step_dynamic_travel_of, with the
wheel torques and the torque noise held over the period (zero-order hold). `syntrack bound`
steps the true robot with it, cascade-nmpc its believed model (no noise, one step a shooting
interval).

Without wheel friction: the Coulomb term's sign is not smooth, so neither the optimum nor
cascade-nmpc models it, and both refuse a robot (a model) that has friction
(FRICTION_REFUSAL), as rk4_period does.
"""

from __future__ import annotations

import numpy as np

from syntrack.errors import UserError
from syntrack.models import dynamic_accelerations_of, model_terms
from syntrack.robot import has_friction

FRICTION_REFUSAL = ("has wheel friction (viscous_Nm_s_rad or coulomb_Nm not 0), which the "
                    "CasADi model of eq. 9 leaves out")

# eq. 9's accelerations, the simulator's own arithmetic: the compiled kernel's Python source
# (plain arithmetic, so it takes CasADi's symbols as well as floats)
_accelerations = dynamic_accelerations_of.py_func


def rk4_period(casadi, robot_row: np.ndarray, dt_s: float):
    """The Function "rk4_period"(state (5,), torques (2,), noise (2,)) -> next state (5,).

    state: (x [m], y [m], theta [rad], v [m/s], omega [rad/s]); torques: (tau_right,
    tau_left) [N m]; noise: (d1 [N], d2 [N m]); robot_row: a packed RobotParams (robot.P_*
    layout), the true robot or a controller's model; dt_s: the step [s], one RK4 step (the
    control period, as the simulator). UserError where robot_row has wheel friction.
    """
    if has_friction(np.asarray(robot_row, float)[None])[0]:
        raise UserError(f"the robot {FRICTION_REFUSAL}")
    mcd, r, l_over_r, m_v, m_w = (float(t) for t in model_terms(robot_row))
    state = casadi.SX.sym("state", 5)
    torques = casadi.SX.sym("torques", 2)
    noise = casadi.SX.sym("noise", 2)
    tau_v = torques[0] + torques[1]
    tau_omega = torques[0] - torques[1]
    d1, d2 = noise[0], noise[1]

    def rates(theta, v, omega):
        dv, domega = _accelerations(mcd, r, l_over_r, m_v, m_w, v, omega, tau_v, tau_omega,
                                    d1, d2)
        return (v * casadi.cos(theta), v * casadi.sin(theta), omega, dv, domega)

    s = [state[i] for i in range(5)]
    h = 0.5 * dt_s
    k1 = rates(s[2], s[3], s[4])
    k2 = rates(s[2] + h * k1[2], s[3] + h * k1[3], s[4] + h * k1[4])
    k3 = rates(s[2] + h * k2[2], s[3] + h * k2[3], s[4] + h * k2[4])
    k4 = rates(s[2] + dt_s * k3[2], s[3] + dt_s * k3[3], s[4] + dt_s * k3[4])
    c = dt_s / 6.0
    after = casadi.vertcat(*(s[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                             for i in range(5)))
    return casadi.Function("rk4_period", [state, torques, noise], [after],
                           ["state", "torques", "noise"], ["next"])


def import_casadi(missing: str):
    """The casadi module; UserError(missing) (exit 2, one line) when the optimal extra is
    missing. missing: that line, naming what needs the extra (syntrack.optimal.EXTRA_MISSING,
    syntrack.nmpc.EXTRA_MISSING)."""
    try:
        import casadi
    except ImportError:
        raise UserError(missing) from None
    return casadi
