"""Scenario files: a typed schema (pydantic, strict), TOML loading, overrides and validation.

Every key is optional; an omitted key takes the paper's value. A whole scenario is validated
before anything runs; every mistake becomes a `UserError` of one line naming the file, the key
and the problem. `Setup` turns a valid scenario into the components the simulator takes.
"""

from __future__ import annotations

import difflib
import math
import tomllib
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any, Literal

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    ValidationError,
    create_model,
    model_validator,
)

from syntrack.actuators import Actuator, DCMotor
from syntrack.constraints import (
    FLAG,
    RULE,
    Flag,
    OneOf,
    Rule,
    ruled_fields,
)
from syntrack.controllers import registry
from syntrack.controllers.shaping import Shaping
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.errors import UserError
from syntrack.models import DynamicPlant, KinematicPlant
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.results import BatchResult, RunResult
from syntrack.robot import RobotParams
from syntrack.sensors import Sensors
from syntrack.simulate import (
    DT_S,
    DURATION_S,
    INITIAL_STATE,
    INTEGRATOR,
    RECOVERY_THRESHOLD_M,
    SEED,
    STEADY_FROM_S,
    check_memory,
    check_metrics,
    refuse_no_ops,
    simulate_batch,
    step_count,
)
from syntrack.trajectories import (
    CONSTANT,
    Circle,
    ExpressionReference,
    FigureEight,
    Line,
    Reference,
    Square,
)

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

    base = (bool if isinstance(rule, Flag) else str if isinstance(rule, OneOf)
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


def _table(name: str, doc: str, *parts: dict, base: type[BaseModel] = _Table, **fields):
    return create_model(name, __base__=base, __doc__=doc, **fields,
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


def _controller_spec(kind: registry.ControllerKind) -> type[BaseModel]:
    """The [controller] table of a registered kind: its class's ruled fields (less those the
    kind fixes), and [controller.model] for a torque controller."""
    return _table(_spec_name(kind), kind.doc, _fields(kind.cls, exclude=tuple(kind.fixed)),
                  base=_TorqueController if kind.produces_torque else _Table,
                  kind=_kind(*kind.names))


CONTROLLER_SPECS = {kind.name: _controller_spec(kind) for kind in registry.kinds()}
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

SquareSpec = _table("SquareSpec", "The paper's square, eq. (26).", _fields(Square),
                    kind=_kind("square"))
FigureEightSpec = _table("FigureEightSpec", "The paper's figure-eight, eq. (27).",
                         _fields(FigureEight), kind=_kind("figure-eight"))
CircleSpec = _table("CircleSpec", "A circle.", _fields(Circle), kind=_kind("circle"))
LineSpec = _table("LineSpec", "A straight line.", _fields(Line), kind=_kind("line"))


class ExpressionSpec(_Table):
    kind: Literal["expression"] = "expression"
    x: str
    y: str
    constants: dict[str, _annotation(CONSTANT)] = {}


TrajectorySpec = Annotated[
    SquareSpec | FigureEightSpec | CircleSpec | LineSpec | ExpressionSpec,
    Field(discriminator="kind"),
]
TRAJECTORY_KINDS = {
    "square": SquareSpec,
    "figure-eight": FigureEightSpec,
    "circle": CircleSpec,
    "line": LineSpec,
    "expression": ExpressionSpec,
}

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
MetricsSpec = _table("MetricsSpec", "[metrics]", _rule_fields(
    {"steady_from_s": STEADY_FROM_S, "recovery_threshold_m": RECOVERY_THRESHOLD_M},
    {"steady_from_s": 20.0, "recovery_threshold_m": 0.05}))


class Scenario(_Table):
    """A whole scenario; see the README for the file format."""

    name: str = "scenario"
    description: str = ""
    duration_s: _annotation(DURATION_S) = 100.0
    dt_s: _annotation(DT_S) = 0.005
    integrator: _annotation(INTEGRATOR) = "rk4"
    seed: _annotation(SEED) = 0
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
                    act = _actuator(self)
                    limits = Shaping.limits_from_robot(
                        _believed_robot(self), act.max_wheel_speed_rad_s, act.stall_torque_Nm)
                except UserError:
                    return self  # the robot itself is invalid: Setup.of says why
                shaping = self.shaping.model_copy(update={k: limits[k] for k in missing})
                return self.model_copy(update={"shaping": shaping})
        return self

    def to_toml(self) -> str:
        """The fully resolved scenario as TOML: running it again reproduces the run."""
        data = self.model_dump()
        data["shaping"] = {k: v for k, v in data["shaping"].items() if v is not None}
        if "model" in data["controller"]:
            data["controller"]["model"] = {
                **data["robot"],
                **{k: v for k, v in data["controller"]["model"].items() if v is not None},
            }
        if data["trajectory"]["kind"] == "expression" and not data["trajectory"]["constants"]:
            data["trajectory"].pop("constants")
        return tomli_w.dumps(data)


# --- loading -------------------------------------------------------------------------------

BUILTIN_PACKAGE = "syntrack.scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario names -> descriptions."""
    out = {}
    for entry in sorted(resources.files(BUILTIN_PACKAGE).iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text())
            out[entry.name[:-5]] = data.get("description", "")
    return out


def _read_source(source: str) -> tuple[dict, str]:
    """Raw TOML table and a label for messages, from a built-in name or a file path."""
    builtin = resources.files(BUILTIN_PACKAGE) / f"{source}.toml"
    if "/" not in source and not source.endswith(".toml") and builtin.is_file():
        text, label = builtin.read_text(), source
    else:
        path = Path(source)
        if path.is_dir():
            raise UserError(f"{source}: is a directory, not a scenario file")
        if not path.is_file():
            names = ", ".join(builtin_scenarios())
            raise UserError(
                f"{source}: no such scenario file, and not a built-in scenario ({names})"
            )
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise UserError(f"{source}: cannot read: {exc}") from None
        label = str(path)
    try:
        return tomllib.loads(text), label
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{label}: TOML syntax error: {exc}") from None


def parse_override(assignment: str) -> tuple[list[str], Any]:
    """`controller.k_x=2.0` -> (["controller", "k_x"], 2.0); the value is TOML, else text."""
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise UserError(f"--set {assignment!r}: expected KEY=VALUE, e.g. controller.k_x=2.0")
    if len(text.strip().splitlines()) > 1:  # TOML would read the lines after as more keys
        raise UserError(f"--set {assignment!r}: the value spans several lines; give one line")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    return key.split("."), value


def apply_overrides(raw: dict, assignments: list[str]) -> dict:
    """A copy of the raw scenario table with each KEY=VALUE set (dotted keys, tables created)."""
    import copy

    data = copy.deepcopy(raw)
    for assignment in assignments:
        path, value = parse_override(assignment)
        table = data
        for i, part in enumerate(path[:-1]):
            nxt = table.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise UserError(f"--set {assignment}: {'.'.join(path[: i + 1])} is not a table")
            table = nxt
        table[path[-1]] = value
    return data


def _model_at(loc: tuple) -> tuple[type[BaseModel] | None, tuple]:
    """The schema table at a pydantic error location, and the location without union tags."""
    model: type[BaseModel] | None = Scenario
    clean: list = []
    parts = list(loc)
    while parts and model is not None:
        part = parts.pop(0)
        clean.append(part)
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return model, tuple(clean + parts)
        tags = UNION_KINDS.get(part) if len(clean) == 1 else None
        if tags is not None and parts and parts[0] in tags:
            model = tags[parts.pop(0)]
            continue
        ann = field.annotation
        candidates = [a for a in typing.get_args(ann) or (ann,)
                      if isinstance(a, type) and issubclass(a, BaseModel)]
        if not parts:
            return model, tuple(clean)
        model = candidates[0] if candidates else None
    return model, tuple(clean + parts)


def _describe(error: dict) -> tuple[str, str]:
    """(dotted key, problem) for one pydantic error."""
    model, loc = _model_at(tuple(error["loc"]))
    key = ".".join(str(p) for p in loc) or "(top level)"
    kind = error["type"]
    value = error.get("input")
    if kind == "extra_forbidden":
        name = str(loc[-1])
        known = list(model.model_fields) if model is not None else []
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (known keys: {', '.join(known)})"
        if len(loc) == 2 and loc[0] in UNION_KINDS and not close:
            hint += (f"; a new {loc[0]}.kind keeps the file's other {loc[0]} keys: replace the "
                     f"table, e.g. --set '{loc[0]}={{kind=\"...\"}}'")
        return key, f"unknown key{hint}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return f"{key}.kind", (
            f"{error.get('ctx', {}).get('tag', value)!r} is not one of "
            f"{', '.join(UNION_KINDS.get(str(loc[0]), {}))}"
        )
    if kind == "literal_error":
        return key, f"{value!r} is not one of {error['ctx']['expected']}"
    if kind in ("model_type", "dict_type"):
        return key, f"expected a table, got {value!r}"
    if kind == "missing":
        return key, "is required"
    if kind == "value_error":  # a rule's problem at a key, or a check across keys (no key)
        return (key if error["loc"] else ""), str(error["ctx"]["error"])
    return key, f"{error['msg'].replace('Input should be', 'should be')}, got {value!r}"


UNION_KINDS = {"trajectory": TRAJECTORY_KINDS, "controller": CONTROLLER_KINDS}
DEFAULT_KINDS = {"trajectory": "square", "controller": DEFAULT_CONTROLLER}


def validate(raw: dict, label: str) -> Scenario:
    """Validate a raw table into a Scenario, or raise a one-line UserError."""
    data = dict(raw)
    for table, default in DEFAULT_KINDS.items():
        if isinstance(data.get(table), dict) and "kind" not in data[table]:
            data[table] = {"kind": default, **data[table]}
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        key, problem = _describe(exc.errors()[0])
        raise UserError(f"{label}: {key}: {problem}" if key else f"{label}: {problem}") from None
    Setup.of(scenario, label).check_memory()  # every component's own checks run here
    return scenario


def load(source: str, overrides: list[str] | None = None) -> tuple[Scenario, str]:
    """Load a built-in name or a TOML file, apply --set overrides, validate everything."""
    raw, label = _read_source(source)
    raw = apply_overrides(raw, overrides or [])
    return validate(raw, label), label


# --- components ----------------------------------------------------------------------------


def _reference(spec) -> Reference:
    if isinstance(spec, SquareSpec):
        return Square(spec.amplitude_m, spec.frequency_rad_s)
    if isinstance(spec, FigureEightSpec):
        return FigureEight(spec.amplitude_m, spec.frequency_rad_s)
    if isinstance(spec, CircleSpec):
        return Circle(spec.radius_m, spec.frequency_rad_s, spec.center_x_m, spec.center_y_m,
                      spec.phase_rad)
    if isinstance(spec, LineSpec):
        return Line(spec.speed_m_s, spec.heading_rad, spec.start_x_m, spec.start_y_m)
    return ExpressionReference(spec.x, spec.y, dict(spec.constants))


def _controller(spec, robot: RobotParams, shaping: Shaping):
    """The controller object of a [controller] table, built by field name from its registered
    kind; a torque controller's model is [robot] plus the table's overrides."""
    kind = registry.get(spec.kind)
    values = {name: getattr(spec, name) for name in kind.options}
    if kind.produces_torque:
        values["model"] = robot.replace(
            **{k: v for k, v in spec.model.model_dump().items() if v is not None})
    return kind.build(**values, shaping=shaping)


def _believed_robot(s: Scenario) -> RobotParams:
    """The robot the controller believes in: [robot] with its [controller.model] overrides."""
    robot = RobotParams(**s.robot.model_dump())
    model = getattr(s.controller, "model", None)
    if model is None:
        return robot
    return robot.replace(**{k: v for k, v in model.model_dump().items() if v is not None})


def _actuator(s: Scenario) -> SimpleNamespace:
    """The [actuator] table as objects: actuator, stall torque [N m] and wheel-speed bound
    [rad/s] (inf where none)."""
    a = s.actuator
    motor = None
    if a.motor:
        motor = DCMotor(a.resistance_ohm, a.torque_constant_Nm_A, a.back_emf_V_s_rad,
                        a.gear_ratio, a.efficiency, a.supply_voltage_V)
    return SimpleNamespace(
        actuator=Actuator(motor, a.max_wheel_speed_rad_s),
        stall_torque_Nm=motor.stall_torque_Nm if motor else math.inf,
        # what bounds the wheel's speed: its limit, or the motor's free speed if lower
        max_wheel_speed_rad_s=min(a.max_wheel_speed_rad_s,
                                  motor.free_speed_rad_s if motor else math.inf),
    )


def _plant(s: Scenario, robot: RobotParams):
    if s.plant == "dynamic":
        return DynamicPlant(robot)
    if s.plant == "kinematic":
        return KinematicPlant(robot)
    m = s.mujoco
    return MuJoCoPlant(robot, m.substeps, m.wheel_friction, m.caster_friction,
                       m.caster_distance_m, m.caster_clearance_m)


@dataclass(frozen=True)
class Setup:
    """The simulator's components for a scenario; build with `Setup.of(scenario, label)`."""

    scenario: Scenario
    label: str
    reference: Reference
    controller: Any  # one of the syntrack.controllers classes
    plant: DynamicPlant | KinematicPlant
    torque_noise: TorqueNoise
    slips: Slips
    initial_state: tuple[float, float, float, float, float]
    n_steps: int
    actuator: Actuator
    sensors: Sensors

    @classmethod
    def of(cls, scenario: Scenario, label: str = "scenario") -> Setup:
        """Construct (and so check) every component; errors are prefixed with `label`."""
        s = scenario
        try:
            robot = RobotParams(**s.robot.model_dump())
            shaping = Shaping(**s.shaping.model_dump()) if s.shaping.enabled else Shaping()
            shaping.check_step(s.dt_s)
            controller = _controller(s.controller, robot, shaping)
            plant = _plant(s, robot)
            actuator = _actuator(s).actuator
            sensors = Sensors(**s.sensor.model_dump())
            sensors.pack(s.dt_s, robot.wheel_radius_m, robot.half_track_m)  # checks the period
            reference = _reference(s.trajectory)
            n_steps = step_count(s.duration_s, s.dt_s)
            check_metrics(s.duration_s, s.metrics.steady_from_s, s.metrics.recovery_threshold_m)
            torque_noise = TorqueNoise(**s.disturbance.torque_noise.model_dump())
            slips = Slips(**s.disturbance.slip.model_dump())
            refuse_no_ops(controller, plant, torque_noise)
            reference.evaluate([0.0])  # formulas undefined at the start fail here, cheaply
        except UserError as exc:
            raise UserError(f"{label}: {exc}") from None
        i = s.initial
        return cls(
            scenario=s,
            label=label,
            reference=reference,
            controller=controller,
            plant=plant,
            torque_noise=torque_noise,
            slips=slips,
            actuator=actuator,
            sensors=sensors,
            initial_state=(i.x_m, i.y_m, i.theta_rad, i.v_m_s, i.omega_rad_s),
            n_steps=n_steps,
        )

    def check_memory(self, n_runs: int = 1) -> None:
        try:
            check_memory(n_runs, self.n_steps + 1)
        except UserError as exc:
            raise UserError(f"{self.label}: {exc}") from None

    def options(self) -> dict:
        s = self.scenario
        return dict(
            initial_state=self.initial_state,
            torque_noise=self.torque_noise,
            slips=self.slips,
            seed=s.seed,
            duration_s=s.duration_s,
            dt_s=s.dt_s,
            integrator=s.integrator,
            steady_from_s=s.metrics.steady_from_s,
            recovery_threshold_m=s.metrics.recovery_threshold_m,
            actuator=self.actuator,
            sensors=self.sensors,
        )

    def simulate_batch(self, record: bool = True, **changes) -> BatchResult:
        """simulate_batch on this scenario; `changes` replace options or components
        (seed=[...], controller=[...], plant=[...], torque_noise=[...], initial_state=...)."""
        opts = {**self.options(), **changes}
        controller = opts.pop("controller", self.controller)
        plant = opts.pop("plant", self.plant)
        try:
            return simulate_batch(self.reference, controller, plant, record=record, **opts)
        except UserError as exc:
            raise UserError(f"{self.label}: {exc}") from None

    def simulate(self) -> RunResult:
        """The scenario's run, recorded."""
        return self.simulate_batch(record=True).run(0)
