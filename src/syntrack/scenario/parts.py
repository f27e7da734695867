"""What a scenario's tables stand for, shared by the schema and `Setup` (components.py): the
[trajectory] kinds, the run options and the [metrics] table with simulate's rules, and the two
components that the schema already needs to resolve the shaping bounds (the robot the
controller believes in, the actuator). It imports neither the schema nor `Setup`; each
function takes the tables it reads.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

from syntrack.actuators import Actuator, DCMotor
from syntrack.constraints import ruled_fields
from syntrack.paths.reference import PathReference
from syntrack.robot import RobotParams
from syntrack.run_options import (
    CONTROLLER_IMPL,
    DT_S,
    DURATION_S,
    INTEGRATOR,
    RECOVERY_THRESHOLD_M,
    SEED,
    STEADY_FROM_S,
    TRANSCENDENTALS,
)
from syntrack.trajectories import Circle, ExpressionReference, FigureEight, Line, Square

REFERENCES = {cls.kind: cls for cls in  # [trajectory] kinds
              (Square, FigureEight, Circle, Line, ExpressionReference, PathReference)}
# simulate_batch's options that a scenario sets, by name, with simulate's rules: the top-level
# keys, and the [metrics] table (the schema generates both from these)
RUN_OPTIONS = {"duration_s": DURATION_S, "dt_s": DT_S, "integrator": INTEGRATOR, "seed": SEED,
               "controller_impl": CONTROLLER_IMPL, "transcendentals": TRANSCENDENTALS}
METRICS_OPTIONS = {"steady_from_s": STEADY_FROM_S, "recovery_threshold_m": RECOVERY_THRESHOLD_M}


def by_name(component, table) -> dict:
    """The values of a component's ruled fields, read from a schema table by field name."""
    return {f.name: getattr(table, f.name) for f in ruled_fields(component)}


def believed_robot(robot, controller) -> RobotParams:
    """The robot the controller believes in: the [robot] table with the [controller] table's
    [controller.model] overrides (a kinematic controller has none)."""
    believed = RobotParams(**robot.model_dump())
    model = getattr(controller, "model", None)
    if model is None:
        return believed
    return believed.replace(**{k: v for k, v in model.model_dump().items() if v is not None})


def actuator_of(table) -> SimpleNamespace:
    """The [actuator] table as objects: actuator, stall torque [N m] and wheel-speed bound
    [rad/s] (inf where none)."""
    a = table
    motor = None
    if a.motor:
        motor = DCMotor(**by_name(DCMotor, a))
    return SimpleNamespace(
        actuator=Actuator(motor, a.max_wheel_speed_rad_s),
        stall_torque_Nm=motor.stall_torque_Nm if motor else math.inf,
        # what bounds the wheel's speed: its limit, or the motor's free speed if lower
        max_wheel_speed_rad_s=min(a.max_wheel_speed_rad_s,
                                  motor.free_speed_rad_s if motor else math.inf),
    )
