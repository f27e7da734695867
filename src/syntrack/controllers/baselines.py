"""Baseline inner loops for the same kinematic law (19), to compare the synergetic law against.

- `CascadePI`: a PI loop per channel, (v_c - v) -> tau_v and (w_c - w) -> tau_w, with
  inertial feedforward of v_c', w_c' and back-calculation anti-windup against the model's
  wheel-torque limit (what most robots run).
- `CascadeComputedTorque`: feedback linearisation through the model with the backstepping
  cross terms of Fierro & Lewis (1997): v' = v_c' - K_v psi_v + e_x,
  w' = w_c' - K_w psi_w + k_theta sin e_theta, so that W = V + (psi_v^2 + psi_w^2) / 2 has
  W' = -k_x e_x^2 - k_y sin^2 e_theta - K_v psi_v^2 - K_w psi_w^2 on the model.
- `CascadeSMC`: sliding surfaces s = psi with the reaching law s' = -lam s - eta sat(s / phi)
  (a boundary layer of width phi against chattering), through the model.

Tuning rule (docs/baselines.md): the same small-signal inner-loop bandwidth as the paper's
T = 0.1 s, 10 rad/s, for every controller; SMC adds a switching gain of 1.5x the paper's
disturbance bound; PI's integral corner is a quarter of its bandwidth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from syntrack.constraints import FLAG, ruled
from syntrack.controllers.cascade import DERIVATIVE, TorqueController, pack_controller
from syntrack.controllers.layout import PAPER_INNER_BANDWIDTH_RAD_S, S_INT_OMEGA, S_INT_V
from syntrack.controllers.registry import ControllerKind, InnerGains, gain, register
from syntrack.errors import UserError
from syntrack.models import body_torques, saturate, wheel_torques
from syntrack.robot import P_MAX_WHEEL_TORQUE

CTRL_CASCADE_PI = 2  # PI velocity loops with anti-windup
CTRL_CASCADE_COMPUTED_TORQUE = 3  # backstepping computed torque (Fierro & Lewis)
CTRL_CASCADE_SMC = 4  # sliding mode with a boundary layer
BANDWIDTH_RAD_S = PAPER_INNER_BANDWIDTH_RAD_S  # the tuning rule: the paper's bandwidth


@njit(cache=True, error_model="numpy")
def pi_torques(model, cs, dt_s, v, omega, v_c, omega_c, kp_v, kp_omega, ki_v, ki_omega,
               ff_v, ff_omega):
    """(tau_v, tau_omega) of the PI loops plus feedforward torques (ff_v, ff_omega) [N m];
    the integrators in cs[S_INT_*] advance by one step.

    Anti-windup by back-calculation with tracking time T_t = kp / ki: the integrator also
    integrates (applied - commanded) / T_t, where "applied" clips each wheel to the model's limit.
    """
    e_v = v_c - v
    e_omega = omega_c - omega
    tau_v = ff_v + kp_v * e_v + cs[S_INT_V]
    tau_omega = ff_omega + kp_omega * e_omega + cs[S_INT_OMEGA]
    right, left = wheel_torques(tau_v, tau_omega)
    limit = model[P_MAX_WHEEL_TORQUE]
    sat_v, sat_omega = body_torques(saturate(right, limit), saturate(left, limit))
    cs[S_INT_V] += dt_s * (ki_v * e_v + (sat_v - tau_v) * ki_v / kp_v)
    cs[S_INT_OMEGA] += dt_s * (ki_omega * e_omega + (sat_omega - tau_omega) * ki_omega / kp_omega)
    return tau_v, tau_omega


@njit(cache=True, error_model="numpy")
def backstepping_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, e_x, e_theta,
                               K_v, K_omega, k_theta):
    """(v', omega') of the backstepping computed-torque loop."""
    return (dv_c - K_v * (v - v_c) + e_x,
            domega_c - K_omega * (omega - omega_c) + k_theta * math.sin(e_theta))


@njit(cache=True, error_model="numpy")
def sliding_accelerations(v, omega, v_c, omega_c, dv_c, domega_c, lam, eta_v, eta_omega,
                          phi_v, phi_omega):
    """(v', omega') of the sliding-mode loop: s' = -lam s - eta sat(s / phi), s = psi."""
    s_v = v - v_c
    s_omega = omega - omega_c
    return (dv_c - lam * s_v - eta_v * saturate(s_v / phi_v, 1.0),
            domega_c - lam * s_omega - eta_omega * saturate(s_omega / phi_omega, 1.0))


@dataclass(frozen=True, kw_only=True)
class CascadePI(TorqueController):
    """Law (19) with PI velocity loops; gains from `bandwidth_rad_s` and the model's inertia.

    kp_v = R M_v bw [N m s/m], kp_w = (R / l) M_w bw [N m s/rad], ki = kp bw integral_ratio.
    With `feedforward` (default) the loops add the inertial torques R M_v v_c' and
    (R / l) M_w w_c' (no Coriolis terms: the integrators take those). Without it, the paper's
    lightly damped kinematic loop (k_y / k_theta = 1, v_r^2 / k_theta up to 80 s^-2) meets the
    PI's lag and oscillates (docs/baselines.md).
    """

    bandwidth_rad_s: float = gain(BANDWIDTH_RAD_S, "rad/s")
    integral_ratio: float = gain(0.25, "1")
    feedforward: bool = ruled(True, FLAG)
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_PI
    inner_gains = InnerGains(("kp_v", "kp_omega", "ki_v", "ki_omega", "feedforward"),
                             c_kind="SYN_KIND_PI", c_struct="pi", integers=("feedforward",))

    def __post_init__(self):
        super().__post_init__()
        if self.derivative == "finite-difference" and not self.feedforward:
            raise UserError("controller.derivative: 'finite-difference' has no effect with "
                            "controller.feedforward = false (plain PI loops use no v_c', "
                            "omega_c')")

    def gains(self) -> tuple[float, float, float, float]:
        """(kp_v, kp_omega, ki_v, ki_omega)."""
        m, bw = self.model, self.bandwidth_rad_s
        kp_v = m.wheel_radius_m * m.linear_inertia_kg * bw
        kp_omega = m.wheel_radius_m / m.half_track_m * m.angular_inertia_kgm2 * bw
        ki = bw * self.integral_ratio
        return kp_v, kp_omega, kp_v * ki, kp_omega * ki

    def pack(self) -> np.ndarray:
        kp_v, kp_omega, ki_v, ki_omega = self.gains()
        return pack_controller(self, kp_v=kp_v, kp_omega=kp_omega, ki_v=ki_v, ki_omega=ki_omega,
                               feedforward=float(self.feedforward))


@dataclass(frozen=True, kw_only=True)
class CascadeComputedTorque(TorqueController):
    """Law (19) with the backstepping computed-torque inner loop (gains K_v, K_w [1/s])."""

    K_v_rad_s: float = gain(BANDWIDTH_RAD_S, "rad/s")
    K_omega_rad_s: float = gain(BANDWIDTH_RAD_S, "rad/s")
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_COMPUTED_TORQUE
    inner_gains = InnerGains(("K_v_rad_s", "K_omega_rad_s"), c_kind="SYN_KIND_COMPUTED_TORQUE",
                             c_struct="computed_torque")


@dataclass(frozen=True, kw_only=True)
class CascadeSMC(TorqueController):
    """Law (19) with a sliding-mode inner loop through the model.

    lambda_rad_s: the reaching law's linear gain; eta_v_m_s2, eta_omega_rad_s2: switching
    gains (default 1.5x the paper's disturbance bound 3 N / M_v and 3 N m / M_w);
    boundary_v_m_s, boundary_omega_rad_s: boundary-layer widths.
    """

    lambda_rad_s: float = gain(BANDWIDTH_RAD_S, "rad/s")
    eta_v_m_s2: float = gain(0.16, "m/s^2")
    eta_omega_rad_s2: float = gain(5.4, "rad/s^2")
    boundary_v_m_s: float = gain(0.02, "m/s")
    boundary_omega_rad_s: float = gain(0.5, "rad/s")
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_SMC
    inner_gains = InnerGains(("lambda_rad_s", "eta_v_m_s2", "eta_omega_rad_s2", "boundary_v_m_s",
                              "boundary_omega_rad_s"), c_kind="SYN_KIND_SMC", c_struct="smc")


# the packed columns of the inner gains (dispatch.py)
C_PI_KP_V, C_PI_KP_OMEGA, C_PI_KI_V, C_PI_KI_OMEGA, C_PI_FEEDFORWARD = (
    CascadePI.inner_gains.column(n) for n in ("kp_v", "kp_omega", "ki_v", "ki_omega",
                                              "feedforward"))
C_CT_K_V = CascadeComputedTorque.inner_gains.column("K_v_rad_s")
C_CT_K_OMEGA = CascadeComputedTorque.inner_gains.column("K_omega_rad_s")
C_SMC_LAMBDA, C_SMC_ETA_V, C_SMC_ETA_OMEGA, C_SMC_BOUNDARY_V, C_SMC_BOUNDARY_OMEGA = (
    CascadeSMC.inner_gains.column(n) for n in ("lambda_rad_s", "eta_v_m_s2", "eta_omega_rad_s2",
                                               "boundary_v_m_s", "boundary_omega_rad_s"))


PI = register(ControllerKind("cascade-pi", CTRL_CASCADE_PI, CascadePI, "PI velocity loops.",
                             compare_name="cascade-pi", compare_rank=10))
COMPUTED_TORQUE = register(ControllerKind(
    "cascade-computed-torque", CTRL_CASCADE_COMPUTED_TORQUE, CascadeComputedTorque,
    "Backstepping computed torque.", compare_name="cascade-computed-torque", compare_rank=20))
SMC = register(ControllerKind("cascade-smc", CTRL_CASCADE_SMC, CascadeSMC, "Sliding mode.",
                              compare_name="cascade-smc", compare_rank=30))
