"""Plant models: the kinematic unicycle (eqs. 4-7 corrected) and the dynamic model (eq. 9).

Wheel friction (RobotParams.viscous_Nm_s_rad = b, coulomb_Nm = c): each wheel's torque loses
b phi' + c sign(phi'), phi' = (v +- l omega) / R its speed (sign(0) = 0); with b = c = 0 the
terms are skipped, so a frictionless robot computes exactly what it did before they existed.
A controller's model compensates its believed friction (friction_feedforward): the same
torque at the measured speed, the sign smoothed to tanh(phi' / COULOMB_SMOOTHING_RAD_S).

State order everywhere: (x [m], y [m], theta [rad], v [m/s], omega [rad/s]), with (x, y) the
axle midpoint A. All kernels are scalar numba functions returning tuples, so one robot and a
batch (looped in compiled code) share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from syntrack.poly_trig import sincos
from syntrack.robot import (
    P_ANGULAR_INERTIA,
    P_CHASSIS_MASS,
    P_COM_OFFSET,
    P_COULOMB,
    P_HALF_TRACK,
    P_LINEAR_INERTIA,
    P_VISCOUS,
    P_WHEEL_RADIUS,
    RobotParams,
)

PLANT_KINEMATIC = 0  # velocity commands tracked ideally: v = v_c, omega = omega_c over each step
PLANT_DYNAMIC = 1  # torque input through eq. (9)
PLANT_MUJOCO = 2  # a MuJoCo physics model of the robot, stepped from Python (mujoco_plant.py)
COMPILED_PLANTS = (PLANT_KINEMATIC, PLANT_DYNAMIC)  # the kinds step_compiled_plant steps

INTEGRATOR_EULER = 0
INTEGRATOR_RK4 = 1
INTEGRATORS = {"euler": INTEGRATOR_EULER, "rk4": INTEGRATOR_RK4}
# The controller's smooth sign of a wheel speed phi' [rad/s]: tanh(phi' / this), so that the
# Coulomb feedforward does not chatter at rest; 1.0 exactly from |phi'| > 1.91 rad/s (in
# double), 0.1 rad/s being a rim speed of 1 cm/s on a 0.1 m wheel. The C library's is
# generated from it (SYN_COULOMB_SMOOTHING_RAD_S, deploy/c_tables.py).
COULOMB_SMOOTHING_RAD_S = 0.1


@njit(cache=True, error_model="numpy")
def wheel_to_body(phidot_right_rad_s, phidot_left_rad_s, wheel_radius_m, half_track_m):
    """Wheel speeds -> (v [m/s], omega [rad/s]), eqs. (5)-(6)."""
    v = 0.5 * wheel_radius_m * (phidot_right_rad_s + phidot_left_rad_s)
    omega = 0.5 * wheel_radius_m * (phidot_right_rad_s - phidot_left_rad_s) / half_track_m
    return v, omega


@njit(cache=True, error_model="numpy")
def body_to_wheel(v_m_s, omega_rad_s, wheel_radius_m, half_track_m):
    """(v, omega) -> wheel speeds (right, left) [rad/s]: the inverse of eq. (6)."""
    right = (v_m_s + half_track_m * omega_rad_s) / wheel_radius_m
    left = (v_m_s - half_track_m * omega_rad_s) / wheel_radius_m
    return right, left


@njit(cache=True, error_model="numpy", inline="always")
def wheel_speeds_of(v_m_s, omega_rad_s, half_track_m, inv_wheel_radius):
    """The true wheel speeds (right, left) [rad/s] of a plant's state, body_to_wheel with 1 / R
    given (inv_wheel_radius [1/m]): what every compiled plant's loop logs and its actuators see."""
    return ((v_m_s + half_track_m * omega_rad_s) * inv_wheel_radius,
            (v_m_s - half_track_m * omega_rad_s) * inv_wheel_radius)


@njit(cache=True, error_model="numpy", inline="always")
def wheel_angles_after(phi_right_rad, phi_left_rad, travel_m, turn_rad, half_track_m,
                       inv_wheel_radius):
    """The wheel angles (right, left) [rad] after a plant step that travelled travel_m [m] (its
    integral of v) and turned turn_rad [rad] (its change of theta, the integral of omega):
    each wheel's speed, eqs. (5)-(6), integrated by the plant's own integrator."""
    arc = half_track_m * turn_rad
    return (phi_right_rad + (travel_m + arc) * inv_wheel_radius,
            phi_left_rad + (travel_m - arc) * inv_wheel_radius)


@njit(cache=True, error_model="numpy")
def wheel_torques(tau_v, tau_omega):
    """(tau_v, tau_omega) -> (tau_R, tau_L) [N m]: tau_v = tau_R + tau_L, tau_w = tau_R - tau_L."""
    return 0.5 * (tau_v + tau_omega), 0.5 * (tau_v - tau_omega)


@njit(cache=True, error_model="numpy")
def body_torques(tau_right_Nm, tau_left_Nm):
    """(tau_R, tau_L) -> (tau_v, tau_omega) [N m], as defined under eq. (9)."""
    return tau_right_Nm + tau_left_Nm, tau_right_Nm - tau_left_Nm


@njit(cache=True, error_model="numpy")
def saturate(value, limit):
    """Clip value to [-limit, limit]; limit = inf leaves it unchanged."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@njit(cache=True, error_model="numpy")
def wheel_friction_of(b, c, r, l_over_r, v, omega):
    """The plant's wheel friction as body torques (f_v, f_omega) [N m]: each wheel's
    b phi' + c sign(phi') (sign(0) = 0), phi' = v / R +- (l / R) omega, summed (v channel) and
    differenced (omega channel) as tau_v and tau_omega are."""
    right = v / r + l_over_r * omega
    left = v / r - l_over_r * omega
    f_right = b * right + (c if right > 0.0 else -c if right < 0.0 else 0.0)
    f_left = b * left + (c if left > 0.0 else -c if left < 0.0 else 0.0)
    return f_right + f_left, f_right - f_left


@njit(cache=True, error_model="numpy")
def friction_feedforward(p, v, omega):
    """(f_v, f_omega) [N m]: the friction torques a packed RobotParams `p` (a controller's
    model) believes in at the measured (v, omega), each wheel's b phi' + c tanh(phi' /
    COULOMB_SMOOTHING_RAD_S), phi' from body_to_wheel with the model's R and l."""
    right, left = body_to_wheel(v, omega, p[P_WHEEL_RADIUS], p[P_HALF_TRACK])
    b, c = p[P_VISCOUS], p[P_COULOMB]
    f_right = b * right + c * math.tanh(right / COULOMB_SMOOTHING_RAD_S)
    f_left = b * left + c * math.tanh(left / COULOMB_SMOOTHING_RAD_S)
    return f_right + f_left, f_right - f_left


@njit(cache=True, error_model="numpy")
def with_friction_feedforward(p, v, omega, tau_v, tau_omega):
    """(tau_v, tau_omega) [N m] plus friction_feedforward; unchanged (the same bits) where the
    model has no friction."""
    if p[P_VISCOUS] == 0.0 and p[P_COULOMB] == 0.0:
        return tau_v, tau_omega
    f_v, f_omega = friction_feedforward(p, v, omega)
    return tau_v + f_v, tau_omega + f_omega


@njit(cache=True, error_model="numpy")
def unicycle_rates(theta, v, omega):
    """(x', y', theta') of the unicycle, eq. (4) corrected: v cos th, v sin th, w."""
    return v * math.cos(theta), v * math.sin(theta), omega


@njit(cache=True, error_model="numpy")
def dynamic_accelerations(p, v, omega, tau_v, tau_omega, d1_N, d2_Nm):
    """(v' [m/s^2], omega' [rad/s^2]) of eq. (9) corrected; p is a packed RobotParams.

    M_v v' - m_c d w^2 + d1 = (tau_v - f_v) / R
    M_w w' + m_c d v w + d2 = (l / R) (tau_w - f_w)
    with (f_v, f_w) the wheel friction (wheel_friction_of), 0 without.
    """
    mcd, r, l_over_r, m_v, m_w = model_terms(p)
    return dynamic_friction_accelerations_of(mcd, r, l_over_r, m_v, m_w, p[P_VISCOUS],
                                             p[P_COULOMB], v, omega, tau_v, tau_omega, d1_N,
                                             d2_Nm)


@njit(cache=True, error_model="numpy")
def model_terms(p):
    """(m_c d [kg m], R [m], l / R, M_v [kg], M_w [kg m^2]) of a packed RobotParams: what the
    *_of kernels take, scalars, so that the SIMD lanes (lanes.py) need no array per robot."""
    r = p[P_WHEEL_RADIUS]
    return (p[P_CHASSIS_MASS] * p[P_COM_OFFSET], r, p[P_HALF_TRACK] / r, p[P_LINEAR_INERTIA],
            p[P_ANGULAR_INERTIA])


@njit(cache=True, error_model="numpy")
def dynamic_accelerations_of(mcd, r, l_over_r, m_v, m_w, v, omega, tau_v, tau_omega, d1_N,
                             d2_Nm):
    """dynamic_accelerations on the model_terms."""
    dv = (tau_v / r + mcd * omega * omega - d1_N) / m_v
    domega = (l_over_r * tau_omega - mcd * v * omega - d2_Nm) / m_w
    return dv, domega


@njit(cache=True, error_model="numpy", forceinline=True)
def dynamic_friction_accelerations_of(mcd, r, l_over_r, m_v, m_w, b, c, v, omega, tau_v,
                                      tau_omega, d1_N, d2_Nm):
    """dynamic_accelerations_of with the wheel friction b [N m s/rad], c [N m] taken off the
    torques (skipped where both are 0)."""
    if b != 0.0 or c != 0.0:
        f_v, f_omega = wheel_friction_of(b, c, r, l_over_r, v, omega)
        tau_v = tau_v - f_v
        tau_omega = tau_omega - f_omega
    return dynamic_accelerations_of(mcd, r, l_over_r, m_v, m_w, v, omega, tau_v, tau_omega,
                                    d1_N, d2_Nm)


@njit(cache=True, error_model="numpy")
def inverse_dynamics(p, v, omega, dv, domega):
    """(tau_v, tau_omega) [N m] that give accelerations (dv, domega) in eq. (9) with d = 0,
    the model's wheel friction compensated (with_friction_feedforward, at this v, omega)."""
    mcd, r, l_over_r, m_v, m_w = model_terms(p)
    tau_v, tau_omega = inverse_dynamics_of(mcd, r, r / p[P_HALF_TRACK], m_v, m_w, v, omega,
                                           dv, domega)
    return with_friction_feedforward(p, v, omega, tau_v, tau_omega)


@njit(cache=True, error_model="numpy")
def inverse_dynamics_of(mcd, r, r_over_l, m_v, m_w, v, omega, dv, domega):
    """inverse_dynamics on the model_terms (with R / l in place of l / R), no friction."""
    tau_v = r * m_v * dv - r * mcd * omega * omega
    tau_omega = r_over_l * m_w * domega + r_over_l * mcd * v * omega
    return tau_v, tau_omega


@njit(cache=True, error_model="numpy")
def dynamic_rates(p, s0, s1, s2, s3, s4, tau_v, tau_omega, d1_N, d2_Nm):
    """Time derivative of the state (x, y, theta, v, omega) under held torques and disturbances."""
    dx, dy, dth = unicycle_rates(s2, s3, s4)
    dv, dw = dynamic_accelerations(p, s3, s4, tau_v, tau_omega, d1_N, d2_Nm)
    return dx, dy, dth, dv, dw


@njit(cache=True, error_model="numpy", forceinline=True)
def _dynamic_rates_of(mcd, r, l_over_r, m_v, m_w, b, c, s2, s3, s4, tau_v, tau_omega, d1_N,
                      d2_Nm, poly):
    sin_th, cos_th = sincos(s2, poly)
    dv, dw = dynamic_friction_accelerations_of(mcd, r, l_over_r, m_v, m_w, b, c, s3, s4, tau_v,
                                               tau_omega, d1_N, d2_Nm)
    return s3 * cos_th, s3 * sin_th, s4, dv, dw


@njit(cache=True, error_model="numpy")
def step_dynamic_travel(p, s0, s1, s2, s3, s4, tau_v, tau_omega, d1_N, d2_Nm, dt_s, integrator):
    """One fixed step of the dynamic plant, inputs held over it (zero-order hold).

    Returns the new state (x, y, theta, v, omega) and the distance travelled [m] over the step
    (the integral of v, by the same integrator), from which the wheels' rotation follows.
    """
    mcd, r, l_over_r, m_v, m_w = model_terms(p)
    return step_dynamic_friction_travel_of(mcd, r, l_over_r, m_v, m_w, p[P_VISCOUS],
                                           p[P_COULOMB], s0, s1, s2, s3, s4, tau_v, tau_omega,
                                           d1_N, d2_Nm, dt_s, integrator, False)


@njit(cache=True, error_model="numpy", forceinline=True)
def step_dynamic_travel_of(mcd, r, l_over_r, m_v, m_w, s0, s1, s2, s3, s4, tau_v, tau_omega,
                           d1_N, d2_Nm, dt_s, integrator, poly):
    """step_dynamic_travel on the model_terms of a robot without wheel friction; poly: the
    sines and cosines by poly_trig.sincos_poly (True) or libm (False), a compile-time
    constant."""
    return step_dynamic_friction_travel_of(mcd, r, l_over_r, m_v, m_w, 0.0, 0.0, s0, s1, s2,
                                           s3, s4, tau_v, tau_omega, d1_N, d2_Nm, dt_s,
                                           integrator, poly)


@njit(cache=True, error_model="numpy", forceinline=True)
def step_dynamic_friction_travel_of(mcd, r, l_over_r, m_v, m_w, b, c, s0, s1, s2, s3, s4,
                                    tau_v, tau_omega, d1_N, d2_Nm, dt_s, integrator, poly):
    """step_dynamic_travel on the model_terms and the wheel friction b [N m s/rad], c [N m]."""
    k1 = _dynamic_rates_of(mcd, r, l_over_r, m_v, m_w, b, c, s2, s3, s4, tau_v, tau_omega,
                           d1_N, d2_Nm, poly)
    if integrator == INTEGRATOR_EULER:
        return (
            s0 + dt_s * k1[0],
            s1 + dt_s * k1[1],
            s2 + dt_s * k1[2],
            s3 + dt_s * k1[3],
            s4 + dt_s * k1[4],
            dt_s * s3,
        )
    h = 0.5 * dt_s
    v2 = s3 + h * k1[3]
    k2 = _dynamic_rates_of(mcd, r, l_over_r, m_v, m_w, b, c, s2 + h * k1[2], v2,
                           s4 + h * k1[4], tau_v, tau_omega, d1_N, d2_Nm, poly)
    v3 = s3 + h * k2[3]
    k3 = _dynamic_rates_of(mcd, r, l_over_r, m_v, m_w, b, c, s2 + h * k2[2], v3,
                           s4 + h * k2[4], tau_v, tau_omega, d1_N, d2_Nm, poly)
    v4 = s3 + dt_s * k3[3]
    k4 = _dynamic_rates_of(mcd, r, l_over_r, m_v, m_w, b, c, s2 + dt_s * k3[2], v4,
                           s4 + dt_s * k3[4], tau_v, tau_omega, d1_N, d2_Nm, poly)
    c = dt_s / 6.0
    return (
        s0 + c * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        s1 + c * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        s2 + c * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
        s3 + c * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
        s4 + c * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
        c * (s3 + 2.0 * v2 + 2.0 * v3 + v4),
    )


@njit(cache=True, error_model="numpy")
def step_dynamic(p, s0, s1, s2, s3, s4, tau_v, tau_omega, d1_N, d2_Nm, dt_s, integrator):
    """One fixed step of the dynamic plant: the new (x, y, theta, v, omega)."""
    x, y, th, v, w, _ = step_dynamic_travel(p, s0, s1, s2, s3, s4, tau_v, tau_omega, d1_N,
                                            d2_Nm, dt_s, integrator)
    return x, y, th, v, w


@njit(cache=True, error_model="numpy")
def step_kinematic(s0, s1, s2, v_m_s, omega_rad_s, dt_s, integrator):
    """One fixed step of the unicycle pose under held (v, omega); returns the new (x, y, theta)."""
    k1 = unicycle_rates(s2, v_m_s, omega_rad_s)
    if integrator == INTEGRATOR_EULER:
        return s0 + dt_s * k1[0], s1 + dt_s * k1[1], s2 + dt_s * k1[2]
    h = 0.5 * dt_s
    k2 = unicycle_rates(s2 + h * k1[2], v_m_s, omega_rad_s)
    k3 = unicycle_rates(s2 + h * k2[2], v_m_s, omega_rad_s)
    k4 = unicycle_rates(s2 + dt_s * k3[2], v_m_s, omega_rad_s)
    c = dt_s / 6.0
    return (
        s0 + c * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        s1 + c * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        s2 + c * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def step_compiled_plant(plant_kind, pp, x, y, theta, v, omega, tau_right_Nm, tau_left_Nm, d1_N,
                        d2_Nm, v_cmd_m_s, omega_cmd_rad_s, dt_s, integrator):
    """One step of a compiled plant (the compiled side of the plant seam; plants stepped from
    Python go through episode.py): the new (x, y, theta, v, omega) and the distance travelled
    [m]. The dynamic plant takes the wheel torques and the noise; the kinematic one follows the
    velocity command. plant_kind is one of COMPILED_PLANTS (simulate_batch refuses any other
    before it runs: a check here would cost the loop its speed, measured in its machine code).
    """
    if plant_kind == PLANT_DYNAMIC:
        return step_dynamic_travel(pp, x, y, theta, v, omega, tau_right_Nm + tau_left_Nm,
                                   tau_right_Nm - tau_left_Nm, d1_N, d2_Nm, dt_s, integrator)
    x, y, theta = step_kinematic(x, y, theta, v_cmd_m_s, omega_cmd_rad_s, dt_s, integrator)
    return x, y, theta, v_cmd_m_s, omega_cmd_rad_s, v_cmd_m_s * dt_s


@dataclass(frozen=True)
class DynamicPlant:
    """The torque-driven plant of eq. (9) (corrected) with its own robot parameters."""

    robot: RobotParams = field(default_factory=RobotParams)
    kind: int = field(default=PLANT_DYNAMIC, init=False, repr=False)

    def pack(self) -> np.ndarray:
        return self.robot.pack()

    def state_derivative(self, state, tau_right_Nm, tau_left_Nm, d1_N=0.0, d2_Nm=0.0):
        """d/dt of the state, shape (5,), for wheel torques (right, left) and disturbances."""
        tau_v, tau_w = body_torques(tau_right_Nm, tau_left_Nm)
        return np.array(dynamic_rates(self.pack(), *map(float, state), tau_v, tau_w, d1_N, d2_Nm))


@dataclass(frozen=True)
class KinematicPlant:
    """The kinematic unicycle driven by the controller's (v_c, omega_c), tracked ideally.

    Disturbance torques do not act on it; slips do. `robot` is kept for the wheel geometry.
    """

    robot: RobotParams = field(default_factory=RobotParams)
    kind: int = field(default=PLANT_KINEMATIC, init=False, repr=False)

    def pack(self) -> np.ndarray:
        return self.robot.pack()

