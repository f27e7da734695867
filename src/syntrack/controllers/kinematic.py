"""The outer loop: pose error (eq. 12), error dynamics (eq. 16), Lyapunov function (eq. 17) and
the kinematic law (eq. 19) with its exact time derivative (erratum 6)."""

from __future__ import annotations

import math

from numba import njit

from syntrack.angles import wrap_angle
from syntrack.poly_trig import sincos

CTRL_KINEMATIC = 0  # the kind code of law (19) alone (cascade.KinematicController)


@njit(cache=True, error_model="numpy")
def pose_error(x, y, theta, x_r, y_r, theta_r):
    """(e_x, e_y, e_theta) of eq. (12): the reference pose in the robot frame, e_theta wrapped."""
    return pose_error_cs(math.cos(theta), math.sin(theta), x, y, theta, x_r, y_r, theta_r)


@njit(cache=True, error_model="numpy")
def pose_error_cs(cos_theta, sin_theta, x, y, theta, x_r, y_r, theta_r):
    """pose_error with cos and sin of the heading given (the kernels below take the cosines and
    sines of their angles, so the SIMD lanes (lanes.py) can give their own)."""
    c, s = cos_theta, sin_theta
    dx, dy = x_r - x, y_r - y
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(theta_r - theta)


@njit(cache=True, error_model="numpy")
def error_rates(e_x, e_y, e_theta, v_r, omega_r, v, omega):
    """(e_x', e_y', e_theta') of eq. (16) for robot velocities (v, omega)."""
    return error_rates_cs(e_x, e_y, math.cos(e_theta), math.sin(e_theta), v_r, omega_r, v,
                          omega)


@njit(cache=True, error_model="numpy")
def error_rates_cs(e_x, e_y, cos_e_theta, sin_e_theta, v_r, omega_r, v, omega):
    """error_rates with cos and sin of e_theta given."""
    return (
        -v + e_y * omega + v_r * cos_e_theta,
        -e_x * omega + v_r * sin_e_theta,
        omega_r - omega,
    )


@njit(cache=True, error_model="numpy")
def lyapunov(e_x, e_y, e_theta, k_theta):
    """V = (e_x^2 + e_y^2) / 2 + k_theta (1 - cos e_theta), eq. (17)."""
    return lyapunov_cs(e_x, e_y, math.cos(e_theta), k_theta)


@njit(cache=True, error_model="numpy")
def lyapunov_cs(e_x, e_y, cos_e_theta, k_theta):
    """lyapunov with cos e_theta given."""
    return 0.5 * (e_x * e_x + e_y * e_y) + k_theta * (1.0 - cos_e_theta)


@njit(cache=True, error_model="numpy")
def kinematic_law(e_x, e_y, e_theta, v_r, omega_r, k_x, k_y, k_theta):
    """(v_c [m/s], omega_c [rad/s]) of eq. (19)."""
    return kinematic_law_cs(e_x, e_y, math.cos(e_theta), math.sin(e_theta), v_r, omega_r, k_x,
                            k_y, k_theta)


@njit(cache=True, error_model="numpy")
def kinematic_law_cs(e_x, e_y, cos_e_theta, sin_e_theta, v_r, omega_r, k_x, k_y, k_theta):
    """kinematic_law with cos and sin of e_theta given."""
    v_c = v_r * cos_e_theta + k_x * e_x
    omega_c = omega_r + (e_y * v_r + k_y * sin_e_theta) / k_theta
    return v_c, omega_c


@njit(cache=True, error_model="numpy")
def kinematic_law_rates(e_x, e_y, e_theta, v_r, omega_r, dv_r, domega_r, v, omega,
                        k_x, k_y, k_theta):
    """(v_c', omega_c') of eq. (19) differentiated through the error dynamics (16) (erratum 6).

    v_c' = v_r' cos e_th - v_r sin e_th (w_r - w) + k_x e_x'
    w_c' = w_r' + (v_r' e_y + v_r e_y') / k_th + (k_y / k_th) cos e_th (w_r - w)
    """
    return kinematic_law_rates_cs(e_x, e_y, math.cos(e_theta), math.sin(e_theta), v_r,
                                  omega_r, dv_r, domega_r, v, omega, k_x, k_y, k_theta)


@njit(cache=True, error_model="numpy")
def kinematic_law_rates_cs(e_x, e_y, cos_e_theta, sin_e_theta, v_r, omega_r, dv_r, domega_r,
                           v, omega, k_x, k_y, k_theta):
    """kinematic_law_rates with cos and sin of e_theta given."""
    c, s = cos_e_theta, sin_e_theta
    de_x, de_y, de_theta = error_rates_cs(e_x, e_y, c, s, v_r, omega_r, v, omega)
    dv_c = dv_r * c - v_r * s * de_theta + k_x * de_x
    domega_c = domega_r + (dv_r * e_y + v_r * de_y + k_y * c * de_theta) / k_theta
    return dv_c, domega_c


@njit(cache=True, error_model="numpy", forceinline=True)
def outer_loop(x, y, theta, x_r, y_r, theta_r, v_r, omega_r, k_x, k_y, k_theta, poly):
    """The outer loop at one sample: (e_x, e_y, e_theta, cos e_theta, sin e_theta, v_c,
    omega_c, V) by pose_error (12), kinematic_law (19) and lyapunov (17); poly: the sines and
    cosines by poly_trig.sincos_poly (True) or libm (False), a compile-time constant."""
    sin_th, cos_th = sincos(theta, poly)
    e_x, e_y, e_theta = pose_error_cs(cos_th, sin_th, x, y, theta, x_r, y_r, theta_r)
    sin_e, cos_e = sincos(e_theta, poly)
    v_c, omega_c = kinematic_law_cs(e_x, e_y, cos_e, sin_e, v_r, omega_r, k_x, k_y, k_theta)
    lyap = lyapunov_cs(e_x, e_y, cos_e, k_theta)
    return e_x, e_y, e_theta, cos_e, sin_e, v_c, omega_c, lyap
