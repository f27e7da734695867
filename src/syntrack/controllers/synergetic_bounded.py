"""The synergetic inner loop with a bounded attractor (docs/synergetic-extensions.md §2).

The integral macro-variables psi = e + lam z (synergetic_integral.py) are driven through the
model (9), d = 0, by torques tau = tau0 - (feedback), with tau0 the inverse dynamics of
a_v = v_c' - lam_v e_v, a_w = w_c' - lam_w e_w (the feedforward: what the attractor fixes
whatever psi; a = v_c', w_c' while z is frozen). The linear attractor T psi' + psi = 0 would
add -g psi, g_v = R M_v / T_v, g_w = (R / l) M_w / T_w; on the wheels that is -chi with the
wheel macro-variables [N m]
    chi_R = (g_v psi_v + g_w psi_w) / 2,   chi_L = (g_v psi_v - g_w psi_w) / 2.
The bounded law applies -phi(chi) instead, per wheel,
    phi(chi) = room tanh(chi / room)   or, softer,   phi(chi) = room chi / (room + |chi|)
(`attractor` = "tanh", the default, or "rational"), room the distance from the wheel's
feedforward to its limit on the side the feedback pushes (at least MIN_FEEDBACK_SHARE of the
limit): the commanded wheel torque stays inside the limit
whenever the feedforward does. With T_v = T_w = T each wheel obeys T chi' + phi(chi) = 0;
for any T, W = (g_v^2 T_v psi_v^2 + g_w^2 T_w psi_w^2) / 2 has W' = -2 sum chi phi(chi) < 0.

Anti-windup by conditional integration: the integrators run only while the linear law (the
integral kind's) fits the limit; otherwise z' = 0 and the feedforward drops lam e. With no
limit in the model (inf) the law is the integral kind's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.constraints import FLAG, OneOf, ruled
from syntrack.controllers.cascade import DERIVATIVE, TorqueController, pack_controller
from syntrack.controllers.registry import (
    ControllerKind,
    InnerGains,
    PackedOptions,
    gain,
    register,
)
from syntrack.controllers.synergetic_integral import (
    INTEGRAL_RATIO,
    INTEGRAL_SLOTS,
    S_Z_OMEGA,
    S_Z_V,
    fits,
    integral_accelerations,
    integral_gains,
    integral_macro_variables,
    integral_torques,
)
from syntrack.models import body_torques, inverse_dynamics, wheel_torques
from syntrack.robot import (
    P_ANGULAR_INERTIA,
    P_HALF_TRACK,
    P_LINEAR_INERTIA,
    P_MAX_WHEEL_TORQUE,
    P_WHEEL_RADIUS,
)

CTRL_CASCADE_SYNERGETIC_BOUNDED = 6
ATTRACTORS = {"tanh": 0, "rational": 1}  # phi's shape; packed with anti-windup in one gain
MIN_FEEDBACK_SHARE = 0.1  # of the limit: a wheel's least room for feedback


@njit(cache=True, error_model="numpy")
def feedback_gains(model, T_v_s, T_omega_s):
    """(g_v, g_w): the linear feedback torque per unit of psi, R M_v / T_v [N s] and
    (R / l) M_w / T_w [N m s]."""
    r = model[P_WHEEL_RADIUS]
    return (r * model[P_LINEAR_INERTIA] / T_v_s,
            r / model[P_HALF_TRACK] * model[P_ANGULAR_INERTIA] / T_omega_s)


def pack_options(anti_windup: bool, attractor: str) -> float:
    """The bounded kind's last packed slot, `options`: anti-windup (1) plus 2 x the attractor's
    code (OPTIONS: the C library unpacks it into two members)."""
    return float(anti_windup) + 2.0 * ATTRACTORS[attractor]


@njit(cache=True, error_model="numpy")
def unpack_options(code):
    """(anti_windup, rational) from pack_options's code (rational: the attractor's code)."""
    return code == 1.0 or code == 3.0, code >= 2.0


OPTIONS = PackedOptions("options", ("anti_windup", "attractor"), unpack_options)


@njit(cache=True, error_model="numpy")
def bounded_feedback(ff_wheel_Nm, chi_Nm, limit_Nm, rational):
    """phi(chi) [N m] for one wheel, room tanh(chi / room) or room chi / (room + |chi|): the
    wheel's torque is ff - phi, and room is how far ff is from the limit on the side -chi
    pushes (at least MIN_FEEDBACK_SHARE of the limit, where the feedforward leaves less)."""
    room = limit_Nm + ff_wheel_Nm if chi_Nm > 0.0 else limit_Nm - ff_wheel_Nm
    room = max(room, MIN_FEEDBACK_SHARE * limit_Nm)
    if rational:
        return room * chi_Nm / (room + abs(chi_Nm))
    return room * math.tanh(chi_Nm / room)


@njit(cache=True, error_model="numpy")
def bounded_torques(model, cs, dt_s, v, omega, v_c, omega_c, dv_c, domega_c, T_v_s, T_omega_s,
                    lam_v, lam_omega, anti_windup, rational):
    """(tau_v, tau_w) [N m] of the bounded law; the integrators cs[S_Z_*] advance one step
    unless anti-windup stops them. With no wheel-torque limit in the model: the integral law."""
    limit = model[P_MAX_WHEEL_TORQUE]
    if limit == math.inf:
        return integral_torques(model, cs, dt_s, v, omega, v_c, omega_c, dv_c, domega_c,
                                T_v_s, T_omega_s, lam_v, lam_omega, anti_windup)
    e_v, e_omega, psi_v, psi_omega = integral_macro_variables(cs, v, omega, v_c, omega_c,
                                                              lam_v, lam_omega)
    g_v, g_omega = feedback_gains(model, T_v_s, T_omega_s)
    chi_right, chi_left = wheel_torques(g_v * psi_v, g_omega * psi_omega)
    a_v, a_omega = integral_accelerations(e_v, e_omega, 0.0, 0.0, dv_c, domega_c, T_v_s,
                                          T_omega_s, lam_v, lam_omega, True)
    ff_v, ff_omega = inverse_dynamics(model, v, omega, a_v, a_omega)
    integrating = not anti_windup or fits(ff_v - g_v * psi_v, ff_omega - g_omega * psi_omega,
                                          limit)
    if not integrating:
        ff_v, ff_omega = inverse_dynamics(model, v, omega, dv_c, domega_c)
    else:
        cs[S_Z_V] += dt_s * e_v
        cs[S_Z_OMEGA] += dt_s * e_omega
    ff_right, ff_left = wheel_torques(ff_v, ff_omega)
    return body_torques(ff_right - bounded_feedback(ff_right, chi_right, limit, rational),
                        ff_left - bounded_feedback(ff_left, chi_left, limit, rational))


@dataclass(frozen=True, kw_only=True)
class CascadeSynergeticBounded(TorqueController):
    """Law (19) -> synergetic inner loop on psi = e + lam integral(e) with a bounded attractor:
    each wheel's feedback phi bounded by the room its limit leaves after the feedforward.

    Gains as CascadeSynergeticIntegral's; the bound comes from model.max_wheel_torque_Nm
    (with none, the law is the integral kind's); anti_windup: conditional integration;
    attractor: phi's shape, "tanh" or "rational".
    """

    T_v_s: float = gain(0.1, "s")
    T_omega_s: float = gain(0.1, "s")
    integral_ratio: float = gain(INTEGRAL_RATIO, "1")
    anti_windup: bool = ruled(True, FLAG)
    attractor: str = ruled("tanh", OneOf(tuple(ATTRACTORS)))
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_SYNERGETIC_BOUNDED
    inner_gains = InnerGains((*INTEGRAL_SLOTS, OPTIONS.slot),
                             c_kind="SYN_KIND_SYNERGETIC_BOUNDED",
                             c_struct="synergetic_integral", options=OPTIONS)

    def pack(self) -> np.ndarray:
        return pack_controller(self, **integral_gains(self),
                               options=pack_options(self.anti_windup, self.attractor))


# the packed columns of the inner gains (dispatch.py)
C_BND_T_V, C_BND_T_OMEGA, C_BND_LAMBDA_V, C_BND_LAMBDA_OMEGA, C_BND_OPTIONS = (
    CascadeSynergeticBounded.inner_gains.column(n) for n in (*INTEGRAL_SLOTS, OPTIONS.slot))


BOUNDED = register(ControllerKind(
    "cascade-synergetic-bounded", CTRL_CASCADE_SYNERGETIC_BOUNDED, CascadeSynergeticBounded,
    "Bounded synergetic attractor with integral action (docs/synergetic-extensions.md).",
    compare_name="cascade-synergetic-bounded", compare_rank=70))
