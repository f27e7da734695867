"""The ideal inner loop of docs/synergetic-extensions.md (MuJoCo section): mujoco-square and
mujoco-eight on the kinematic plant, the same outer loop, shaping and slips. It is a fair bound
for every inner loop only if it delivers the shaped command exactly and never needs more than
the actuators' wheel-speed limit (which the kinematic plant does not apply). Also
scripts/inner_loop_bound.py's variants."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.models import body_to_wheel

ROOT = Path(__file__).resolve().parents[1]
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


_spec = importlib.util.spec_from_file_location("inner_loop_bound",
                                               ROOT / "scripts" / "inner_loop_bound.py")
inner_loop_bound = sys.modules.setdefault("inner_loop_bound",
                                          importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(inner_loop_bound)


def test_unlimited_variant_keeps_the_scenarios_shaping_bounds_and_lifts_the_limit():
    variants = inner_loop_bound.variants("mujoco-square")
    base, _ = sc.load("mujoco-square")
    lifted, _ = sc.load("mujoco-square", variants["unlimited"])
    assert math.isinf(lifted.robot.max_wheel_torque_Nm)
    assert not lifted.disturbance.torque_noise.enabled
    for bound in inner_loop_bound.SHAPING_BOUNDS:  # the 10 N m scenario's, not inf's
        assert getattr(lifted.shaping, bound) == getattr(base.shaping, bound) < math.inf
    assert lifted.actuator.max_wheel_speed_rad_s == base.actuator.max_wheel_speed_rad_s
    assert {"ideal", "ideal-noacc", "ideal-noslip", "dynamic.cascade-synergetic",
            "dynamic.cascade-synergetic-bounded"} <= set(variants)


def test_anti_windup_never_acts_under_the_default_shaping():
    """The doc's claim behind 'anti_windup = false' changing nothing: the linear law always
    fits the limit on mujoco-square's dynamic stand-in, so the runs are the same bit for bit."""
    variants = inner_loop_bound.variants("mujoco-square")
    runs = [sc.Setup.of(*sc.load("mujoco-square", variants[v])).simulate()
            for v in ("dynamic.cascade-synergetic-bounded", "bounded.anti_windup-false")]
    for column in ("x_m", "y_m", "tau_right_cmd_Nm", "tau_left_cmd_Nm"):
        assert np.array_equal(runs[0][column], runs[1][column])
