"""The MuJoCo plant logs its wheel joints (results.LOG_SIGNALS' last four): the hinges' angles
from 0 and their speeds, which roll with the chassis, slips turning none."""

import numpy as np

from syntrack import scenario as sc


def test_the_mujoco_wheels_are_its_joints_and_they_roll(mujoco):
    s, label = sc.load("mujoco-eight", ["duration_s=20", "metrics.steady_from_s=5"])
    r = sc.Setup.of(s, label).simulate()
    R, l = s.robot.wheel_radius_m, s.robot.half_track_m
    assert r.phi_right_rad[0] == 0.0 and r.phi_left_rad[0] == 0.0
    assert len(r.slip_times_s) > 0 and np.max(np.abs(r.phi_left_rad)) > 10.0
    # the joints' speeds are the chassis' (v +- l omega) / R within the tyres' creep, but where
    # they skid (mujoco-eight's torques spin them for moments: 80 rad/s more at t = 2.7 s)
    for side, sign in (("right", 1.0), ("left", -1.0)):
        rolling = (r.v_m_s + sign * l * r.omega_rad_s) / R
        speed = r[f"omega_wheel_{side}_rad_s"]
        assert np.percentile(np.abs(speed - rolling), 90) < 0.002 * np.max(np.abs(rolling))
        # the angle is the integral of the joint's speed: the trapezoid over a control period
        # (5 physics steps: the contacts' chatter and the skids between the samples make its
        # error); a slip that turned a wheel would show as its jump
        phi = r[f"phi_{side}_rad"]
        trapezoid = 0.5 * (speed[1:] + speed[:-1]) * s.dt_s
        assert np.percentile(np.abs(np.diff(phi) - trapezoid), 90) < 1e-3
        assert abs(np.sum(trapezoid) - phi[-1]) < 1e-3 * abs(phi[-1])
