"""The controllers: pose error (12), error dynamics (16), Lyapunov function (17), kinematic law
(19) and its derivative (erratum 6), the synergetic law (25, errata 3-4) and their cascade."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from syntrack.angles import wrap_angle
from syntrack.controllers import CascadeSynergetic, KinematicController, control_step
from syntrack.controllers.kinematic import (
    CTRL_KINEMATIC,
    error_rates,
    kinematic_law,
    kinematic_law_rates,
    lyapunov,
    pose_error,
)
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.controllers.synergetic import CTRL_CASCADE_SYNERGETIC, synergetic_torques
from syntrack.disturbances import Slips
from syntrack.errors import UserError
from syntrack.models import DynamicPlant, KinematicPlant, body_to_wheel, dynamic_accelerations
from syntrack.robot import RobotParams
from syntrack.simulate import simulate
from syntrack.trajectories import Circle, FigureEight

N_RANDOM = 400


def _random_robot(rng) -> RobotParams:
    m = rng.uniform(2.0, 80.0)
    return RobotParams(
        mass_kg=m,
        wheel_mass_kg=rng.uniform(0.01, 0.45) * m,
        chassis_inertia_kgm2=rng.uniform(0.01, 5.0),
        wheel_inertia_kgm2=rng.uniform(1e-4, 0.05),
        wheel_diameter_inertia_kgm2=rng.uniform(1e-4, 0.05),
        com_offset_m=rng.uniform(1e-3, 0.4),
        wheel_radius_m=rng.uniform(0.02, 0.4),
        half_track_m=rng.uniform(0.05, 0.8),
    )


def _random_gains(rng):
    return rng.uniform(0.1, 5.0), rng.uniform(0.01, 2.0), rng.uniform(0.01, 2.0)


# --------------------------------------------------------------------------------------------
# wrap_angle, pose_error (eq. 12)


def test_wrap_angle_special_values():
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi, abs=1e-12)
    assert wrap_angle(1.5 * math.pi) == pytest.approx(-0.5 * math.pi, abs=1e-15)
    assert wrap_angle(-1.5 * math.pi) == pytest.approx(0.5 * math.pi, abs=1e-15)
    assert wrap_angle(2 * math.pi) == pytest.approx(0.0, abs=1e-15)
    assert wrap_angle(math.pi + 1e-9) == pytest.approx(-math.pi + 1e-9, abs=1e-15)
    assert wrap_angle(-math.pi + 1e-9) == pytest.approx(-math.pi + 1e-9, abs=1e-15)


def test_wrap_angle_maps_into_half_open_interval():
    rng = np.random.default_rng(20)
    a = np.concatenate([rng.uniform(-60, 60, 2000), rng.uniform(-4, 4, 1000)])
    for ai in a:
        w = wrap_angle(ai)
        assert -math.pi < w <= math.pi
        turns = (ai - w) / (2 * math.pi)
        assert abs(turns - round(turns)) < 1e-12
        assert w == pytest.approx(np.angle(np.exp(1j * ai)), abs=1e-12)


def test_pose_error_is_eq12_with_the_rotation_matrix():
    rng = np.random.default_rng(21)
    for _ in range(N_RANDOM):
        x, y, xr, yr = rng.uniform(-20, 20, 4)
        th, thr = rng.uniform(-10, 10, 2)
        e_x, e_y, e_th = pose_error(x, y, th, xr, yr, thr)
        rot = np.array([[math.cos(th), math.sin(th)], [-math.sin(th), math.cos(th)]])
        np.testing.assert_allclose((e_x, e_y), rot @ np.array([xr - x, yr - y]), rtol=1e-13,
                                   atol=1e-13)
        assert -math.pi < e_th <= math.pi
        assert e_th == pytest.approx(np.angle(np.exp(1j * (thr - th))), abs=1e-12)
        # e_x, e_y are the reference position in the robot frame: the distance is preserved
        assert math.hypot(e_x, e_y) == pytest.approx(math.hypot(xr - x, yr - y), rel=1e-13)


# --------------------------------------------------------------------------------------------
# Lyapunov identity (eqs. 16, 17, 19 -> 20)


def test_lyapunov_is_eq17():
    rng = np.random.default_rng(30)
    for _ in range(N_RANDOM):
        ex, ey = rng.uniform(-5, 5, 2)
        eth = rng.uniform(-math.pi, math.pi)
        kth = rng.uniform(0.01, 3)
        assert lyapunov(ex, ey, eth, kth) == pytest.approx(
            0.5 * (ex**2 + ey**2) + kth * (1 - math.cos(eth)), rel=1e-14, abs=1e-15
        )


def test_lyapunov_derivative_under_the_kinematic_law_is_eq20():
    rng = np.random.default_rng(31)
    worst = 0.0
    for _ in range(2000):
        x, y, xr, yr = rng.uniform(-10, 10, 4)
        th, thr = rng.uniform(-4, 4, 2)
        v_r, w_r = rng.uniform(-2, 2), rng.uniform(-1.5, 1.5)
        k_x, k_y, k_th = _random_gains(rng)
        ex, ey, eth = pose_error(x, y, th, xr, yr, thr)
        v_c, w_c = kinematic_law(ex, ey, eth, v_r, w_r, k_x, k_y, k_th)
        dex, dey, deth = error_rates(ex, ey, eth, v_r, w_r, v_c, w_c)
        # chain rule on eq. (17): dV/de = (e_x, e_y, k_theta sin e_theta)
        terms = (ex * dex, ey * dey, k_th * math.sin(eth) * deth)
        dV = sum(terms)
        target = -k_x * ex**2 - k_y * math.sin(eth) ** 2
        scale = sum(abs(t) for t in terms) + abs(target)
        assert abs(dV - target) <= 1e-12 * scale
        assert target <= 0.0
        worst = max(worst, abs(dV - target) / scale)
    assert worst < 1e-13  # measured ~1e-16


def test_error_rates_are_eq16():
    rng = np.random.default_rng(32)
    for _ in range(N_RANDOM):
        ex, ey, eth, v_r, w_r, v, w = rng.uniform(-3, 3, 7)
        np.testing.assert_allclose(
            error_rates(ex, ey, eth, v_r, w_r, v, w),
            (-v + ey * w + v_r * math.cos(eth), -ex * w + v_r * math.sin(eth), w_r - w),
            rtol=1e-14, atol=1e-14,
        )


# --------------------------------------------------------------------------------------------
# d/dt of the kinematic law (erratum 6)

_C7 = np.array([-1.0, 9.0, -45.0, 0.0, 45.0, -9.0, 1.0]) / 60.0  # 6th-order central difference


def _motion(t):
    """A smooth made-up motion: the robot drives the figure-eight-like unicycle path of
    FigureEight(6, 0.35) started a quarter period late (its own consistent v, omega), the
    reference is a circle. Returns robot (x, y, theta, v, omega) and the full reference."""
    robot = FigureEight(amplitude_m=6.0, frequency_rad_s=0.35).evaluate(np.asarray(t) + 1.3)
    ref = Circle(radius_m=4.0, frequency_rad_s=0.3, center_x_m=1.0, center_y_m=-1.0,
                 phase_rad=0.2).evaluate(t)
    return robot, ref


def test_error_rates_are_the_time_derivative_of_the_pose_error():
    # eq. (16) against the geometry of eq. (12) along a consistent unicycle motion
    # Measured worst difference 1.2e-11.
    h = 1e-3
    for t0 in np.linspace(0.0, 20.0, 41):
        ts = t0 + h * np.arange(-3, 4)
        robot, ref = _motion(ts)
        errs = np.array([
            pose_error(robot.x_m[j], robot.y_m[j], robot.theta_rad[j], ref.x_m[j], ref.y_m[j],
                       ref.theta_rad[j])
            for j in range(7)
        ])
        # e_theta may wrap inside the stencil: differentiate its unwrapped version
        errs[:, 2] = np.unwrap(errs[:, 2])
        fd = _C7 @ errs / h
        ex, ey, eth = errs[3]
        an = error_rates(ex, ey, wrap_angle(eth), ref.v_m_s[3], ref.omega_rad_s[3],
                         robot.v_m_s[3], robot.omega_rad_s[3])
        np.testing.assert_allclose(an, fd, rtol=0, atol=1e-8)


def test_kinematic_law_rates_are_the_time_derivative_of_the_law():
    # v_c(t), omega_c(t) of eq. (19) along the made-up motion, differentiated by a 6th-order
    # central difference (h = 1e-3: truncation ~h^6, rounding ~1e-16 / h), against
    # kinematic_law_rates at the stencil's centre. Measured worst difference 1.4e-10 (|fd| <= 4.9).
    h = 1e-3
    worst = 0.0
    for k_x, k_y, k_th in [(2.8, 0.1, 0.1), (0.7, 1.3, 0.4)]:
        for t0 in np.linspace(0.0, 20.0, 41):
            ts = t0 + h * np.arange(-3, 4)
            robot, ref = _motion(ts)
            laws = []
            for j in range(7):
                e = pose_error(robot.x_m[j], robot.y_m[j], robot.theta_rad[j], ref.x_m[j],
                               ref.y_m[j], ref.theta_rad[j])
                laws.append(kinematic_law(*e, ref.v_m_s[j], ref.omega_rad_s[j], k_x, k_y, k_th))
            fd = _C7 @ np.array(laws) / h
            e = pose_error(robot.x_m[3], robot.y_m[3], robot.theta_rad[3], ref.x_m[3],
                           ref.y_m[3], ref.theta_rad[3])
            an = kinematic_law_rates(*e, ref.v_m_s[3], ref.omega_rad_s[3], ref.dv_m_s2[3],
                                     ref.domega_rad_s2[3], robot.v_m_s[3], robot.omega_rad_s[3],
                                     k_x, k_y, k_th)
            scale = 1.0 + np.abs(fd).max()
            np.testing.assert_allclose(an, fd, rtol=0, atol=1e-8 * scale)
            worst = max(worst, np.abs(np.subtract(an, fd)).max() / scale)
    assert worst < 1e-8


def test_kinematic_law_rates_match_sympy_chain_rule():
    t = sp.symbols("t")
    k_x, k_y, k_th = sp.symbols("k_x k_y k_theta", positive=True)
    ex, ey, eth, vr, wr = (sp.Function(n)(t) for n in ("e_x", "e_y", "e_theta", "v_r", "w_r"))
    v, w, dvr, dwr = sp.symbols("v w dv_r dw_r")
    v_c = vr * sp.cos(eth) + k_x * ex
    w_c = wr + (ey * vr + k_y * sp.sin(eth)) / k_th
    rates = {  # eq. (16) and the reference's own rates
        ex.diff(t): -v + ey * w + vr * sp.cos(eth),
        ey.diff(t): -ex * w + vr * sp.sin(eth),
        eth.diff(t): wr - w,
        vr.diff(t): dvr,
        wr.diff(t): dwr,
    }
    plain = dict(zip((ex, ey, eth, vr, wr), sp.symbols("ex ey eth vr wr"), strict=True))
    dv_c = v_c.diff(t).subs(rates).subs(plain)
    dw_c = w_c.diff(t).subs(rates).subs(plain)
    args = (*plain.values(), dvr, dwr, v, w, k_x, k_y, k_th)
    f = sp.lambdify(args, (dv_c, dw_c), "math")
    rng = np.random.default_rng(40)
    for _ in range(N_RANDOM):
        e = (*rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi))
        vr_, wr_, dvr_, dwr_, v_, w_ = rng.uniform(-2, 2, 6)
        gains = _random_gains(rng)
        got = kinematic_law_rates(*e, vr_, wr_, dvr_, dwr_, v_, w_, *gains)
        want = f(*e, vr_, wr_, dvr_, dwr_, v_, w_, *gains)
        scale = 1.0 + max(abs(x) for x in want)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)


# --------------------------------------------------------------------------------------------
# V along a closed-loop run


def _figure_eight_lyapunov(dt):
    res = simulate(FigureEight(), KinematicController(), KinematicPlant(),
                   initial_state=(0.0, 2.0, 0.0), duration_s=40.0, dt_s=dt)
    assert not res.diverged
    return res.lyapunov


def test_lyapunov_non_increasing_along_figure_eight_up_to_discretisation():
    # In continuous time V' = -k_x e_x^2 - k_y sin^2 e_theta <= 0. The simulator holds
    # (v_c, omega_c) over each step (ZOH) and integrates with RK4, so V_{k+1} - V_k =
    # int V'_cont dt + (dV/de) B (u_k - u(t)) dt, the second part O(|e| dt^2). Along the
    # steady track |e| itself is O(dt) (the ZOH lag; V(40 s) measured 1.2e-8, 3.1e-9, 7.7e-10
    # at dt = 0.01, 0.005, 0.0025), so a positive increment is O(dt^3). Measured:
    #   dt      max_k (V_{k+1} - V_k)   / dt^3    (ratio to the previous dt)
    #   0.02    4.1e-8                  0.0051
    #   0.01    3.14e-9                 0.0031    (13.1)
    #   0.005   3.93e-10                0.0031    (8.0)
    #   0.0025  5.2e-11                 0.0033    (7.5)
    # Bound tested: max increment <= C dt^3 with C = 0.01 (3x margin), and the increment at
    # dt/2 at most 1/5 of that at dt (measured 1/8).
    C = 0.01
    V1 = _figure_eight_lyapunov(0.01)
    V2 = _figure_eight_lyapunov(0.005)
    inc1 = np.diff(V1).max()
    inc2 = np.diff(V2).max()
    assert V1[0] == pytest.approx(2.0 + 0.1 * (1 - math.cos(math.pi / 4)), rel=1e-12)
    assert inc1 <= C * 0.01**3
    assert inc2 <= C * 0.005**3
    assert inc2 <= inc1 / 5
    assert inc2 > 0  # the bound is not vacuous: the discretisation does show
    # and V does fall: from 2.03 to below 1e-7, by a decrease many orders above the increments
    assert V1[-1] < 1e-7 and V2[-1] < 1e-7
    assert np.diff(V2).min() < -1e3 * inc2


# --------------------------------------------------------------------------------------------
# synergetic law (eq. 25 corrected)


def test_synergetic_torques_put_psi_on_the_manifold():
    rng = np.random.default_rng(50)
    worst = 0.0
    for _ in range(N_RANDOM):
        model = _random_robot(rng).pack()
        v, w, v_c, w_c = rng.uniform(-3, 3, 4)
        dv_c, dw_c = rng.uniform(-10, 10, 2)
        T_v, T_w = rng.uniform(0.01, 2.0, 2)
        tau_v, tau_w = synergetic_torques(model, v, w, v_c, w_c, dv_c, dw_c, T_v, T_w)
        dv, dw = dynamic_accelerations(model, v, w, tau_v, tau_w, 0.0, 0.0)
        for acc, dcmd, psi, T in ((dv, dv_c, v - v_c, T_v), (dw, dw_c, w - w_c, T_w)):
            scale = abs(acc) + abs(dcmd) + abs(psi / T)
            assert abs((acc - dcmd) - (-psi / T)) <= 1e-12 * scale
            worst = max(worst, abs((acc - dcmd) + psi / T) / scale)
    assert worst < 1e-13


@pytest.mark.parametrize("friction", [False, True], ids=["frictionless", "friction"])
def test_control_step_torques_put_psi_on_the_manifold(friction):
    """With friction, the model's the plant's (b, c per wheel) and the wheels' speeds above
    2 rad/s, where the feedforward's smooth sign is the plant's sign (tests/test_friction.py
    has the rest)."""
    rng = np.random.default_rng(51)
    for _ in range(N_RANDOM):
        model = _random_robot(rng)
        if friction:
            model = model.replace(viscous_Nm_s_rad=rng.uniform(0, 0.5),
                                  coulomb_Nm=rng.uniform(0, 2))
        k_x, k_y, k_th = _random_gains(rng)
        T_v, T_w = rng.uniform(0.02, 1.0, 2)
        ctrl = CascadeSynergetic(k_x=k_x, k_y=k_y, k_theta=k_th, T_v_s=T_v, T_omega_s=T_w,
                                 model=model)
        cp = ctrl.pack()
        cs = np.zeros(N_CTRL_STATE)
        xr, yr, x, y = rng.uniform(-5, 5, 4)
        thr, th = rng.uniform(-4, 4, 2)
        vr, wr, dvr, dwr, v, w = rng.uniform(-2, 2, 6)
        if friction and min(map(abs, body_to_wheel(v, w, model.wheel_radius_m,
                                                   model.half_track_m))) < 2.0:
            continue
        out = control_step(CTRL_CASCADE_SYNERGETIC, cp, cs, 0.005, xr, yr, thr, vr, wr, dvr,
                           dwr, x, y, th, v, w)
        ex, ey, eth, v_c, w_c, tau_v, tau_w, V = out
        np.testing.assert_allclose((ex, ey, eth), pose_error(x, y, th, xr, yr, thr), rtol=1e-15)
        np.testing.assert_allclose((v_c, w_c), kinematic_law(ex, ey, eth, vr, wr, k_x, k_y, k_th),
                                   rtol=1e-15)
        assert V == pytest.approx(lyapunov(ex, ey, eth, k_th), rel=1e-15)
        dv_c, dw_c = kinematic_law_rates(ex, ey, eth, vr, wr, dvr, dwr, v, w, k_x, k_y, k_th)
        dv, dw = dynamic_accelerations(model.pack(), v, w, tau_v, tau_w, 0.0, 0.0)
        for acc, dcmd, psi, T in ((dv, dv_c, v - v_c, T_v), (dw, dw_c, w - w_c, T_w)):
            scale = abs(acc) + abs(dcmd) + abs(psi / T)
            assert abs((acc - dcmd) + psi / T) <= 1e-12 * scale


def test_control_step_kinematic_controller_makes_no_torque():
    ctrl = KinematicController(k_x=1.5, k_y=0.3, k_theta=0.2)
    cs = np.zeros(N_CTRL_STATE)
    out = control_step(CTRL_KINEMATIC, ctrl.pack(), cs, 0.01, 1.0, 2.0, 0.5, 0.8, 0.1, 0.0,
                       0.0, 0.2, 1.5, 0.1, 0.0, 0.0)
    ex, ey, eth, v_c, w_c, tau_v, tau_w, _ = out
    assert (tau_v, tau_w) == (0.0, 0.0)
    assert (v_c, w_c) == pytest.approx(kinematic_law(ex, ey, eth, 0.8, 0.1, 1.5, 0.3, 0.2))
    assert np.all(cs == 0.0)


def test_control_step_finite_difference_memory():
    # first step: no history, v_c' = omega_c' = 0; second step: backward difference over dt
    model = RobotParams()
    ctrl = CascadeSynergetic(derivative="finite-difference", model=model)
    cp = ctrl.pack()
    cs = np.zeros(N_CTRL_STATE)
    dt = 0.01
    ref = (1.0, 2.0, 0.5, 0.8, 0.1, 0.3, -0.2)
    s1 = (0.2, 1.5, 0.1, 0.4, 0.05)
    s2 = (0.21, 1.51, 0.102, 0.41, 0.06)
    o1 = control_step(CTRL_CASCADE_SYNERGETIC, cp, cs, dt, *ref, *s1)
    want1 = synergetic_torques(model.pack(), s1[3], s1[4], o1[3], o1[4], 0.0, 0.0, 0.1, 0.1)
    assert o1[5:7] == pytest.approx(want1, rel=1e-14)
    o2 = control_step(CTRL_CASCADE_SYNERGETIC, cp, cs, dt, *ref, *s2)
    dv_c, dw_c = (o2[3] - o1[3]) / dt, (o2[4] - o1[4]) / dt
    want2 = synergetic_torques(model.pack(), s2[3], s2[4], o2[3], o2[4], dv_c, dw_c, 0.1, 0.1)
    assert o2[5:7] == pytest.approx(want2, rel=1e-12)
    assert abs(dv_c) > 0.1  # the difference is not trivially zero


def test_synergetic_torques_match_sympy_derivation():
    # From the corrected model (9) with d1 = d2 = 0 and (23) with psi = v - v_c, solved for
    # the torques; written in the physical parameters, not the packed M_v, M_w.
    m_c, m_w, I_c, I_w, I_m, d, R, l = sp.symbols("m_c m_w I_c I_w I_m d R l", positive=True)
    T_v, T_w = sp.symbols("T_v T_w", positive=True)
    v, w, v_c, w_c, dv_c, dw_c, tau_v, tau_w = sp.symbols("v w v_c w_c dv_c dw_c tau_v tau_w")
    m = m_c + 2 * m_w
    inertia = I_c + m_c * d**2 + 2 * m_w * l**2 + 2 * I_m
    M_v = m + 2 * I_w / R**2
    M_w = inertia + 2 * l**2 * I_w / R**2
    dv = (tau_v / R + m_c * d * w**2) / M_v  # M_v v' - m_c d w^2 = tau_v / R
    dw = ((l / R) * tau_w - m_c * d * v * w) / M_w  # M_w w' + m_c d v w = (l / R) tau_w
    sol = sp.solve(
        [T_v * (dv - dv_c) + (v - v_c), T_w * (dw - dw_c) + (w - w_c)], [tau_v, tau_w], dict=True
    )
    assert len(sol) == 1
    tv_expr, tw_expr = sol[0][tau_v], sol[0][tau_w]
    # the DESIGN.md erratum 4 form
    psi_v, psi_w = v - v_c, w - w_c
    tv_erratum = (m * R + 2 * I_w / R) * (dv_c - psi_v / T_v) - R * m_c * d * w**2
    tw_erratum = (R * inertia / l + 2 * l * I_w / R) * (dw_c - psi_w / T_w) + (
        R / l) * m_c * d * v * w
    assert sp.simplify(tv_expr - tv_erratum) == 0
    assert sp.simplify(tw_expr - tw_erratum) == 0
    args = (m_c, m_w, I_c, I_w, I_m, d, R, l, T_v, T_w, v, w, v_c, w_c, dv_c, dw_c)
    f = sp.lambdify(args, (tv_expr, tw_expr), "math")
    rng = np.random.default_rng(52)
    for _ in range(N_RANDOM):
        robot = _random_robot(rng)
        Tv, Tw = rng.uniform(0.01, 2.0, 2)
        state = rng.uniform(-3, 3, 4)
        rates = rng.uniform(-10, 10, 2)
        want = f(robot.chassis_mass_kg, robot.wheel_mass_kg, robot.chassis_inertia_kgm2,
                 robot.wheel_inertia_kgm2, robot.wheel_diameter_inertia_kgm2,
                 robot.com_offset_m, robot.wheel_radius_m, robot.half_track_m, Tv, Tw,
                 *state, *rates)
        got = synergetic_torques(robot.pack(), *state, *rates, Tv, Tw)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11 * (1 + max(map(abs, want))))


# --------------------------------------------------------------------------------------------
# finite-difference derivative option


def _figure_eight_cascade(derivative, slips):
    return simulate(FigureEight(), CascadeSynergetic(derivative=derivative), DynamicPlant(),
                    initial_state=(0.0, 2.0, 0.0), duration_s=40.0, dt_s=0.005,
                    slips=slips, steady_from_s=20.0)


def test_finite_difference_option_tracks_a_clean_figure_eight():
    # measured steady (t >= 20 s) RMSE: 2.1e-5 m analytic, 4.2e-5 m finite difference
    fd = _figure_eight_cascade("finite-difference", None)
    an = _figure_eight_cascade("analytic", None)
    assert not fd.diverged and not an.diverged
    assert fd.metrics.steady["rmse_position_m"] < 1e-3
    assert an.metrics.steady["rmse_position_m"] < 1e-3
    assert fd.metrics.steady["max_position_error_m"] < 1e-3


def test_finite_difference_turns_slips_into_torque_spikes():
    # At each slip (0.5 m, 0.5 m at t = 4, 12, 20, 28, 36 s; dt = 0.005 s) the backward
    # difference sees v_c jump by ~k_x * 0.5 m/s in one step. Measured peak commanded wheel
    # torque in the 3 steps from the slip, finite difference / analytic:
    #   760/36, 778/38, 738/35, 782/36, 665/31 N m  (ratios 20.8 .. 21.5).
    # Asserted: ratio > 10 at every slip, and the finite-difference spike > 500 N m.
    slips = Slips()
    fd = _figure_eight_cascade("finite-difference", slips)
    an = _figure_eight_cascade("analytic", slips)
    assert not fd.diverged and not an.diverged
    np.testing.assert_allclose(fd.slip_times_s, [4.0, 12.0, 20.0, 28.0, 36.0])
    for t_slip in fd.slip_times_s:
        k = int(round(t_slip / 0.005))
        window = slice(k, k + 3)

        def peak(res, window=window):
            return max(np.abs(res.tau_right_cmd_Nm[window]).max(),
                       np.abs(res.tau_left_cmd_Nm[window]).max())

        assert peak(fd) > 500.0
        assert peak(fd) > 10 * peak(an)
        # the spike is the slip's: just before it both are small
        before = slice(k - 3, k)
        assert np.abs(fd.tau_right_cmd_Nm[before]).max() < 5.0
    # both still recover from every slip
    assert all(r is not None for r in an.metrics.recovery_times_s)
    assert all(r is not None for r in fd.metrics.recovery_times_s)


def test_unknown_derivative_refused():
    with pytest.raises(UserError, match="derivative"):
        CascadeSynergetic(derivative="spline")
    with pytest.raises(UserError, match="T_v_s"):
        CascadeSynergetic(T_v_s=0.0)
    with pytest.raises(UserError, match="k_theta"):
        KinematicController(k_theta=math.nan)
