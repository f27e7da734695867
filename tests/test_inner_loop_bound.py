"""The ideal inner loop of docs/synergetic-extensions.md (MuJoCo section): mujoco-square and
mujoco-eight on the kinematic plant, the same outer loop, shaping and slips. It is a fair bound
for every inner loop only if it delivers the shaped command exactly and never needs more than
the actuators' wheel-speed limit (which the kinematic plant does not apply)."""

from __future__ import annotations

import pytest

from syntrack import scenario as sc
from syntrack.models import body_to_wheel

IDEAL = ["plant=kinematic", "controller.kind=kinematic", "disturbance.torque_noise.enabled=false"]


@pytest.mark.parametrize("name", ["mujoco-square", "mujoco-eight"])
def test_ideal_inner_loop_delivers_the_shaped_command_within_the_wheel_speed_limit(name):
    scenario, label = sc.load(name, IDEAL)
    setup = sc.Setup.of(scenario, label)
    r = setup.simulate()
    assert not r.diverged
    # delivered exactly: the state's velocities are the (shaped) command of the step before
    assert (r.v_m_s[1:] == r.v_cmd_m_s[:-1]).all()
    assert (r.omega_rad_s[1:] == r.omega_cmd_rad_s[:-1]).all()
    shaping = scenario.shaping
    assert shaping.enabled
    assert abs(r.omega_cmd_rad_s).max() <= shaping.max_turn_rate_rad_s * (1 + 1e-12)
    robot = scenario.robot
    right, left = body_to_wheel(r.v_cmd_m_s, r.omega_cmd_rad_s, robot.wheel_radius_m,
                                robot.half_track_m)
    limit = scenario.actuator.max_wheel_speed_rad_s
    assert max(abs(right).max(), abs(left).max()) <= limit * (1 + 1e-12)
    # the slips were applied: the error jumps by the slip's 0.71 m in the steady window
    assert r.position_error_m[r.t_s >= scenario.metrics.steady_from_s].max() > 0.7
