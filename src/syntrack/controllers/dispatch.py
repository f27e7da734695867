"""One control update for any controller kind: the simulator's single entry into controllers.

Every kind computes the pose error (12), the kinematic law (19) and V (17); torque controllers
then obtain v_c', omega_c' (analytic, erratum 6, or a one-step backward difference) and run
their inner loop. Adding a controller (numba only, three files): its module (class with its
gains and `inner_gains` declaration, kernel, kind code, a packed-column constant per slot from
`inner_gains.column`, and its registry record, controllers/registry.py), one branch here that
imports the module (which registers it) and calls its kernel with cp[C_...] of those columns,
and its tests. A code without a branch returns NaN torques: the run stops as diverged instead
of silently running another law.
"""

from __future__ import annotations

import math

from numba import njit

from syntrack.controllers.baselines import (
    C_CT_K_OMEGA,
    C_CT_K_V,
    C_PI_FEEDFORWARD,
    C_PI_KI_OMEGA,
    C_PI_KI_V,
    C_PI_KP_OMEGA,
    C_PI_KP_V,
    C_SMC_BOUNDARY_OMEGA,
    C_SMC_BOUNDARY_V,
    C_SMC_ETA_OMEGA,
    C_SMC_ETA_V,
    C_SMC_LAMBDA,
    CTRL_CASCADE_COMPUTED_TORQUE,
    CTRL_CASCADE_PI,
    CTRL_CASCADE_SMC,
    backstepping_accelerations,
    pi_torques,
    sliding_accelerations,
)
from syntrack.controllers.cascade import C_SYN_T_OMEGA, C_SYN_T_V
from syntrack.controllers.kinematic import CTRL_KINEMATIC, kinematic_law_rates_cs, outer_loop
from syntrack.controllers.layout import (
    C_DERIVATIVE,
    C_K_THETA,
    C_K_X,
    C_K_Y,
    C_MODEL,
    C_SHAPE,
    DERIVATIVE_ANALYTIC,
    S_HAS_PREV,
    S_PREV_OMEGA_C,
    S_PREV_V_C,
    S_SHAPED_INIT,
    S_SHAPED_OMEGA,
    S_SHAPED_V,
)
from syntrack.controllers.shaping import SH_ENABLED, shaped_command
from syntrack.controllers.synergetic import CTRL_CASCADE_SYNERGETIC, synergetic_accelerations
from syntrack.controllers.synergetic_bounded import (
    C_BND_LAMBDA_OMEGA,
    C_BND_LAMBDA_V,
    C_BND_OPTIONS,
    C_BND_T_OMEGA,
    C_BND_T_V,
    CTRL_CASCADE_SYNERGETIC_BOUNDED,
    bounded_torques,
    unpack_options,
)
from syntrack.controllers.synergetic_integral import (
    C_INT_ANTI_WINDUP,
    C_INT_LAMBDA_OMEGA,
    C_INT_LAMBDA_V,
    C_INT_T_OMEGA,
    C_INT_T_V,
    CTRL_CASCADE_SYNERGETIC_INTEGRAL,
    integral_torques,
)
from syntrack.models import inverse_dynamics, with_friction_feedforward
from syntrack.robot import P_ANGULAR_INERTIA, P_HALF_TRACK, P_LINEAR_INERTIA, P_WHEEL_RADIUS


@njit(cache=True, error_model="numpy")
def command_rates(cp, cs, dt_s, e_x, e_y, cos_e_theta, sin_e_theta, v_r, omega_r, dv_r,
                  domega_r, v, omega, v_c, omega_c):
    """(v_c', omega_c'): analytic through (16), or a backward difference (0 at the first step)."""
    if cp[C_DERIVATIVE] == DERIVATIVE_ANALYTIC:
        return kinematic_law_rates_cs(e_x, e_y, cos_e_theta, sin_e_theta, v_r, omega_r, dv_r,
                                      domega_r, v, omega, cp[C_K_X], cp[C_K_Y], cp[C_K_THETA])
    dv_c = 0.0
    domega_c = 0.0
    if cs[S_HAS_PREV] != 0.0:
        dv_c = (v_c - cs[S_PREV_V_C]) / dt_s
        domega_c = (omega_c - cs[S_PREV_OMEGA_C]) / dt_s
    cs[S_PREV_V_C] = v_c
    cs[S_PREV_OMEGA_C] = omega_c
    cs[S_HAS_PREV] = 1.0
    return dv_c, domega_c


@njit(cache=True, error_model="numpy")
def control_step(kind, cp, cs, dt_s, x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r,
                 x, y, theta, v, omega):
    """One control update at a sample of the reference and the state.

    cp: packed controller parameters (layout.py); cs: controller memory, shape (N_CTRL_STATE,),
    updated in place. Returns (e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, V); torques
    are the commanded ones (0 for the kinematic controller); an unknown kind returns NaN
    commands and torques.
    """
    k_x, k_y, k_theta = cp[C_K_X], cp[C_K_Y], cp[C_K_THETA]
    e_x, e_y, e_theta, cos_e, sin_e, v_c, omega_c, lyap = outer_loop(
        x, y, theta, x_r, y_r, theta_r, v_r, omega_r, k_x, k_y, k_theta, False)
    shaped = cp[C_SHAPE + SH_ENABLED] != 0.0
    dv_c = 0.0
    domega_c = 0.0
    if shaped:  # the inner loop tracks the shaped command and its exact rate
        if cs[S_SHAPED_INIT] == 0.0:
            cs[S_SHAPED_V], cs[S_SHAPED_OMEGA], cs[S_SHAPED_INIT] = v, omega, 1.0
        v_c, omega_c, dv_c, domega_c = shaped_command(cp[C_SHAPE:], cs[S_SHAPED_V:],
                                                      dt_s, v_c, omega_c)
    if kind == CTRL_KINEMATIC:
        return e_x, e_y, e_theta, v_c, omega_c, 0.0, 0.0, lyap
    model = cp[C_MODEL:C_SHAPE]
    plain_pi = kind == CTRL_CASCADE_PI and cp[C_PI_FEEDFORWARD] == 0.0  # needs no v_c', omega_c'
    if not shaped and not plain_pi:
        dv_c, domega_c = command_rates(cp, cs, dt_s, e_x, e_y, cos_e, sin_e, v_r, omega_r,
                                       dv_r, domega_r, v, omega, v_c, omega_c)
    if kind == CTRL_CASCADE_PI:  # inertial (and friction) feedforward unless plain
        r = model[P_WHEEL_RADIUS]
        ff_v = 0.0 if plain_pi else r * model[P_LINEAR_INERTIA] * dv_c
        ff_omega = 0.0 if plain_pi else r / model[P_HALF_TRACK] * model[P_ANGULAR_INERTIA] * (
            domega_c)
        if not plain_pi:  # and the model's wheel friction, as inverse_dynamics adds it
            ff_v, ff_omega = with_friction_feedforward(model, v, omega, ff_v, ff_omega)
        tau_v, tau_omega = pi_torques(model, cs, dt_s, v, omega, v_c, omega_c, cp[C_PI_KP_V],
                                      cp[C_PI_KP_OMEGA], cp[C_PI_KI_V], cp[C_PI_KI_OMEGA],
                                      ff_v, ff_omega)
        return e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap
    if kind == CTRL_CASCADE_SYNERGETIC_INTEGRAL:  # integral macro-variables
        tau_v, tau_omega = integral_torques(model, cs, dt_s, v, omega, v_c, omega_c, dv_c,
                                            domega_c, cp[C_INT_T_V], cp[C_INT_T_OMEGA],
                                            cp[C_INT_LAMBDA_V], cp[C_INT_LAMBDA_OMEGA],
                                            cp[C_INT_ANTI_WINDUP] != 0.0)
        return e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap
    if kind == CTRL_CASCADE_SYNERGETIC_BOUNDED:  # the same, with the bounded attractor
        anti_windup, rational = unpack_options(cp[C_BND_OPTIONS])
        tau_v, tau_omega = bounded_torques(model, cs, dt_s, v, omega, v_c, omega_c, dv_c,
                                           domega_c, cp[C_BND_T_V], cp[C_BND_T_OMEGA],
                                           cp[C_BND_LAMBDA_V], cp[C_BND_LAMBDA_OMEGA],
                                           anti_windup, rational)
        return e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap
    if kind == CTRL_CASCADE_SYNERGETIC:
        dv, domega = synergetic_accelerations(v, omega, v_c, omega_c, dv_c, domega_c,
                                              cp[C_SYN_T_V], cp[C_SYN_T_OMEGA])
    elif kind == CTRL_CASCADE_COMPUTED_TORQUE:
        dv, domega = backstepping_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, e_x,
                                                e_theta, cp[C_CT_K_V], cp[C_CT_K_OMEGA], k_theta)
    elif kind == CTRL_CASCADE_SMC:
        dv, domega = sliding_accelerations(v, omega, v_c, omega_c, dv_c, domega_c,
                                           cp[C_SMC_LAMBDA], cp[C_SMC_ETA_V], cp[C_SMC_ETA_OMEGA],
                                           cp[C_SMC_BOUNDARY_V], cp[C_SMC_BOUNDARY_OMEGA])
    else:  # a code without a branch: non-finite commands, so the run fails loudly on any plant
        return e_x, e_y, e_theta, math.nan, math.nan, math.nan, math.nan, lyap
    tau_v, tau_omega = inverse_dynamics(model, v, omega, dv, domega)
    return e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap
