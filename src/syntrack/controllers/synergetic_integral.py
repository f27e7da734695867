"""The synergetic inner loop with integral macro-variables (docs/synergetic-extensions.md §1).

With e_v = v - v_c, e_w = w - w_c and the integrators z_v' = e_v, z_w' = e_w (controller
memory), the macro-variables psi = e + lam z are driven along T psi' + psi = 0 through the model
(9) with d = 0:
    v' = v_c' - lam_v e_v - psi_v / T_v,   w' = w_c' - lam_w e_w - psi_w / T_w
A constant disturbance then settles with psi constant and e = 0: z holds the disturbance.

Anti-windup by conditional integration: when the wheel torques this law commands exceed the
model's per-wheel limit, the integrators stop for the step (z' = 0) and the law drops the
lam e term, so T psi' + psi = 0 still holds for the commanded accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.constraints import FLAG, ruled
from syntrack.controllers.cascade import DERIVATIVE, TorqueController, pack_controller
from syntrack.controllers.layout import S_INT_OMEGA, S_INT_V
from syntrack.controllers.registry import ControllerKind, InnerGains, gain, register
from syntrack.models import inverse_dynamics
from syntrack.robot import P_MAX_WHEEL_TORQUE

CTRL_CASCADE_SYNERGETIC_INTEGRAL = 5
# z_v [m], z_w [rad]: PI's integrator slots (a controller is one kind, so they are free here)
S_Z_V, S_Z_OMEGA = S_INT_V, S_INT_OMEGA
INTEGRAL_RATIO = 2.0  # lam T: the integral mode twice as fast as the attractor (docs)


@njit(cache=True, error_model="numpy")
def integral_macro_variables(cs, v, omega, v_c, omega_c, lam_v, lam_omega):
    """(e_v, e_w, psi_v, psi_w): velocity errors and psi = e + lam z, z from cs[S_Z_*]."""
    e_v = v - v_c
    e_omega = omega - omega_c
    return e_v, e_omega, e_v + lam_v * cs[S_Z_V], e_omega + lam_omega * cs[S_Z_OMEGA]


@njit(cache=True, error_model="numpy")
def integral_accelerations(e_v, e_omega, psi_v, psi_omega, dv_c, domega_c, T_v_s, T_omega_s,
                           lam_v, lam_omega, integrating):
    """(v', w') that put psi on T psi' + psi = 0, with z' = e (integrating) or z' = 0."""
    if integrating:
        return (dv_c - lam_v * e_v - psi_v / T_v_s,
                domega_c - lam_omega * e_omega - psi_omega / T_omega_s)
    return dv_c - psi_v / T_v_s, domega_c - psi_omega / T_omega_s


@njit(cache=True, error_model="numpy")
def fits(tau_v, tau_omega, limit):
    """Whether both wheel torques of (tau_v, tau_w) are within +-limit [N m]."""
    return abs(tau_v) + abs(tau_omega) <= 2.0 * limit  # max(|tau_R|, |tau_L|) <= limit


@njit(cache=True, error_model="numpy")
def integral_torques(model, cs, dt_s, v, omega, v_c, omega_c, dv_c, domega_c, T_v_s, T_omega_s,
                     lam_v, lam_omega, anti_windup):
    """(tau_v, tau_w) [N m] of the integral law; the integrators cs[S_Z_*] advance one step
    (explicit Euler over dt_s) unless anti-windup stops them."""
    e_v, e_omega, psi_v, psi_omega = integral_macro_variables(cs, v, omega, v_c, omega_c,
                                                              lam_v, lam_omega)
    dv, domega = integral_accelerations(e_v, e_omega, psi_v, psi_omega, dv_c, domega_c, T_v_s,
                                        T_omega_s, lam_v, lam_omega, True)
    tau_v, tau_omega = inverse_dynamics(model, v, omega, dv, domega)
    if anti_windup and not fits(tau_v, tau_omega, model[P_MAX_WHEEL_TORQUE]):
        dv, domega = integral_accelerations(e_v, e_omega, psi_v, psi_omega, dv_c, domega_c,
                                            T_v_s, T_omega_s, lam_v, lam_omega, False)
        return inverse_dynamics(model, v, omega, dv, domega)
    cs[S_Z_V] += dt_s * e_v
    cs[S_Z_OMEGA] += dt_s * e_omega
    return tau_v, tau_omega


# the packed gains of the integral-macro-variable kinds (this one's and the bounded kind's), then
# each kind's last slot
INTEGRAL_SLOTS = ("T_v_s", "T_omega_s", "lambda_v_rad_s", "lambda_omega_rad_s")


def integral_gains(ctrl) -> dict[str, float]:
    """INTEGRAL_SLOTS' values: T_v, T_w [s] and lam = integral_ratio / T [1/s]."""
    return {"T_v_s": ctrl.T_v_s, "T_omega_s": ctrl.T_omega_s,
            "lambda_v_rad_s": ctrl.integral_ratio / ctrl.T_v_s,
            "lambda_omega_rad_s": ctrl.integral_ratio / ctrl.T_omega_s}


@dataclass(frozen=True, kw_only=True)
class CascadeSynergeticIntegral(TorqueController):
    """Law (19) -> synergetic inner loop on psi = e + lam integral(e), T psi' + psi = 0.

    T_v_s, T_omega_s [s]: the attractor's time constants (the paper's); integral_ratio [1]:
    lam T, so lam_v = integral_ratio / T_v_s [1/s]; anti_windup: conditional integration
    against the model's wheel-torque limit.
    """

    T_v_s: float = gain(0.1, "s")
    T_omega_s: float = gain(0.1, "s")
    integral_ratio: float = gain(INTEGRAL_RATIO, "1")
    anti_windup: bool = ruled(True, FLAG)
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_SYNERGETIC_INTEGRAL
    inner_gains = InnerGains((*INTEGRAL_SLOTS, "anti_windup"),
                             c_kind="SYN_KIND_SYNERGETIC_INTEGRAL",
                             c_struct="synergetic_integral", integers=("anti_windup",))

    def pack(self) -> np.ndarray:
        return pack_controller(self, **integral_gains(self), anti_windup=float(self.anti_windup))


# the packed columns of the inner gains (dispatch.py)
C_INT_T_V, C_INT_T_OMEGA, C_INT_LAMBDA_V, C_INT_LAMBDA_OMEGA, C_INT_ANTI_WINDUP = (
    CascadeSynergeticIntegral.inner_gains.column(n) for n in (*INTEGRAL_SLOTS, "anti_windup"))


INTEGRAL = register(ControllerKind(
    "cascade-synergetic-integral", CTRL_CASCADE_SYNERGETIC_INTEGRAL, CascadeSynergeticIntegral,
    "Synergetic inner loop with integral macro-variables (docs/synergetic-extensions.md).",
    compare_name="cascade-synergetic-integral", compare_rank=60))
