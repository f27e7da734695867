"""Wheel friction: in the plant (b phi' + c sign(phi') off each wheel's torque) and compensated
by the model-based inner loops (the believed friction's feedforward at the measured speed):
friction 0 is the frictionless robot bit for bit, the closed-loop identities hold with friction
on both sides, and compensation with the true friction removes its effect on tracking."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.controllers import control_step, registry
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.errors import UserError
from syntrack.models import (
    COULOMB_SMOOTHING_RAD_S,
    INTEGRATOR_RK4,
    body_to_wheel,
    dynamic_accelerations,
    friction_feedforward,
    inverse_dynamics,
    inverse_dynamics_of,
    step_dynamic_travel,
)
from syntrack.montecarlo import run_seed
from syntrack.robot import RobotParams

N_RANDOM = 300
# the model-based kinds (those whose inner loop goes through the model), without a torque
# limit: with one, the bounded kind's feedback room depends on the feedforward, friction in it
MODEL_BASED = ("cascade-synergetic", "cascade-synergetic-fd", "cascade-computed-torque",
               "cascade-smc", "cascade-pi", "cascade-synergetic-integral",
               "cascade-synergetic-bounded")


def _robot(rng, **friction) -> RobotParams:
    m = rng.uniform(5.0, 60.0)
    return RobotParams(mass_kg=m, wheel_mass_kg=rng.uniform(0.01, 0.3) * m,
                       chassis_inertia_kgm2=rng.uniform(0.05, 3.0),
                       wheel_inertia_kgm2=rng.uniform(1e-4, 0.02),
                       wheel_diameter_inertia_kgm2=rng.uniform(1e-4, 0.02),
                       com_offset_m=rng.uniform(1e-3, 0.3), wheel_radius_m=rng.uniform(0.03, 0.3),
                       half_track_m=rng.uniform(0.08, 0.6), **friction)


def _moving(rng, robot: RobotParams, low_rad_s: float = 2.0):
    """(v, omega) whose wheel speeds both exceed low_rad_s in size (where the controller's
    smooth sign is the plant's sign to the last bit: tanh(x) = 1.0 from x = 19.1)."""
    while True:
        v, w = rng.uniform(-3, 3, 2)
        right, left = body_to_wheel(v, w, robot.wheel_radius_m, robot.half_track_m)
        if min(abs(right), abs(left)) > low_rad_s:
            return v, w


def test_zero_friction_is_the_frictionless_robot_bit_for_bit():
    rng = np.random.default_rng(1)
    for _ in range(N_RANDOM):
        robot = _robot(rng)
        assert robot.viscous_Nm_s_rad == 0.0 and robot.coulomb_Nm == 0.0
        p = robot.pack()
        v, w, tau_v, tau_w = rng.uniform(-3, 3, 4)
        mcd, r, l_ = robot.chassis_mass_kg * robot.com_offset_m, robot.wheel_radius_m, \
            robot.half_track_m
        want = ((tau_v / r + mcd * w * w - 0.5) / robot.linear_inertia_kg,
                (l_ / r * tau_w - mcd * v * w - 0.25) / robot.angular_inertia_kgm2)
        assert dynamic_accelerations(p, v, w, tau_v, tau_w, 0.5, 0.25) == want
        for args in ((v, w, tau_v, tau_w), (0.0, -0.0, 0.0, -0.0)):  # zeros' signs kept
            got = inverse_dynamics(p, *args)
            want = inverse_dynamics_of(mcd, r, r / l_, robot.linear_inertia_kg,
                                       robot.angular_inertia_kgm2, *args)
            assert [(x, math.copysign(1.0, x)) for x in got] == [
                (x, math.copysign(1.0, x)) for x in want]


def test_the_plant_loses_each_wheels_friction_torque():
    rng = np.random.default_rng(2)
    for _ in range(N_RANDOM):
        b, c = rng.uniform(0, 0.5), rng.uniform(0, 2)
        robot = _robot(rng, viscous_Nm_s_rad=b, coulomb_Nm=c)
        bare = robot.replace(viscous_Nm_s_rad=0.0, coulomb_Nm=0.0)
        v, w, tau_r, tau_l = rng.uniform(-3, 3, 4)
        right, left = body_to_wheel(v, w, robot.wheel_radius_m, robot.half_track_m)
        f_r, f_l = b * right + c * np.sign(right), b * left + c * np.sign(left)
        got = dynamic_accelerations(robot.pack(), v, w, tau_r + tau_l, tau_r - tau_l, 0.0, 0.0)
        want = dynamic_accelerations(bare.pack(), v, w, (tau_r - f_r) + (tau_l - f_l),
                                     (tau_r - f_r) - (tau_l - f_l), 0.0, 0.0)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11)
    # a wheel at rest feels no Coulomb torque (sign 0), and a robot coasting slows down
    still = RobotParams(coulomb_Nm=1.0).pack()
    assert dynamic_accelerations(still, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)
    p = RobotParams(viscous_Nm_s_rad=0.2, coulomb_Nm=0.3).pack()
    state = (0.0, 0.0, 0.0, 1.0, 0.0)
    for _ in range(200):
        state = step_dynamic_travel(p, *state, 0.0, 0.0, 0.0, 0.0, 0.005, INTEGRATOR_RK4)[:5]
    assert 0.0 < state[3] < 0.9


def test_the_feedforward_is_the_believed_friction_with_a_smooth_sign():
    robot = RobotParams(viscous_Nm_s_rad=0.1, coulomb_Nm=0.5)
    p = robot.pack()
    v, w = 0.5, 1.0
    right, left = body_to_wheel(v, w, robot.wheel_radius_m, robot.half_track_m)
    f_r = 0.1 * right + 0.5 * math.tanh(right / COULOMB_SMOOTHING_RAD_S)
    f_l = 0.1 * left + 0.5 * math.tanh(left / COULOMB_SMOOTHING_RAD_S)
    assert friction_feedforward(p, v, w) == (f_r + f_l, f_r - f_l)
    bare = inverse_dynamics(RobotParams().pack(), v, w, 0.3, -0.2)
    assert inverse_dynamics(p, v, w, 0.3, -0.2) == (bare[0] + f_r + f_l, bare[1] + f_r - f_l)
    # at rest the feedforward vanishes smoothly: no chattering between +c and -c
    phi = 1e-4 / robot.wheel_radius_m  # each wheel's speed [rad/s] at 0.1 mm/s
    linear = 2 * phi * (0.1 + 0.5 / COULOMB_SMOOTHING_RAD_S)  # the slope of tanh at 0
    assert friction_feedforward(p, 1e-4, 0.0)[0] == pytest.approx(linear, rel=1e-4)


def _control(kind, ctrl, v, w, cs, args):
    xr, yr, thr, vr, wr, dvr, dwr, x, y, th = args
    return control_step(kind, ctrl.pack(), cs, 0.005, xr, yr, thr, vr, wr, dvr, dwr, x, y, th,
                        v, w)


@pytest.mark.parametrize("name", MODEL_BASED)
def test_with_friction_on_both_sides_the_closed_loop_is_the_frictionless_one(name):
    """Every model-based inner loop, its model's friction the plant's: at any state the plant's
    accelerations (and the controller's memory) are those of the frictionless loop, so each
    identity the laws were derived from (T psi' + psi = 0, the backstepping W', the reaching
    law, ...: test_controllers.py, test_baselines.py, test_synergetic_extensions.py) holds
    with friction as it does without."""
    kind = registry.get(name)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(N_RANDOM):
        bare = _robot(rng)
        robot = bare.replace(viscous_Nm_s_rad=rng.uniform(0, 0.5), coulomb_Nm=rng.uniform(0, 2))
        v, w = _moving(rng, robot)
        args = (*rng.uniform(-3, 3, 3), rng.uniform(0.1, 2), *rng.uniform(-1, 1, 3),
                *rng.uniform(-3, 3, 3))
        memory = rng.uniform(-0.1, 0.1, N_CTRL_STATE)
        memory[[2, 7]] = 1.0  # finite-difference and shaping memory present
        out = {}
        for label, model in (("bare", bare), ("friction", robot)):
            ctrl = kind.build(model=model)
            cs = memory.copy()
            step = _control(ctrl.kind, ctrl, v, w, cs, args)
            acc = dynamic_accelerations(model.pack(), v, w, step[5], step[6], 0.0, 0.0)
            out[label] = (np.array(acc), cs, step[:5])
        scale = 1.0 + np.abs(out["bare"][0]).max()
        worst = max(worst, np.abs(out["friction"][0] - out["bare"][0]).max() / scale)
        np.testing.assert_array_equal(out["friction"][2], out["bare"][2])  # errors, command
        np.testing.assert_allclose(out["friction"][1], out["bare"][1], rtol=1e-12, atol=1e-12)
    assert worst < 1e-11


def test_plain_pi_has_no_feedforward_of_friction_either():
    robot = RobotParams(viscous_Nm_s_rad=0.3, coulomb_Nm=1.0)
    kind = registry.get("cascade-pi")
    args = (0.1, 0.2, 0.3, 1.0, 0.2, 0.1, 0.0, 0.0, 0.0, 0.2)
    steps = [_control(c.kind, c, 1.0, 0.3, np.zeros(N_CTRL_STATE), args)
             for c in (kind.build(model=robot, feedforward=False),
                       kind.build(model=RobotParams(), feedforward=False))]
    assert steps[0][5:7] == steps[1][5:7]


def test_friction_is_refused_below_zero_and_named():
    with pytest.raises(UserError, match="robot.viscous_Nm_s_rad"):
        RobotParams(viscous_Nm_s_rad=-0.1)
    with pytest.raises(UserError, match="robot.coulomb_Nm"):
        RobotParams(coulomb_Nm=math.inf)


FRICTION = ["robot.viscous_Nm_s_rad=0.1", "robot.coulomb_Nm=1.0"]  # [controller.model] mirrors


def _steady_rmse_m(kind: str, extra: list[str]) -> float:
    s, label = sc.load("paper-eight", [f"controller.kind={kind}", "disturbance.slip.enabled=false",
                                       "disturbance.torque_noise.enabled=false", *extra])
    batch = sc.Setup.of(s, label).simulate_batch(record=False, seed=[run_seed(s.seed, 0)])
    return batch.metric_rows()[0]["steady.rmse_position_m"]


@pytest.mark.parametrize("kind", ["cascade-synergetic", "cascade-computed-torque"])
def test_compensating_the_true_friction_removes_its_effect_on_tracking(kind):
    """paper-eight, clean: b = 0.1 N m s/rad and c = 1 N m per wheel (about 2 N m a wheel at
    the eight's speeds). Uncompensated (the model believes none) the friction costs the
    paper's law 80 mm of steady RMSE (21 um without friction); compensated with the true
    values, 30 um: more than 99.9 % of its effect is gone (what is left: the friction moves
    within a 5 ms step, the feedforward is held over it)."""
    clean = _steady_rmse_m(kind, [])
    compensated = _steady_rmse_m(kind, FRICTION)
    uncompensated = _steady_rmse_m(kind, [*FRICTION, "controller.model.viscous_Nm_s_rad=0",
                                          "controller.model.coulomb_Nm=0"])
    assert uncompensated > 1000 * clean
    assert compensated < 2 * clean
    assert compensated - clean < 1e-3 * (uncompensated - clean)



@pytest.mark.parametrize("extra", [[], ["robot.coulomb_Nm=0.5"],
                                   ["controller.model.viscous_Nm_s_rad=0.1"]])
def test_a_robot_with_friction_runs_outside_the_simd_lanes(extra):
    """The lanes step the frictionless plant: friction in the plant or in the controller's
    model sends a robot to the scalar loop (libm; "poly", the lanes' alone, is refused)."""
    from syntrack.batch_routes import transcendentals_used

    s, label = sc.load("paper-eight", extra)
    setup = sc.Setup.of(s, label)
    assert transcendentals_used("auto", setup.controller, setup.plant) == (
        "libm" if extra else "poly")
    if extra:
        with pytest.raises(UserError, match="no wheel friction"):
            transcendentals_used("poly", setup.controller, setup.plant)
