"""Scenario files: a typed schema (pydantic, strict), TOML loading, overrides and validation.

Every key is optional; an omitted key takes the paper's value. A whole scenario is validated
before anything runs; every mistake becomes a `UserError` of one line naming the file, the key
and the problem. `Setup` turns a valid scenario into the components the simulator takes.

One module per concern: `schema` (the tables, generated from the components' ruled fields and
the controller registry), `loading` (files, built-in names, `--set` overrides, one-line
errors), `components` (`Setup`: every component built by field name) and `parts` (what the
tables stand for, which the schema and `Setup` share).
"""

from syntrack.scenario.components import Setup
from syntrack.scenario.loading import (
    BUILTIN_PACKAGE,
    DEFAULT_KINDS,
    UNION_KINDS,
    apply_overrides,
    builtin_scenarios,
    load,
    parse_override,
    read_source,
    validate,
)
from syntrack.scenario.parts import REFERENCES
from syntrack.scenario.schema import (
    CONTROLLER_KINDS,
    CONTROLLER_SPECS,
    DEFAULT_CONTROLLER,
    RULE,
    SHAPING_BOUNDS,
    TRAJECTORY_KINDS,
    ActuatorSpec,
    CircleSpec,
    ComputedTorqueSpec,
    ControllerSpec,
    DisturbanceSpec,
    ExpressionSpec,
    FigureEightSpec,
    InitialSpec,
    KinematicSpec,
    LineSpec,
    MetricsSpec,
    MuJoCoSpec,
    PISpec,
    RobotOverrides,
    RobotSpec,
    Scenario,
    SensorSpec,
    ShapingSpec,
    SlipSpec,
    SMCSpec,
    SquareSpec,
    SynergeticFDSpec,
    SynergeticSpec,
    TorqueNoiseSpec,
    TrajectorySpec,
    controller_spec,
)

__all__ = [
    "BUILTIN_PACKAGE", "CONTROLLER_KINDS", "CONTROLLER_SPECS", "DEFAULT_CONTROLLER",
    "DEFAULT_KINDS", "REFERENCES", "RULE", "SHAPING_BOUNDS", "TRAJECTORY_KINDS", "UNION_KINDS",
    "ActuatorSpec", "CircleSpec", "ComputedTorqueSpec", "ControllerSpec", "DisturbanceSpec",
    "ExpressionSpec", "FigureEightSpec", "InitialSpec", "KinematicSpec", "LineSpec",
    "MetricsSpec", "MuJoCoSpec", "PISpec", "RobotOverrides", "RobotSpec", "SMCSpec", "Scenario",
    "SensorSpec", "Setup", "ShapingSpec", "SlipSpec", "SquareSpec", "SynergeticFDSpec",
    "SynergeticSpec", "TorqueNoiseSpec", "TrajectorySpec", "apply_overrides",
    "builtin_scenarios", "controller_spec", "load", "parse_override", "read_source", "validate",
]
