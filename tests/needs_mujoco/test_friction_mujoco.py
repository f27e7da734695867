"""Wheel friction in the MuJoCo plant: the hinges' damping (b) and frictionloss (c)."""

import math

import pytest

from syntrack.mujoco_plant import MuJoCoPlant, _Reader
from syntrack.robot import RobotParams


def coast(mujoco, robot, v0_m_s=1.0, settle=200, steps=1000):
    """(v after settling [m/s], v `steps` physics steps later, their span [s]): no torque,
    frictionless casters, straight ahead."""
    model, data = MuJoCoPlant(robot, caster_friction=0.0).build(0.005, (0, 0, 0, v0_m_s, 0.0))
    reader = _Reader(mujoco, model, data, 0.0)
    for _ in range(settle):
        mujoco.mj_step(model, data)
    v0 = reader.state()[3]
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return v0, reader.state()[3], steps * model.opt.timestep


@pytest.mark.parametrize("b,c", [(0.05, 0.0), (0.0, 0.1), (0.05, 0.1)])
def test_a_coasting_robot_decelerates_as_eq9_with_friction_predicts(mujoco, b, c):
    """Coasting straight, eq. 9 with friction is M_v v' = -(2 / R)(b v / R + c): v decays
    towards -c R / b with rate k = 2 b / (R^2 M_v), or falls at 2 c / (R M_v) without b.

    Tolerance: 1 % of the speed the friction takes away (0.07 to 0.37 m/s here). The contacts
    themselves cost a frictionless robot 2e-5 m/s over the same second, and MuJoCo's
    frictionloss is a soft constraint: both are well within it; a plant that ignored
    friction, or applied it once instead of per wheel, misses by 100 % or 50 %.
    """
    robot = RobotParams().replace(viscous_Nm_s_rad=b, coulomb_Nm=c)
    v0, v1, span_s = coast(mujoco, robot)
    radius, m_v = robot.wheel_radius_m, robot.linear_inertia_kg
    k, a = 2.0 * b / (radius * radius * m_v), 2.0 * c / (radius * m_v)
    if k:
        expected = (v0 + a / k) * math.exp(-k * span_s) - a / k
    else:
        expected = v0 - a * span_s
    assert v1 > 0.0  # still rolling forward: the closed form holds over the whole span
    assert abs(v1 - expected) < 0.01 * (v0 - expected)


def test_friction_on_and_off_differ_and_zero_friction_keeps_the_model_text(mujoco):
    robot = RobotParams()
    plain = MuJoCoPlant(robot).mjcf(0.005)
    assert "damping" not in plain and "frictionloss" not in plain
    assert MuJoCoPlant(robot.replace(viscous_Nm_s_rad=0.0, coulomb_Nm=0.0)).mjcf(0.005) == plain
    with_friction = MuJoCoPlant(robot.replace(viscous_Nm_s_rad=0.05, coulomb_Nm=0.1))
    model, _ = with_friction.build(0.005, (0, 0, 0, 0.0, 0.0))
    wheels = [model.joint(name).dofadr[0] for name in ("right", "left")]
    assert list(model.dof_damping[wheels]) == [0.05, 0.05]
    assert list(model.dof_frictionloss[wheels]) == [0.1, 0.1]
    _, v_free, _ = coast(mujoco, robot, steps=500)
    _, v_friction, _ = coast(mujoco, with_friction.robot, steps=500)
    assert v_free - v_friction > 0.1
