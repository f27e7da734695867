"""The wheels every compiled plant logs (results.LOG_SIGNALS' last four): speeds (v +- l omega)
/ R of the true robot, angles their integral from 0, exact on closed-form motion, unturned by
slips, the same bit for bit in the scalar loop and the SIMD lanes, and true values whatever the
sensors."""

from __future__ import annotations

import numpy as np
import pytest

from syntrack import lanes, scenario
from syntrack.controllers import CascadeSynergetic, KinematicController
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.models import DynamicPlant, KinematicPlant
from syntrack.results import LOG_SIGNALS, SIGNALS
from syntrack.robot import RobotParams
from syntrack.sensors import Sensors
from syntrack.simulate import simulate
from syntrack.trajectories import Line

WHEELS = ("phi_right_rad", "phi_left_rad", "omega_wheel_right_rad_s", "omega_wheel_left_rad_s")
ROBOT = RobotParams(wheel_radius_m=0.1025, half_track_m=0.175)  # not the paper's R and l
QUIET = dict(torque_noise=TorqueNoise(enabled=False), slips=Slips(enabled=False))


def test_the_wheel_columns_come_last_in_their_order():
    assert LOG_SIGNALS[-4:] == WHEELS


@pytest.mark.parametrize("transcendentals", ["libm", "poly"])  # the scalar loop, the lanes
def test_a_straight_line_at_constant_speed_turns_both_wheels_by_v_t_over_r(transcendentals):
    speed = 0.8
    r = simulate(Line(speed_m_s=speed), CascadeSynergetic(), DynamicPlant(ROBOT),
                 initial_state=(0.0, 0.0, 0.0, speed, 0.0), duration_s=5.0, dt_s=0.005,
                 steady_from_s=1.0, transcendentals=transcendentals, **QUIET)
    assert r.transcendentals == transcendentals
    assert np.max(np.abs(r.omega_rad_s)) < 1e-12 and np.max(np.abs(r.v_m_s - speed)) < 1e-12
    expected = speed * r.t_s / ROBOT.wheel_radius_m
    for side in ("right", "left"):
        np.testing.assert_allclose(r[f"phi_{side}_rad"], expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(r[f"omega_wheel_{side}_rad_s"],
                                   speed / ROBOT.wheel_radius_m, rtol=1e-12)
    assert r.phi_right_rad[0] == 0.0  # from 0 at t = 0


def test_a_turn_on_the_spot_turns_the_wheels_apart_by_l_theta_over_r():
    """A reference standing still at the origin, the kinematic robot on it facing 1 rad away:
    it turns on the spot (v = 0 exactly), its wheels by +-l (theta - theta_0) / R. (The
    dynamic plant's turns roll too: the general rolling test below.)"""
    r = simulate(Line(speed_m_s=0.0), KinematicController(), KinematicPlant(ROBOT),
                 initial_state=(0.0, 0.0, 1.0), duration_s=8.0, dt_s=0.005, steady_from_s=1.0,
                 **QUIET)
    assert np.all(r.v_m_s == 0.0) and np.all(r.x_m == 0.0) and np.all(r.y_m == 0.0)
    turned = r.theta_rad - 1.0
    assert abs(turned[-1]) > 0.5  # it did turn
    arc = ROBOT.half_track_m / ROBOT.wheel_radius_m
    np.testing.assert_allclose(r.phi_right_rad, arc * turned, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(r.phi_left_rad, -arc * turned, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(r.omega_wheel_right_rad_s, arc * r.omega_rad_s, rtol=1e-12,
                               atol=1e-9)


def _assert_rolling(r, robot: RobotParams, theta_0: float):
    """The wheels of a run on a compiled plant: speeds (v +- l omega) / R of the true state,
    angles apart by 2 l (theta - theta_0) / R, the true heading's whatever the slips."""
    R, l = robot.wheel_radius_m, robot.half_track_m
    np.testing.assert_allclose(r.omega_wheel_right_rad_s, (r.v_m_s + l * r.omega_rad_s) / R,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.omega_wheel_left_rad_s, (r.v_m_s - l * r.omega_rad_s) / R,
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose((r.phi_right_rad - r.phi_left_rad) * R / (2 * l),
                               r.theta_rad - theta_0, rtol=1e-10, atol=1e-10)
    # the mean angle is the distance rolled: its rate the speed (the trapezoid to O(dt^2); a
    # slip turning the wheels would show as its jump over dt, metres a second)
    rolled = 0.5 * (r.phi_right_rad + r.phi_left_rad) * R
    np.testing.assert_allclose(np.diff(rolled) / np.diff(r.t_s),
                               0.5 * (r.v_m_s[1:] + r.v_m_s[:-1]), atol=2e-3)


@pytest.fixture(scope="module")
def disturbed():
    """paper-eight with its torque noise and slips, 170 s: the reference table in two windows
    (trajectories.WINDOW_STEPS), on the paper's robot replaced by ROBOT's R and l."""
    overrides = ["duration_s=170", "transcendentals=libm",
                 f"robot.wheel_radius_m={ROBOT.wheel_radius_m}",
                 f"robot.half_track_m={ROBOT.half_track_m}"]
    return scenario.Setup.of(*scenario.load("paper-eight", overrides))


def test_slips_do_not_turn_the_wheels_and_the_lanes_log_the_scalar_loops_wheels(
        disturbed, monkeypatch):
    in_lanes = disturbed.simulate_batch(record=True, seed=[0, 1])
    with monkeypatch.context() as m:
        m.setattr(lanes, "covers", lambda *args, **kwargs: False)
        scalar = disturbed.simulate_batch(record=True, seed=[0, 1])
    assert np.array_equal(in_lanes.log, scalar.log, equal_nan=True)  # every column, bit for bit
    for i in range(2):
        r = in_lanes.run(i)
        assert len(r.slip_times_s) > 10
        _assert_rolling(r, disturbed.plant.robot, disturbed.scenario.initial.theta_rad)


def test_the_logged_wheels_are_the_true_ones_with_sensor_noise(disturbed):
    sensors = Sensors(source="estimate", encoder_ticks_per_rev=1024, encoder_noise_ticks=2.0,
                      pose_period_s=0.1, pose_noise_m=0.01)
    r = disturbed.simulate_batch(record=True, duration_s=30.0, sensors=sensors).run(0)
    assert np.max(np.abs(r.theta_est_rad - r.theta_rad)) > 1e-4  # the controller saw another
    _assert_rolling(r, disturbed.plant.robot, disturbed.scenario.initial.theta_rad)


def test_the_c_library_in_the_loop_logs_the_same_wheels(disturbed):
    short = dict(record=True, duration_s=10.0, steady_from_s=5.0)
    c = disturbed.simulate_batch(controller_impl="c-double", **short).run(0)
    numba = disturbed.simulate_batch(**short).run(0)
    for name in WHEELS:
        np.testing.assert_array_equal(c[name], numba[name], err_msg=name)
    assert np.any(c.phi_left_rad != 0.0)


def test_the_run_page_lists_every_column_in_order():
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs/commands/run.md").read_text()
    table = page.split("## The columns of timeseries.csv")[1].split("\n## ")[0]
    listed = [name for line in table.splitlines() if line.startswith("- `")
              for name in line[2:].split(":")[0].replace("`", "").replace(" ", "").split(",")]
    assert tuple(listed) == SIGNALS
