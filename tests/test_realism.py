"""Actuators, sensing, delay, command shaping and the realism keys (MuJoCo: tests/needs_mujoco/)."""

import math

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.actuators import SAT_SPEED, SAT_TORQUE, SAT_VOLTAGE, Actuator, DCMotor, actuate
from syntrack.controllers import CascadeSynergetic, KinematicController
from syntrack.controllers.shaping import Shaping
from syntrack.disturbances import Slips
from syntrack.errors import UserError
from syntrack.models import DynamicPlant, KinematicPlant
from syntrack.robot import RobotParams
from syntrack.sensors import Sensors, odometry_arc
from syntrack.simulate import simulate
from syntrack.trajectories import Circle, FigureEight

MOTOR = DCMotor()
AP = Actuator(MOTOR).pack()


# --- actuators ------------------------------------------------------------------------------

def test_dc_motor_torque_speed_line_matches_its_formula():
    m = MOTOR
    assert m.stall_torque_Nm == pytest.approx(38.3 * 0.8 * 0.0255 * 12.0 / 1.0)
    assert m.free_speed_rad_s == pytest.approx(12.0 / (0.0255 * 38.3))
    for speed in np.linspace(-5.0, 12.0, 35):
        line = 38.3 * 0.8 * 0.0255 * (12.0 - 0.0255 * 38.3 * speed) / 1.0
        tau, volt, flags = actuate(AP, math.inf, 1e3, speed)  # asks far more than available
        assert tau == pytest.approx(line, rel=1e-12) and volt == 12.0
        assert flags == SAT_VOLTAGE
        assert m.available_torque_Nm(speed) == pytest.approx(line, rel=1e-12)
        tau_neg, volt_neg, _ = actuate(AP, math.inf, -1e3, speed)
        assert tau_neg == pytest.approx(38.3 * 0.8 * 0.0255 * (-12.0 - 0.0255 * 38.3 * speed))
        assert volt_neg == -12.0


def test_dc_motor_passes_feasible_torques_and_reports_their_voltage():
    for tau_cmd, speed in [(2.0, 3.0), (-1.5, 5.0), (0.0, 8.0), (4.0, -2.0)]:
        tau, volt, flags = actuate(AP, math.inf, tau_cmd, speed)
        current = tau_cmd / (38.3 * 0.8 * 0.0255)
        assert tau == tau_cmd and flags == 0
        assert volt == pytest.approx(1.0 * current + 0.0255 * 38.3 * speed, rel=1e-12)


def test_torque_and_speed_limits_flag_what_they_cut():
    ap = Actuator(max_wheel_speed_rad_s=20.0).pack()
    assert actuate(ap, 10.0, 15.0, 5.0) == (10.0, 0.0, SAT_TORQUE)
    assert actuate(ap, 10.0, -15.0, 5.0) == (-10.0, 0.0, SAT_TORQUE)
    assert actuate(ap, 10.0, 3.0, 20.0) == (0.0, 0.0, SAT_SPEED)  # would speed it up further
    assert actuate(ap, 10.0, -3.0, 20.0) == (-3.0, 0.0, 0)  # braking is allowed
    assert actuate(ap, 10.0, -3.0, -25.0) == (0.0, 0.0, SAT_SPEED)


def test_motor_limits_show_in_a_run_and_its_metrics():
    ref = FigureEight()
    r = simulate(ref, CascadeSynergetic(), DynamicPlant(), initial_state=(0, 2, 0),
                 actuator=Actuator(MOTOR), duration_s=20.0)
    speed_r = (r.v_m_s + 0.164 * r.omega_rad_s) / 0.0975
    available = MOTOR.available_torque_Nm(speed_r)
    assert (r.tau_right_Nm <= available + 1e-9).all()
    assert (np.abs(r.voltage_right_V) <= 12.0 + 1e-12).all()
    saturated = (r.saturation_right != 0) | (r.saturation_left != 0)
    assert saturated.any()
    assert r.metrics.whole["saturated_time_s"] == pytest.approx(saturated[:-1].sum() * 0.005)


# --- sensing and delay ----------------------------------------------------------------------

def test_odometry_integrates_exact_wheel_motion_exactly():
    R, l = 0.0975, 0.164
    x, y, th = 1.0, -2.0, 0.3
    for v, w in [(1.0, 0.5), (0.7, -1.3), (1.2, 0.0), (0.0, 2.0)]:
        dt = 0.05
        dr, dlft = (v + l * w) * dt / R, (v - l * w) * dt / R
        xo, yo, tho = x, y, th
        for k in range(1, 200):
            xo, yo, tho, ds, dth = odometry_arc(xo, yo, tho, dr, dlft, R, l)
            t = k * dt
            if abs(w) > 0:
                xe = x + v / w * (math.sin(th + w * t) - math.sin(th))
                ye = y - v / w * (math.cos(th + w * t) - math.cos(th))
            else:
                xe, ye = x + v * t * math.cos(th), y + v * t * math.sin(th)
            assert (xo, yo, tho) == pytest.approx((xe, ye, th + w * t), abs=1e-11)
        assert (ds, dth) == pytest.approx((v * dt, w * dt), abs=1e-15)


def test_ideal_encoders_estimate_the_true_pose():
    ref = Circle(radius_m=4.0, frequency_rad_s=0.3)
    common = dict(initial_state=(4.0, 0.3, 1.7), duration_s=20.0,
                  sensors=Sensors(source="estimate"))
    r = simulate(ref, KinematicController(), KinematicPlant(), **common)
    # the kinematic plant moves along exact arcs per step (up to RK4's error): odometry follows
    assert np.abs(r.x_est_m - r.x_m).max() < 1e-9 and np.abs(r.y_est_m - r.y_m).max() < 1e-9
    d = simulate(ref, CascadeSynergetic(), DynamicPlant(), **common)
    assert np.abs(d.x_est_m - d.x_m).max() < 1e-4  # within-step curvature changes only
    # v, omega estimated as the last step's increments lag half a step: the inner loop feels it
    # (measured 0.027 m steady RMSE against 2e-5 m with the true state)
    true = simulate(ref, CascadeSynergetic(), DynamicPlant(), initial_state=(4.0, 0.3, 1.7),
                    duration_s=20.0)
    assert true.metrics.steady["rmse_position_m"] < d.metrics.steady["rmse_position_m"] < 0.05


def test_quantised_noisy_encoders_drift_and_a_pose_source_bounds_the_drift():
    ref = FigureEight()
    base = dict(initial_state=(0, 2, 0), duration_s=40.0, seed=3)
    odo = Sensors(source="estimate", encoder_ticks_per_rev=76600, encoder_noise_ticks=2.0)
    r = simulate(ref, CascadeSynergetic(), DynamicPlant(), sensors=odo, **base)
    drift = np.hypot(r.x_est_m - r.x_m, r.y_est_m - r.y_m)
    assert 1e-5 < drift.max() < 0.5
    fused = Sensors(source="estimate", encoder_ticks_per_rev=76600, encoder_noise_ticks=2.0,
                    pose_noise_m=0.01, pose_noise_rad=0.01, pose_period_s=0.1, pose_gain=0.5)
    f = simulate(ref, CascadeSynergetic(), DynamicPlant(), sensors=fused, **base)
    err = np.hypot(f.x_est_m - f.x_m, f.y_est_m - f.y_m)
    assert err[2000:].max() < 0.05
    again = simulate(ref, CascadeSynergetic(), DynamicPlant(), sensors=fused, **base)
    assert np.array_equal(again.x_est_m, f.x_est_m)  # seeded


def test_odometry_misses_slips_and_the_pose_source_sees_them():
    ref = FigureEight()
    common = dict(initial_state=(0, 2, 0), duration_s=12.0, slips=Slips())
    blind = simulate(ref, CascadeSynergetic(), DynamicPlant(),
                     sensors=Sensors(source="estimate"), **common)
    k = 800  # the slip at 4 s
    assert math.hypot(blind.x_est_m[k] - blind.x_m[k],
                      blind.y_est_m[k] - blind.y_m[k]) == pytest.approx(math.sqrt(0.5), abs=1e-3)
    seen = simulate(ref, CascadeSynergetic(), DynamicPlant(),
                    sensors=Sensors(source="estimate", pose_period_s=0.05), **common)
    assert math.hypot(seen.x_est_m[k] - seen.x_m[k], seen.y_est_m[k] - seen.y_m[k]) < 1e-9


@pytest.mark.parametrize("delay", [1, 3, 10])
def test_delay_shifts_the_control_signal_by_k_steps(delay):
    r = simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(), initial_state=(0, 2, 0),
                 duration_s=10.0, sensors=Sensors(delay_steps=delay))
    assert np.array_equal(r.tau_right_Nm[delay:], r.tau_right_cmd_Nm[:-delay])
    assert np.array_equal(r.tau_left_Nm[delay:], r.tau_left_cmd_Nm[:-delay])
    assert (r.tau_right_Nm[:delay] == 0).all()


# --- command shaping --------------------------------------------------------------------------

def test_shaped_commands_respect_their_bounds_and_rates():
    robot = RobotParams(max_wheel_torque_Nm=10.0)
    limits = Shaping.limits_from_robot(robot, max_wheel_speed_rad_s=60.0)
    shaping = Shaping(enabled=True, **limits)
    r = simulate(FigureEight(), CascadeSynergetic(model=robot, shaping=shaping),
                 DynamicPlant(robot), initial_state=(0, 2, 0), duration_s=30.0, slips=Slips())
    assert np.abs(r.v_cmd_m_s).max() <= limits["max_speed_m_s"] + 1e-12
    assert np.abs(r.omega_cmd_rad_s).max() <= limits["max_turn_rate_rad_s"] + 1e-12
    assert np.abs(np.diff(r.v_cmd_m_s)).max() / 0.005 <= limits["max_accel_m_s2"] * (1 + 1e-9)
    assert (np.abs(np.diff(r.omega_cmd_rad_s)).max() / 0.005
            <= limits["max_angular_accel_rad_s2"] * (1 + 1e-9))
    assert limits["max_accel_m_s2"] == pytest.approx(0.3 * 20 / (0.0975 * robot.linear_inertia_kg))
    unshaped = simulate(FigureEight(), CascadeSynergetic(model=robot), DynamicPlant(robot),
                        initial_state=(0, 2, 0), duration_s=30.0, slips=Slips())
    # the point of shaping: the torque budget is (almost) never exceeded
    assert r.metrics.whole["saturated_time_s"] < 0.1 * unshaped.metrics.whole["saturated_time_s"]
    assert r.metrics.whole["max_abs_commanded_wheel_torque_Nm"] < 0.2 * unshaped.metrics.whole[
        "max_abs_commanded_wheel_torque_Nm"]


def test_synergetic_identity_holds_for_the_shaped_command():
    """With shaping, the inner loop tracks (v_s, w_s) and feeds forward exactly the rate at
    which the shaped command moves (v_s(k+1) = v_s(k) + dt v_s'): on the model,
    v' - v_s' = -(v - v_s) / T_v and likewise for omega, for random states."""
    from syntrack.controllers import control_step
    from syntrack.controllers.layout import N_CTRL_STATE, S_SHAPED_INIT, S_SHAPED_OMEGA, S_SHAPED_V
    from syntrack.models import dynamic_accelerations

    rng = np.random.default_rng(7)
    robot = RobotParams()
    ctrl = CascadeSynergetic(model=robot, shaping=Shaping(
        enabled=True, max_speed_m_s=2.0, max_turn_rate_rad_s=1.5, max_accel_m_s2=3.0,
        max_angular_accel_rad_s2=20.0))
    cp, dt = ctrl.pack(), 0.005
    for _ in range(300):
        cs = np.zeros(N_CTRL_STATE)
        v, w = rng.uniform(-1, 2), rng.uniform(-1, 1)
        cs[S_SHAPED_V], cs[S_SHAPED_OMEGA] = rng.uniform(-1.5, 1.5), rng.uniform(-1, 1)
        cs[S_SHAPED_INIT] = 1.0
        before = cs[S_SHAPED_V], cs[S_SHAPED_OMEGA]
        out = control_step(ctrl.kind, cp, cs, dt, *rng.uniform(-3, 3, 3), rng.uniform(0.5, 2),
                           rng.uniform(-0.5, 0.5), 0.0, 0.0, *rng.uniform(-3, 3, 3), v, w)
        _, _, _, v_s, w_s, tau_v, tau_w, _ = out
        assert (v_s, w_s) == before
        rate_v, rate_w = (cs[S_SHAPED_V] - v_s) / dt, (cs[S_SHAPED_OMEGA] - w_s) / dt
        assert abs(rate_v) <= 3.0 + 1e-12 and abs(rate_w) <= 20.0 + 1e-12
        dv, dw = dynamic_accelerations(robot.pack(), v, w, tau_v, tau_w, 0.0, 0.0)
        assert dv - rate_v == pytest.approx(-(v - v_s) / 0.1, abs=1e-9)
        assert dw - rate_w == pytest.approx(-(w - w_s) / 0.1, abs=1e-9)


# --- scenario tables ----------------------------------------------------------------------------

@pytest.mark.parametrize("overrides,expected", [
    (["sensor.source=gps"], "sensor.source: 'gps' is not one of"),
    (["actuator.efficiency=1.5"], "actuator.efficiency: should be less than or equal to 1"),
    (["sensor.delay_steps=-1"], "sensor.delay_steps: should be greater than or equal to 0"),
    (["mujoco.substeps=0"], "mujoco.substeps: should be greater than or equal to 1"),
    (["shaping.max_speed_m_s=-1"], "shaping.max_speed_m_s: should be greater than 0"),
    (["sensor.source=estimate", "sensor.pose_period_s=0.0033"],
     "sensor.pose_period_s: 0.0033 s is not a whole number"),
    (["actuator.gear_ratio=0"], "actuator.gear_ratio: should be greater than 0"),
    (["shaping.bandwith_rad_s=3"], "did you mean 'bandwidth_rad_s'"),
])
def test_realism_keys_are_validated(overrides, expected):
    with pytest.raises(UserError) as info:
        sc.load("paper-eight", overrides)
    assert expected in str(info.value)


def test_shaping_bounds_are_resolved_from_the_robot_in_the_written_scenario():
    s, _ = sc.load("mujoco-eight")
    text = s.to_toml()
    assert "max_accel_m_s2 = 2.2356" in text and "max_turn_rate_rad_s = 2.0013" in text
    assert "max_speed_m_s = 3.51" in text
    again = sc.validate(__import__("tomllib").loads(text), "again")
    assert again.to_toml() == text


def test_beyond_the_free_speed_the_torque_limit_still_holds():
    """Above the free speed the clipped supply voltage brakes: never harder than the limit."""
    tau, volt, flags = actuate(AP, 5.0, 5.0, 60.0)  # wheel dragged to 60 rad/s, 12.3 free
    assert tau == -5.0 and flags == SAT_VOLTAGE | SAT_TORQUE
    gain = 38.3 * 0.8 * 0.0255
    assert volt == pytest.approx(1.0 * tau / gain + 0.0255 * 38.3 * 60.0)
    ap = Actuator(MOTOR, max_wheel_speed_rad_s=10.0).pack()
    tau, volt, flags = actuate(ap, math.inf, 1.0, 10.0)  # speed cut: no current
    assert tau == 0.0 and flags & SAT_SPEED and volt == pytest.approx(0.0255 * 38.3 * 10.0)


@pytest.mark.parametrize("overrides,expected", [
    (["sensor.encoder_noise_ticks=2"], "needs encoder_ticks_per_rev > 0"),
    (["shaping.enabled=true", "shaping.bandwidth_rad_s=500"], "must stay below 2"),
    (["plant=mujoco", "mujoco.caster_friction=2"], "mujoco.caster_friction: 2.0 above"),
])
def test_inconsistent_realism_settings_are_refused(overrides, expected):
    with pytest.raises(UserError, match=expected):
        sc.load("paper-eight", overrides)  # refused when the scenario is validated


def test_a_motor_bounds_the_shaped_speed_by_its_free_speed():
    s, _ = sc.load("paper-eight", ["actuator.motor=true", "shaping.enabled=true"])
    assert s.shaping.max_speed_m_s == pytest.approx(0.6 * 0.0975 * MOTOR.free_speed_rad_s)
    assert s.shaping.max_accel_m_s2 == pytest.approx(
        0.3 * 2 * MOTOR.stall_torque_Nm / (0.0975 * RobotParams().linear_inertia_kg))
