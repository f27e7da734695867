"""The inner loop: the synergetic law (eq. 25, corrected by errata 3-4).

Macro-variables psi_v = v - v_c, psi_w = w - w_c (eq. 22) are driven along T psi' + psi = 0
(eq. 23) through the model (9) with d1 = d2 = 0:
    tau_v = R M_v (v_c' - psi_v / T_v) - R m_c d w^2
    tau_w = (R / l) M_w (w_c' - psi_w / T_w) + (R / l) m_c d v w
where R M_v = m R + 2 I_w / R and (R / l) M_w = R I / l + 2 l I_w / R.
"""

from __future__ import annotations

from numba import njit

from syntrack.models import inverse_dynamics

CTRL_CASCADE_SYNERGETIC = 1  # the kind code of this inner loop (cascade.CascadeSynergetic)


@njit(cache=True, error_model="numpy")
def synergetic_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, T_v_s, T_omega_s):
    """(v', omega') that put the macro-variables on T psi' + psi = 0 (eq. 23)."""
    return dv_c - (v - v_c) / T_v_s, domega_c - (omega - omega_c) / T_omega_s


@njit(cache=True, error_model="numpy")
def synergetic_torques(model, v, omega, v_c, omega_c, dv_c, domega_c, T_v_s, T_omega_s):
    """(tau_v, tau_omega) [N m] of eq. (25) corrected; `model` is the controller's packed robot."""
    dv, domega = synergetic_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, T_v_s,
                                          T_omega_s)
    return inverse_dynamics(model, v, omega, dv, domega)
