"""The scenario schema: one strict pydantic table per component, generated from the component's
ruled fields (`constraints.ruled`: the same default, rule and message as the component's own
check), and `Scenario`, the whole file. Controller tables come from the controller registry.
"""

from __future__ import annotations

import dataclasses
import inspect
import typing
from pathlib import Path
from typing import Annotated, Any, Literal

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    ValidationInfo,
    create_model,
    model_validator,
)

from syntrack.actuators import Actuator, DCMotor
from syntrack.constraints import EACH, FLAG, Flag, OneOf, PlainName, Rule, ruled_fields
from syntrack.constraints import RULE as RULE
from syntrack.controllers import registry
from syntrack.controllers.shaping import Shaping
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.errors import UserError
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.paths.reference import PathReference
from syntrack.robot import RobotParams
from syntrack.run_options import INITIAL_STATE
from syntrack.scenario.parts import (
    METRICS_OPTIONS,
    REFERENCES,
    RUN_OPTIONS,
    actuator_of,
    believed_robot,
)
from syntrack.sensors import Sensors
from syntrack.simulate import simulate_batch

SHAPING_BOUNDS = ("max_speed_m_s", "max_turn_rate_rad_s", "max_accel_m_s2",
                  "max_angular_accel_rad_s2")  # omitted: resolved from the robot's limits


def _annotation(rule: Rule, optional: bool = False):
    """A schema type that applies `rule` (None passes when `optional`): the same check, and the
    same message, as the component's own __post_init__."""

    def apply(value):
        if optional and value is None:
            return None
        problem = rule.problem(value)
        if problem is not None:
            raise ValueError(problem)
        return rule.normalise(value)

    base = (bool if isinstance(rule, Flag) else str if isinstance(rule, OneOf | PlainName)
            else int if rule.integer else float)  # the type the value has once checked
    return Annotated[base | None if optional else base, PlainValidator(apply)]


def _fields(component, *, optional: tuple[str, ...] = (), exclude: tuple[str, ...] = ()) -> dict:
    """Schema fields for a component's ruled fields: its rule and its default (one source for
    both); the names in `optional` default to None instead."""
    return {f.name: (_annotation(f.metadata[RULE], f.name in optional),
                     None if f.name in optional else f.default)
            for f in ruled_fields(component) if f.name not in exclude}


def _rule_fields(rules: dict[str, Rule], defaults: dict[str, Any]) -> dict:
    return {name: (_annotation(rule), defaults[name]) for name, rule in rules.items()}


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def _table(model_name: str, doc: str, /, *parts: dict, base: type[BaseModel] = _Table,
           **fields):
    return create_model(model_name, __base__=base, __doc__=doc, **fields,
                        **{k: v for part in parts for k, v in part.items()})


RobotSpec = _table("RobotSpec", "[robot]: the plant's parameters (units in the names).",
                   _fields(RobotParams))
RobotOverrides = _table(
    "RobotOverrides",
    "[controller.model]: what the controller believes, where it differs from [robot].",
    _fields(RobotParams, optional=tuple(RobotSpec.model_fields)),
)


class _TorqueController(_Table):
    model: RobotOverrides = RobotOverrides()


def _kind(name: str, *others: str):
    return (Literal[name, *others], name)


def _spec_name(kind: registry.ControllerKind) -> str:
    return "".join(part.title() for part in kind.name.split("-")) + "Spec"


def controller_spec(kind: registry.ControllerKind) -> type[BaseModel]:
    """The [controller] table of a registered kind: its class's ruled fields (less those the
    kind fixes), and [controller.model] for a torque controller."""
    return _table(_spec_name(kind), kind.doc, _fields(kind.cls, exclude=tuple(kind.fixed)),
                  base=_TorqueController if kind.produces_torque else _Table,
                  kind=_kind(*kind.names))


CONTROLLER_SPECS = {kind.name: controller_spec(kind) for kind in registry.kinds()}
CONTROLLER_KINDS = {name: CONTROLLER_SPECS[kind.name]
                    for kind in registry.kinds() for name in kind.names}
ControllerSpec = Annotated[typing.Union[tuple(CONTROLLER_SPECS.values())],  # noqa: UP007
                           Field(discriminator="kind")]
DEFAULT_CONTROLLER = "cascade-synergetic"
KinematicSpec = CONTROLLER_SPECS["kinematic"]  # the built-ins' tables, by their old names
SynergeticSpec = CONTROLLER_SPECS["cascade-synergetic"]
SynergeticFDSpec = CONTROLLER_SPECS["cascade-synergetic-fd"]
PISpec = CONTROLLER_SPECS["cascade-pi"]
ComputedTorqueSpec = CONTROLLER_SPECS["cascade-computed-torque"]
SMCSpec = CONTROLLER_SPECS["cascade-smc"]

def _reference_fields(cls) -> dict:
    """Schema fields for a reference class's fields, in declaration order: a ruled field, a
    mapping of values each with its rule (`ruled_each`, empty by default), or a required str."""
    hints, out = typing.get_type_hints(cls), {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if RULE in f.metadata:
            out[f.name] = (_annotation(f.metadata[RULE]), f.default)
        elif EACH in f.metadata:
            out[f.name] = (dict[str, _annotation(f.metadata[EACH])], {})
        elif hints[f.name] is str and f.default is dataclasses.MISSING:
            out[f.name] = (str, ...)
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: no scenario key for this field")
    return out


def _reference_spec(cls) -> type[BaseModel]:
    """The [trajectory] table of a reference class: its fields, tagged by its `kind`."""
    name = "".join(part.title() for part in cls.kind.split("-")) + "Spec"  # ExpressionSpec ..
    return _table(name, (cls.__doc__ or "").strip().splitlines()[0],
                  _reference_fields(cls), kind=_kind(cls.kind))


def _waypoints(value):
    """[[x, y], ...] of numbers -> a tuple of (x, y) floats."""
    ok = isinstance(value, list | tuple) and all(
        isinstance(p, list | tuple) and len(p) == 2
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p)
        for p in value)
    if not ok:
        raise ValueError(f"expected a list of [x, y] pairs of numbers, got {value!r}")
    return tuple((float(x), float(y)) for x, y in value)


# [trajectory] kind "path": waypoints (pairs) or a file, and the robot and wheel-speed limit it
# is planned for, resolved from [robot], [controller.model] and [actuator] where left out
PathSpec = _table(
    "PathSpec", (PathReference.__doc__ or "").strip().splitlines()[0],
    _fields(PathReference, optional=("max_wheel_speed_rad_s",)), kind=_kind(PathReference.kind),
    waypoints_m=(Annotated[tuple, PlainValidator(_waypoints)], ()), file=(str, ""),
    robot=(RobotSpec | None, None))
TRAJECTORY_KINDS = {kind: PathSpec if cls is PathReference else _reference_spec(cls)
                    for kind, cls in REFERENCES.items()}
TrajectorySpec = Annotated[typing.Union[tuple(TRAJECTORY_KINDS.values())],  # noqa: UP007
                           Field(discriminator="kind")]
ExpressionSpec = TRAJECTORY_KINDS["expression"]
SquareSpec = TRAJECTORY_KINDS["square"]
FigureEightSpec = TRAJECTORY_KINDS["figure-eight"]
CircleSpec = TRAJECTORY_KINDS["circle"]
LineSpec = TRAJECTORY_KINDS["line"]

InitialSpec = _table("InitialSpec", "[initial]: the start state (a start that would count as "
                     "diverged is refused).",
                     _rule_fields(INITIAL_STATE, dict.fromkeys(INITIAL_STATE, 0.0)))
TorqueNoiseSpec = _table("TorqueNoiseSpec", "[disturbance.torque_noise]", _fields(TorqueNoise))
SlipSpec = _table("SlipSpec", "[disturbance.slip]", _fields(Slips))


class DisturbanceSpec(_Table):
    torque_noise: TorqueNoiseSpec = TorqueNoiseSpec()
    slip: SlipSpec = SlipSpec()


ActuatorSpec = _table(
    "ActuatorSpec", "[actuator]: a DC motor per wheel (when `motor`) and a wheel-speed limit.",
    _fields(DCMotor), _fields(Actuator), motor=(_annotation(FLAG), False))
SensorSpec = _table("SensorSpec", "[sensor]: what the controller sees, and the control delay.",
                    _fields(Sensors))
ShapingSpec = _table(
    "ShapingSpec", "[shaping]: bounds on the kinematic command; omitted bounds come from the "
    "robot.", _fields(Shaping, optional=SHAPING_BOUNDS))

MuJoCoSpec = _table(
    "MuJoCoSpec", "[mujoco]: the physics-engine plant's contact and stepping settings.",
    _fields(MuJoCoPlant))
# simulate_batch's options that a scenario sets (RUN_OPTIONS, METRICS_OPTIONS: components.py,
# where Setup passes them on by name): each with simulate's rule and the default of
# simulate_batch's signature (one source for the API and the file), except where a scenario's
# default differs on purpose (SCENARIO_DEFAULTS).
SCENARIO_DEFAULTS = {"steady_from_s": 20.0}  # the paper's steady window; the API's is the run
OPTION_DEFAULTS = {**{name: p.default for name, p in inspect.signature(simulate_batch)
                      .parameters.items() if name in RUN_OPTIONS | METRICS_OPTIONS},
                   **SCENARIO_DEFAULTS}

MetricsSpec = _table("MetricsSpec", "[metrics]", _rule_fields(METRICS_OPTIONS, OPTION_DEFAULTS))
# the default output folder is runs/NAME (or runs/NAME-montecarlo, ...): a plain token, so it
# stays a child of runs/
NAME = PlainName(max_chars=64, used_for="it names the output folder runs/NAME")
_RunSpec = _table("_RunSpec", "A scenario's name and its run options.",
                  _rule_fields(RUN_OPTIONS, OPTION_DEFAULTS),
                  name=(_annotation(NAME), "scenario"), description=(str, ""))


class Scenario(_RunSpec):
    """A whole scenario; the file format is in docs/scenario-files.md, every key in
    docs/scenario-schema.md."""

    plant: Literal["dynamic", "kinematic", "mujoco"] = "dynamic"
    robot: RobotSpec = RobotSpec()
    actuator: ActuatorSpec = ActuatorSpec()
    sensor: SensorSpec = SensorSpec()
    controller: ControllerSpec = CONTROLLER_SPECS[DEFAULT_CONTROLLER]()
    shaping: ShapingSpec = ShapingSpec()
    trajectory: TrajectorySpec = SquareSpec()
    initial: InitialSpec = InitialSpec()
    disturbance: DisturbanceSpec = DisturbanceSpec()
    metrics: MetricsSpec = MetricsSpec()
    mujoco: MuJoCoSpec = MuJoCoSpec()

    @model_validator(mode="after")
    def _resolve(self) -> Scenario:
        # the checks across tables run in Setup.of, by the components and simulate's own
        if self.shaping.enabled:  # resolve omitted bounds from the robot's limits
            missing = {k for k, v in self.shaping.model_dump().items() if v is None}
            if missing:
                try:
                    act = actuator_of(self.actuator)
                    limits = Shaping.limits_from_robot(
                        believed_robot(self.robot, self.controller), act.max_wheel_speed_rad_s,
                        act.stall_torque_Nm)
                except UserError:
                    return self  # the robot itself is invalid: Setup.of says why
                shaping = self.shaping.model_copy(update={k: limits[k] for k in missing})
                return self.model_copy(update={"shaping": shaping})
        return self

    @model_validator(mode="after")
    def _resolve_path(self, info: ValidationInfo) -> Scenario:
        """A path's limits from the robot the controller believes in and the actuator (where
        the table leaves them out), and its file relative to the scenario file's folder
        (validation context "scenario_dir"; else the working folder)."""
        t = self.trajectory
        if t.kind != PathReference.kind:
            return self
        update = {}
        folder = (info.context or {}).get("scenario_dir")
        if t.file and folder is not None and not Path(t.file).is_absolute():
            update["file"] = str(Path(folder) / t.file)
        try:
            act = actuator_of(self.actuator)
            if t.robot is None:
                robot = believed_robot(self.robot, self.controller)
                robot = robot.replace(max_wheel_torque_Nm=min(robot.max_wheel_torque_Nm,
                                                              act.stall_torque_Nm))
                update["robot"] = RobotSpec(**robot.to_dict())
        except UserError:
            return self  # the robot itself is invalid: Setup.of says why
        if t.max_wheel_speed_rad_s is None:
            update["max_wheel_speed_rad_s"] = act.max_wheel_speed_rad_s
        return self.model_copy(update={"trajectory": t.model_copy(update=update)})

    def to_toml(self) -> str:
        """The fully resolved scenario as TOML: running it again reproduces the run."""
        data = self.model_dump()
        data["shaping"] = {k: v for k, v in data["shaping"].items() if v is not None}
        if "model" in data["controller"]:
            data["controller"]["model"] = {
                **data["robot"],
                **{k: v for k, v in data["controller"]["model"].items() if v is not None},
            }
        if data["trajectory"]["kind"] == PathReference.kind:
            data["trajectory"]["waypoints_m"] = [list(p) for p in data["trajectory"]["waypoints_m"]]
        if data["trajectory"]["kind"] == "expression" and not data["trajectory"]["constants"]:
            data["trajectory"].pop("constants")
        return tomli_w.dumps(data)

