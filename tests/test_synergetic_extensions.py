"""The synergetic extensions (docs/synergetic-extensions.md): the integral macro-variables and
the bounded attractor, tested against the equations they were derived from (attractor
equations through the model, a sympy derivation), their offset, their bound and their
anti-windup."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from syntrack import scenario as sc
from syntrack.controllers import (
    CascadeSynergeticBounded,
    CascadeSynergeticIntegral,
    control_step,
    registry,
)
from syntrack.controllers.kinematic import kinematic_law_rates
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.controllers.synergetic_bounded import (
    CTRL_CASCADE_SYNERGETIC_BOUNDED,
    MIN_FEEDBACK_SHARE,
    bounded_torques,
    unpack_options,
)
from syntrack.controllers.synergetic_integral import (
    CTRL_CASCADE_SYNERGETIC_INTEGRAL,
    INTEGRAL_RATIO,
    S_Z_OMEGA,
    S_Z_V,
    integral_torques,
)
from syntrack.models import (
    INTEGRATOR_RK4,
    body_torques,
    dynamic_accelerations,
    saturate,
    step_dynamic,
    wheel_torques,
)
from syntrack.montecarlo import run_seed
from syntrack.robot import RobotParams

N_RANDOM = 300
INTEGRAL, BOUNDED = "cascade-synergetic-integral", "cascade-synergetic-bounded"


def random_robot(rng, limit=math.inf) -> RobotParams:
    m = rng.uniform(5.0, 60.0)
    return RobotParams(mass_kg=m, wheel_mass_kg=rng.uniform(0.01, 0.3) * m,
                       chassis_inertia_kgm2=rng.uniform(0.05, 3.0),
                       wheel_inertia_kgm2=rng.uniform(1e-4, 0.02),
                       wheel_diameter_inertia_kgm2=rng.uniform(1e-4, 0.02),
                       com_offset_m=rng.uniform(1e-3, 0.3), wheel_radius_m=rng.uniform(0.03, 0.3),
                       half_track_m=rng.uniform(0.08, 0.6), max_wheel_torque_Nm=limit)


def random_step(rng, ctrl):
    """One control_step of the cascade at a random state, with random integrator contents.
    Returns the outputs, the memory before and after, and what the test needs around them."""
    cs = np.zeros(N_CTRL_STATE)
    cs[S_Z_V], cs[S_Z_OMEGA] = rng.uniform(-0.3, 0.3, 2)
    before = cs.copy()
    xr, yr, x, y = rng.uniform(-2, 2, 4)
    thr, th = rng.uniform(-3, 3, 2)
    vr, wr, dvr, dwr, v, w = rng.uniform(-2, 2, 6)
    out = control_step(ctrl.kind, ctrl.pack(), cs, 0.005, xr, yr, thr, vr, wr, dvr, dwr,
                       x, y, th, v, w)
    ex, ey, eth, v_c, w_c = out[:5]
    dv_c, dw_c = kinematic_law_rates(ex, ey, eth, vr, wr, dvr, dwr, v, w, ctrl.k_x, ctrl.k_y,
                                     ctrl.k_theta)
    return out, before, cs, (v, w, v_c, w_c, dv_c, dw_c)


def macro(before, ctrl, v, w, v_c, w_c):
    lam_v, lam_w = ctrl.integral_ratio / ctrl.T_v_s, ctrl.integral_ratio / ctrl.T_omega_s
    e_v, e_w = v - v_c, w - w_c
    return e_v, e_w, e_v + lam_v * before[S_Z_V], e_w + lam_w * before[S_Z_OMEGA], lam_v, lam_w


def phi_of(attractor, ff_wheel, chi, limit):
    """The bounded attractor's phi for one wheel, from the docs' formula (not the code's)."""
    room = max(limit + ff_wheel if chi > 0 else limit - ff_wheel, MIN_FEEDBACK_SHARE * limit)
    if attractor == "rational":
        return room * chi / (room + abs(chi))
    return room * math.tanh(chi / room)


def feedforward(m: RobotParams, v, w, a_v, a_w):
    """The inverse dynamics of eq. (9), written out here (not the code's)."""
    r, l, mcd = m.wheel_radius_m, m.half_track_m, m.chassis_mass_kg * m.com_offset_m
    return (r * m.linear_inertia_kg * a_v - r * mcd * w * w,
            r / l * m.angular_inertia_kgm2 * a_w + r / l * mcd * v * w)


# --------------------------------------------------------------------------------------------
# identities at random states, through the model with d = 0


@pytest.mark.parametrize("kind", [INTEGRAL, BOUNDED])
def test_unsaturated_macro_variables_obey_t_psi_dot_plus_psi_zero(kind):
    """No limit: both kinds put psi = e + lam z on T psi' + psi = 0, z' = e."""
    rng = np.random.default_rng(140)
    worst = 0.0
    for _ in range(N_RANDOM):
        model = random_robot(rng)
        ctrl = registry.get(kind).build(
            k_x=rng.uniform(0.5, 4), k_y=rng.uniform(0.05, 1), k_theta=rng.uniform(0.05, 1),
            T_v_s=rng.uniform(0.02, 1), T_omega_s=rng.uniform(0.02, 1),
            integral_ratio=rng.uniform(0.1, 4), model=model)
        out, before, after, (v, w, v_c, w_c, dv_c, dw_c) = random_step(rng, ctrl)
        e_v, e_w, psi_v, psi_w, lam_v, lam_w = macro(before, ctrl, v, w, v_c, w_c)
        dv, dw = dynamic_accelerations(model.pack(), v, w, out[5], out[6], 0.0, 0.0)
        for acc, dcmd, e, psi, lam, T in ((dv, dv_c, e_v, psi_v, lam_v, ctrl.T_v_s),
                                          (dw, dw_c, e_w, psi_w, lam_w, ctrl.T_omega_s)):
            dpsi = acc - dcmd + lam * e
            scale = abs(acc) + abs(dcmd) + abs(lam * e) + abs(psi / T)
            worst = max(worst, abs(T * dpsi + psi) / (T * scale))
        np.testing.assert_allclose(after[[S_Z_V, S_Z_OMEGA]],
                                   before[[S_Z_V, S_Z_OMEGA]] + 0.005 * np.array([e_v, e_w]),
                                   rtol=1e-15, atol=1e-18)
    assert worst < 1e-9


def test_integral_anti_windup_freezes_z_and_keeps_the_attractor():
    """A command beyond the model's limit: z stays, the law drops lam e, T psi' + psi = 0."""
    rng = np.random.default_rng(141)
    frozen = 0
    for _ in range(N_RANDOM):
        model = random_robot(rng, limit=rng.uniform(0.05, 2.0))
        ctrl = CascadeSynergeticIntegral(model=model)
        out, before, after, (v, w, v_c, w_c, dv_c, dw_c) = random_step(rng, ctrl)
        e_v, e_w, psi_v, psi_w, lam_v, lam_w = macro(before, ctrl, v, w, v_c, w_c)
        dv, dw = dynamic_accelerations(model.pack(), v, w, out[5], out[6], 0.0, 0.0)
        # the unfrozen law's torques, from the formulas: do they fit the limit?
        full = feedforward(model, v, w, dv_c - lam_v * e_v - psi_v / ctrl.T_v_s,
                           dw_c - lam_w * e_w - psi_w / ctrl.T_omega_s)
        fit = max(map(abs, wheel_torques(*full))) <= model.max_wheel_torque_Nm
        assert (after[S_Z_V] != before[S_Z_V]) == fit
        if fit:
            continue
        frozen += 1
        for acc, dcmd, psi, T in ((dv, dv_c, psi_v, ctrl.T_v_s), (dw, dw_c, psi_w,
                                                                  ctrl.T_omega_s)):
            assert abs(T * (acc - dcmd) + psi) <= 1e-9 * (T * (abs(acc) + abs(dcmd)) + abs(psi))
    assert frozen > N_RANDOM // 2


@pytest.mark.parametrize("attractor", ["tanh", "rational"])
def test_bounded_wheel_macro_variables_obey_their_bounded_attractor(attractor):
    """With a limit and T_v = T_w = T: chi_W = wheel share of g psi obeys
    T chi' + room tanh(chi / room) = 0 on each wheel, and the wheel torques stay in the limit
    wherever the feedforward leaves each wheel at least MIN_FEEDBACK_SHARE of it."""
    rng = np.random.default_rng(142)
    worst, inside, deep = 0.0, 0, 0
    for _ in range(N_RANDOM):
        limit = rng.uniform(1.0, 30.0)
        model = random_robot(rng, limit=limit)
        T = rng.uniform(0.02, 0.5)
        ctrl = CascadeSynergeticBounded(T_v_s=T, T_omega_s=T, integral_ratio=rng.uniform(0.1, 4),
                                        model=model, attractor=attractor)
        out, before, after, (v, w, v_c, w_c, dv_c, dw_c) = random_step(rng, ctrl)
        e_v, e_w, psi_v, psi_w, lam_v, lam_w = macro(before, ctrl, v, w, v_c, w_c)
        g_v = model.wheel_radius_m * model.linear_inertia_kg / T
        g_w = model.wheel_radius_m / model.half_track_m * model.angular_inertia_kgm2 / T
        chi = wheel_torques(g_v * psi_v, g_w * psi_w)
        integrating = after[S_Z_V] != before[S_Z_V]
        ff = feedforward(model, v, w, dv_c - lam_v * e_v * integrating,
                         dw_c - lam_w * e_w * integrating)
        linear = feedforward(model, v, w, dv_c - lam_v * e_v - psi_v / T,
                             dw_c - lam_w * e_w - psi_w / T)
        assert integrating == (max(map(abs, wheel_torques(*linear))) <= limit)
        dv, dw = dynamic_accelerations(model.pack(), v, w, out[5], out[6], 0.0, 0.0)
        k = lam_v * e_v * integrating, lam_w * e_w * integrating
        dchi = wheel_torques(g_v * (dv - dv_c + k[0]), g_w * (dw - dw_c + k[1]))
        for ffw, c, dc in zip(wheel_torques(*ff), chi, dchi, strict=True):
            room = max(limit + ffw if c > 0 else limit - ffw, MIN_FEEDBACK_SHARE * limit)
            phi = phi_of(attractor, ffw, c, limit)
            worst = max(worst, abs(T * dc + phi) / (abs(T * dc) + abs(phi) + 1e-300))
            deep += abs(c) > room
        if max(map(abs, wheel_torques(*ff))) <= (1 - MIN_FEEDBACK_SHARE) * limit:
            inside += 1
            assert max(map(abs, wheel_torques(out[5], out[6]))) <= limit * (1 + 1e-12)
    assert worst < 1e-9
    assert inside > N_RANDOM // 5 and deep > N_RANDOM // 5  # both regimes were visited


@pytest.mark.parametrize("attractor", ["tanh", "rational"])
def test_bounded_attraction_w_dot_for_unequal_time_constants(attractor):
    """Any T_v, T_w: W = (g_v^2 T_v psi_v^2 + g_w^2 T_w psi_w^2) / 2 has
    W' = -2 sum_W chi_W phi_W(chi_W) < 0 under the bounded law, on the model (d = 0)."""
    rng = np.random.default_rng(143)
    for _ in range(N_RANDOM):
        limit = rng.uniform(1.0, 30.0)
        model = random_robot(rng, limit=limit)
        ctrl = CascadeSynergeticBounded(T_v_s=rng.uniform(0.02, 0.5),
                                        T_omega_s=rng.uniform(0.02, 0.5), model=model,
                                        attractor=attractor)
        out, before, after, (v, w, v_c, w_c, dv_c, dw_c) = random_step(rng, ctrl)
        e_v, e_w, psi_v, psi_w, lam_v, lam_w = macro(before, ctrl, v, w, v_c, w_c)
        Tv, Tw = ctrl.T_v_s, ctrl.T_omega_s
        g_v = model.wheel_radius_m * model.linear_inertia_kg / Tv
        g_w = model.wheel_radius_m / model.half_track_m * model.angular_inertia_kgm2 / Tw
        integrating = after[S_Z_V] != before[S_Z_V]
        dv, dw = dynamic_accelerations(model.pack(), v, w, out[5], out[6], 0.0, 0.0)
        dpsi_v = dv - dv_c + lam_v * e_v * integrating
        dpsi_w = dw - dw_c + lam_w * e_w * integrating
        dW = g_v**2 * Tv * psi_v * dpsi_v + g_w**2 * Tw * psi_w * dpsi_w
        ff = feedforward(model, v, w, dv_c - lam_v * e_v * integrating,
                         dw_c - lam_w * e_w * integrating)
        expected = 0.0
        for ffw, c in zip(wheel_torques(*ff), wheel_torques(g_v * psi_v, g_w * psi_w),
                          strict=True):
            expected -= 2.0 * c * phi_of(attractor, ffw, c, limit)
        assert expected < 0.0
        assert dW == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_without_a_limit_the_bounded_kind_is_the_integral_kind_bit_for_bit():
    runs = {}
    for kind in (INTEGRAL, BOUNDED):
        s, label = sc.load("paper-eight", [f"controller.kind={kind}", "duration_s=20",
                                           "metrics.steady_from_s=10"])
        runs[kind] = sc.Setup.of(s, label).simulate()
    a, b = runs[INTEGRAL], runs[BOUNDED]
    assert np.array_equal(a.tau_right_Nm, b.tau_right_Nm) and np.array_equal(a.x_m, b.x_m)


# --------------------------------------------------------------------------------------------
# sympy derivations against the code


def _model_symbols():
    m_c, m_w, I_c, I_w, I_m, d, R, l = sp.symbols("m_c m_w I_c I_w I_m d R l", positive=True)
    inertia = I_c + m_c * d**2 + 2 * m_w * l**2 + 2 * I_m
    M_v = m_c + 2 * m_w + 2 * I_w / R**2
    M_w = inertia + 2 * l**2 * I_w / R**2
    return (m_c, m_w, I_c, I_w, I_m, d, R, l), M_v, M_w


def _robot_values(robot):
    return (robot.chassis_mass_kg, robot.wheel_mass_kg, robot.chassis_inertia_kgm2,
            robot.wheel_inertia_kgm2, robot.wheel_diameter_inertia_kgm2, robot.com_offset_m,
            robot.wheel_radius_m, robot.half_track_m)


def test_integral_law_matches_sympy_derivation():
    """Solve T psi' + psi = 0, psi = v - v_c + lam z, z' = v - v_c (or z' = 0 when frozen),
    through model (9) with d = 0, for the torques; compare with integral_torques."""
    params, M_v, M_w = _model_symbols()
    m_c, d, R, l = params[0], params[5], params[6], params[7]
    Tv, Tw, lv, lw = sp.symbols("T_v T_w lambda_v lambda_w", positive=True)
    v, w, v_c, w_c, dv_c, dw_c, z_v, z_w, tau_v, tau_w = sp.symbols(
        "v w v_c w_c dv_c dw_c z_v z_w tau_v tau_w")
    dv = (tau_v / R + m_c * d * w**2) / M_v
    dw = ((l / R) * tau_w - m_c * d * v * w) / M_w
    laws = {}
    for integrating in (1, 0):
        psi_v, psi_w = v - v_c + lv * z_v, w - w_c + lw * z_w
        dpsi_v = dv - dv_c + integrating * lv * (v - v_c)
        dpsi_w = dw - dw_c + integrating * lw * (w - w_c)
        sol = sp.solve([Tv * dpsi_v + psi_v, Tw * dpsi_w + psi_w], [tau_v, tau_w], dict=True)
        assert len(sol) == 1
        args = (*params, Tv, Tw, lv, lw, v, w, v_c, w_c, dv_c, dw_c, z_v, z_w)
        laws[integrating] = sp.lambdify(args, (sol[0][tau_v], sol[0][tau_w]), "math")
    rng = np.random.default_rng(144)
    for _ in range(N_RANDOM):
        frozen = rng.random() < 0.5
        robot = random_robot(rng, limit=1e-3 if frozen else math.inf)  # 1e-3: never fits
        T = rng.uniform(0.02, 1.0, 2)
        lam = rng.uniform(0.5, 40, 2)
        state, rates, z = rng.uniform(-3, 3, 4), rng.uniform(-10, 10, 2), rng.uniform(-1, 1, 2)
        cs = np.zeros(N_CTRL_STATE)
        cs[S_Z_V], cs[S_Z_OMEGA] = z
        got = integral_torques(robot.pack(), cs, 0.005, *state, *rates, *T, *lam, True)
        want = laws[0 if frozen else 1](*_robot_values(robot), *T, *lam, *state, *rates, *z)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * (1 + max(map(abs, want))))
        assert (cs[S_Z_V] == z[0]) == frozen


def test_bounded_law_matches_sympy_derivation():
    """Solve T chi_W' + phi_W = 0 on both wheels (T_v = T_w = T) for the torques, phi_W as
    symbols; the feedforward is the same solution at phi = 0; then phi_W = room tanh(chi/room)
    with the room that feedforward leaves. Also W' = -2 sum chi phi for T_v != T_w, symbolically.
    (M_v, M_w as symbols: their expressions are checked with the paper's law.)"""
    m_c, d, R, l, M_v, M_w = sp.symbols("m_c d R l M_v M_w", positive=True)
    T, Tv, Tw, lv, lw = sp.symbols("T T_v T_w lambda_v lambda_w", positive=True)
    v, w, v_c, w_c, dv_c, dw_c, z_v, z_w, tau_v, tau_w, phi_R, phi_L = sp.symbols(
        "v w v_c w_c dv_c dw_c z_v z_w tau_v tau_w phi_R phi_L")
    dv = (tau_v / R + m_c * d * w**2) / M_v
    dw = ((l / R) * tau_w - m_c * d * v * w) / M_w
    psi_v, psi_w = v - v_c + lv * z_v, w - w_c + lw * z_w
    dpsi_v, dpsi_w = dv - dv_c + lv * (v - v_c), dw - dw_c + lw * (w - w_c)

    def chi(a, b, gv, gw):  # wheel shares of (g_v a, g_w b)
        return (gv * a + gw * b) / 2, (gv * a - gw * b) / 2

    g_v, g_w = R * M_v / T, R / l * M_w / T
    chi_R, chi_L = chi(psi_v, psi_w, g_v, g_w)
    dchi_R, dchi_L = chi(dpsi_v, dpsi_w, g_v, g_w)
    sol = sp.solve([T * dchi_R + phi_R, T * dchi_L + phi_L], [tau_v, tau_w], dict=True)
    assert len(sol) == 1
    args = (m_c, d, R, l, M_v, M_w, T, lv, lw, v, w, v_c, w_c, dv_c, dw_c, z_v, z_w)
    law = sp.lambdify((*args, phi_R, phi_L), (sol[0][tau_v], sol[0][tau_w]), "math")
    chis = sp.lambdify(args, (chi_R, chi_L), "math")
    # for unequal T: applied torques = feedforward - (phi_R + phi_L, phi_R - phi_L)
    ff = sp.solve([dpsi_v, dpsi_w], [tau_v, tau_w], dict=True)[0]
    gv2, gw2 = R * M_v / Tv, R / l * M_w / Tw
    applied = {tau_v: ff[tau_v] - (phi_R + phi_L), tau_w: ff[tau_w] - (phi_R - phi_L)}
    dW = (gv2**2 * Tv * psi_v * dpsi_v + gw2**2 * Tw * psi_w * dpsi_w).subs(applied)
    c_R, c_L = chi(psi_v, psi_w, gv2, gw2)
    assert sp.cancel(dW + 2 * (c_R * phi_R + c_L * phi_L)) == 0
    rng = np.random.default_rng(145)
    for _ in range(N_RANDOM):
        limit = rng.uniform(1.0, 30.0)
        robot = random_robot(rng, limit=limit)
        Ts, lam = rng.uniform(0.02, 0.5), rng.uniform(0.5, 40, 2)
        state, rates = rng.uniform(-1, 1, 4), rng.uniform(-2, 2, 2)
        z = rng.uniform(-0.01, 0.01, 2)
        values = (robot.chassis_mass_kg, robot.com_offset_m, robot.wheel_radius_m,
                  robot.half_track_m, robot.linear_inertia_kg, robot.angular_inertia_kgm2,
                  Ts, *lam, *state, *rates, *z)
        cs = np.zeros(N_CTRL_STATE)
        cs[S_Z_V], cs[S_Z_OMEGA] = z
        rational = rng.random() < 0.5
        got = bounded_torques(robot.pack(), cs, 0.005, *state, *rates, Ts, Ts, *lam, False,
                              rational)
        ffw = wheel_torques(*law(*values, 0.0, 0.0))  # integrating (anti-windup off here)
        phis = [phi_of("rational" if rational else "tanh", f, c, limit)
                for f, c in zip(ffw, chis(*values), strict=True)]
        want = law(*values, *phis)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * (1 + max(map(abs, want))))


# --------------------------------------------------------------------------------------------
# closed loop: offset, anti-windup


def _steady_rmse(kind, extra=(), seeds=2):
    s, label = sc.load("paper-eight", [f"controller.kind={kind}",
                                       "disturbance.slip.enabled=false", *extra])
    batch = sc.Setup.of(s, label).simulate_batch(
        record=False, seed=[run_seed(s.seed, i) for i in range(seeds)])
    return [r["steady.rmse_position_m"] for r in batch.metric_rows()]


def test_integral_action_removes_the_noise_offset():
    """paper-eight, torque noise (means -1 N, 1 N m), no slips: the paper's law keeps ~7 mm
    (psi_w = -T d2 / M_w); the integral kind is below 1 mm; with the noise's mean alone
    (half-width 0) it is within 10 um (the clean run: 21 um)."""
    assert min(_steady_rmse("cascade-synergetic")) > 6e-3
    assert max(_steady_rmse(INTEGRAL)) < 1e-3
    assert max(_steady_rmse(INTEGRAL, ["disturbance.torque_noise.half_width=0"], 1)) < 1e-5


def step_response(kernel, anti_windup, limit_Nm=1.0, v_c=2.0, duration_s=10.0, dt_s=0.005):
    """The inner loop alone on the model (9) whose wheels clip at limit_Nm: v_c steps from the
    robot's rest to 2 m/s, omega_c = 0. Returns (overshoot [m/s], largest |z_v| [m], time the
    commanded torque exceeds the limit [s], time to reach 99 % [s], final |v - v_c| [m/s])."""
    p = RobotParams(max_wheel_torque_Nm=limit_Nm).pack()
    cs, state = np.zeros(N_CTRL_STATE), (0.0,) * 5
    lam = INTEGRAL_RATIO / 0.1
    v, z, over = [], [], 0
    for _ in range(int(round(duration_s / dt_s))):
        tau_v, tau_w = kernel(p, cs, dt_s, state[3], state[4], v_c, 0.0, 0.0, 0.0, 0.1, 0.1,
                              lam, lam, anti_windup)
        right, left = wheel_torques(tau_v, tau_w)
        over += max(abs(right), abs(left)) > limit_Nm
        tau_v, tau_w = body_torques(saturate(right, limit_Nm), saturate(left, limit_Nm))
        state = step_dynamic(p, *state, tau_v, tau_w, 0.0, 0.0, dt_s, INTEGRATOR_RK4)
        v.append(state[3])
        z.append(cs[S_Z_V])
    v = np.array(v)
    reached = np.flatnonzero(v >= 0.99 * v_c)
    return (v.max() - v_c, np.abs(z).max(), over * dt_s,
            (reached[0] + 1) * dt_s if reached.size else math.inf, abs(v[-1] - v_c))


def bounded_tanh(*args):
    return bounded_torques(*args, False)


def bounded_rational(*args):
    return bounded_torques(*args, True)


@pytest.mark.parametrize("kernel", [integral_torques, bounded_tanh, bounded_rational],
                         ids=["integral", "bounded-tanh", "bounded-rational"])
def test_anti_windup_under_seconds_of_saturation(kernel):
    """1 N m per wheel: 2 m/s takes ~2.7 s at full torque. Without anti-windup z winds up to
    ~2.7 m and v overshoots (by ~1.8-1.9 m/s, still ~1 m/s off at 10 s, for the integral and
    tanh laws; by ~0.8 m/s for the softer rational one); with conditional integration z stays
    below 1 mm, the overshoot below 5 mm/s, and v settles."""
    over, z_max, _, reach_s, final = step_response(kernel, anti_windup=False)
    assert z_max > 2.0 and over > 0.5
    if kernel is not bounded_rational:
        assert over > 1.5 and final > 0.5
    over_aw, z_aw, limited_s, reach_aw_s, final_aw = step_response(kernel, anti_windup=True)
    assert z_aw < 1e-3 and over_aw < 5e-3 and final_aw < 1e-6
    assert over > 100 * over_aw
    assert 2.5 < reach_aw_s < 3.2  # the torque-limited time: saturated for seconds
    if kernel is not integral_torques:
        assert limited_s == 0.0  # its commands stay inside the limit
    else:
        assert limited_s > 2.0


def test_kinds_are_registered_with_their_gains():
    for name, cls, code in ((INTEGRAL, CascadeSynergeticIntegral,
                             CTRL_CASCADE_SYNERGETIC_INTEGRAL),
                            (BOUNDED, CascadeSynergeticBounded,
                             CTRL_CASCADE_SYNERGETIC_BOUNDED)):
        kind = registry.get(name)
        assert kind.cls is cls and kind.code == code and kind.produces_torque
        gains = {g.name: (g.default, g.unit) for g in kind.gains}
        assert gains["integral_ratio"] == (INTEGRAL_RATIO, "1")
        assert gains["T_v_s"] == (0.1, "s") and gains["T_omega_s"] == (0.1, "s")
        assert "anti_windup" in kind.options
    assert "attractor" in registry.get(BOUNDED).options
    ctrl = CascadeSynergeticBounded(T_v_s=0.2, integral_ratio=1.0)
    assert ctrl.pack()[5:8].tolist() == [1.0 / 0.2, 1.0 / 0.1, 1.0]  # lam_v, lam_w, options
    for aw in (False, True):
        for attractor in ("tanh", "rational"):
            code = CascadeSynergeticBounded(anti_windup=aw, attractor=attractor).pack()[7]
            assert unpack_options(code) == (aw, attractor == "rational")
