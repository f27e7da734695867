"""One source of truth for every constraint: a scenario file and a Python caller are refused the
same bad value with the same message, for every field of every component."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import tomli_w

from syntrack import scenario as sc
from syntrack.actuators import Actuator, DCMotor
from syntrack.constraints import RULE, Flag, Number, OneOf, ruled_fields
from syntrack.controllers import (
    CascadeComputedTorque,
    CascadePI,
    CascadeSMC,
    CascadeSynergetic,
    KinematicController,
)
from syntrack.controllers.shaping import Shaping
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.errors import UserError
from syntrack.models import DynamicPlant
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.robot import RobotParams
from syntrack.run_options import INITIAL_STATE
from syntrack.sensors import Sensors
from syntrack.simulate import simulate_batch
from syntrack.trajectories import Circle, ExpressionReference, FigureEight, Line, Square

# component -> (its scenario table, the raw scenario keys that select it)
KINEMATIC = {"plant": "kinematic", "disturbance": {"torque_noise": {"enabled": False}}}
COMPONENTS = {
    RobotParams: ("robot", {}),
    KinematicController: ("controller", {**KINEMATIC, "controller": {"kind": "kinematic"}}),
    CascadeSynergetic: ("controller", {"controller": {"kind": "cascade-synergetic"}}),
    CascadePI: ("controller", {"controller": {"kind": "cascade-pi"}}),
    CascadeComputedTorque: ("controller", {"controller": {"kind": "cascade-computed-torque"}}),
    CascadeSMC: ("controller", {"controller": {"kind": "cascade-smc"}}),
    Square: ("trajectory", {"trajectory": {"kind": "square"}}),
    FigureEight: ("trajectory", {"trajectory": {"kind": "figure-eight"}}),
    Circle: ("trajectory", {"trajectory": {"kind": "circle"}}),
    Line: ("trajectory", {"trajectory": {"kind": "line"}}),
    TorqueNoise: ("disturbance.torque_noise", {}),
    Slips: ("disturbance.slip", {}),
    DCMotor: ("actuator", {"actuator": {"motor": True}}),
    Actuator: ("actuator", {}),
    Sensors: ("sensor", {"sensor": {"source": "estimate"}}),
    Shaping: ("shaping", {"shaping": {"enabled": True}}),
    MuJoCoPlant: ("mujoco", {"plant": "mujoco"}),
}
# fields that are components, or the kind code
PARTS = {"model", "shaping", "motor", "kind", "robot"}


def bad_values(rule) -> list:
    """Values that break the rule: wrong types, non-finite values and each bound."""
    if isinstance(rule, Flag):
        return [1, "yes"]
    if isinstance(rule, OneOf):
        return ["nope", 3]
    assert isinstance(rule, Number)
    out = ["heavy", True, math.nan]
    if rule.finite:
        out += [math.inf, -math.inf]
    if rule.integer:
        out += [1.5]
    for bound, step in ((rule.gt, 0), (rule.ge, -1), (rule.le, 1)):
        if bound is not None:
            out.append(type(bound)(bound + step) if rule.integer else float(bound + step))
    if rule.gt is not None:
        out.append(rule.gt - 1 if rule.integer else float(rule.gt - 1))
    return out + outside_plausible(rule)


def outside_plausible(rule) -> list:
    """Values just outside a rule's plausible range (that its hard bounds let through), and 1e308
    where the range has an upper end below it."""
    if not isinstance(rule, Number) or rule.plausible is None:
        return []
    low, high = rule.plausible
    out = [high * 10, 1e308] if high > 0 else [high - 1]
    if low > 0:
        out += [low / 10, 1e-300]
    elif low < 0:
        out += [low * 10, -1e308]
    if rule.integer:
        out = [int(v) for v in out if abs(v) < 1e300]
    hard = dataclasses.replace(rule, plausible=None)
    return [v for v in out if hard.problem(v) is None]


def _merge(base: dict, extra: dict) -> dict:
    out = dict(base)
    for key, value in extra.items():
        out[key] = _merge(out.get(key, {}), value) if isinstance(value, dict) else value
    return out


def _nested(dotted: str, value) -> dict:
    *tables, last = dotted.split(".")
    out = {last: value}
    for table in reversed(tables):
        out = {table: out}
    return out


def toml_message(raw: dict, tmp_path) -> str:
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(raw))
    with pytest.raises(UserError) as info:
        sc.load(str(path))
    return str(info.value).removeprefix(f"{path}: ")


def api_message(build) -> str:
    with pytest.raises(UserError) as info:
        build()
    return str(info.value)


FIELD_CASES = [
    pytest.param(component, f.name, value, id=f"{component.__name__}.{f.name}={value!r}")
    for component in COMPONENTS
    for f in ruled_fields(component)
    for value in bad_values(f.metadata[RULE])
]


@pytest.mark.parametrize("component, name, value", FIELD_CASES)
def test_component_field_refused_alike_by_the_api_and_a_file(component, name, value, tmp_path):
    table, selector = COMPONENTS[component]
    api = api_message(lambda: component(**{name: value}))
    toml = toml_message(_merge(selector, _nested(f"{table}.{name}", value)), tmp_path)
    assert toml == api
    assert api.startswith(f"{table}.{name}: ") and "\n" not in api


RANGED = [pytest.param(component, f, id=f"{component.__name__}.{f.name}")
          for component in COMPONENTS for f in ruled_fields(component)
          if getattr(f.metadata[RULE], "plausible", None) is not None]


def test_the_physical_fields_have_a_plausible_range():
    names = {(param.values[0], param.values[1].name) for param in RANGED}
    for field in ("mass_kg", "wheel_radius_m", "half_track_m", "max_wheel_torque_Nm"):
        assert (RobotParams, field) in names
    assert {(DCMotor, "resistance_ohm"), (Sensors, "pose_noise_m"), (TorqueNoise, "half_width"),
            (Slips, "dx_m")} <= names


@pytest.mark.parametrize("component, field", RANGED)
def test_every_ranged_default_lies_inside_its_range(component, field):
    rule = field.metadata[RULE]
    low, high = rule.plausible
    assert low < high and rule.unit
    assert rule.problem(field.default) is None and rule.holds([field.default]).all()
    assert rule.holds([low, high]).all()  # the range is inclusive, and inside the hard bounds
    if not rule.finite:
        assert rule.problem(math.inf) is None  # inf (no limit) is not a magnitude


@pytest.mark.parametrize("component, field", RANGED)
def test_a_value_outside_the_plausible_range_names_the_range(component, field):
    rule = field.metadata[RULE]
    for value in outside_plausible(rule):
        message = api_message(lambda v=value: component(**{field.name: v}))
        assert "outside the plausible range" in message and rule.unit in message, message
        assert not rule.holds([value]).any()


def test_the_range_message_for_a_mass():
    assert api_message(lambda: RobotParams(mass_kg=1e308)) == (
        "robot.mass_kg: outside the plausible range 0.001 .. 1e5 kg, got 1e+308")


@pytest.mark.parametrize("option, value, range_text", [
    ("duration_s", 1e308, "1e-6 .. 1e9 s"), ("dt_s", 1e-300, "1e-9 .. 1e4 s"),
    ("recovery_threshold_m", 1e300, "1e-9 .. 1e7 m"), ("steady_from_s", 1e300, "0 .. 1e9 s")])
def test_run_options_have_plausible_ranges_alike(option, value, range_text, tmp_path):
    api = api_message(lambda: _run(**{option: value}))
    assert api.startswith(f"{RUN_OPTIONS[option]}: outside the plausible range {range_text}")
    raw = _merge({"duration_s": 10.0, "metrics": {"steady_from_s": 0.0}},
                 _nested(RUN_OPTIONS[option], value))
    assert toml_message(raw, tmp_path) == api


def test_every_component_field_declares_its_rule():
    for component in COMPONENTS:
        for f in dataclasses.fields(component):
            assert f.name in PARTS or RULE in f.metadata, f"{component.__name__}.{f.name}"


def _run(**options):
    return simulate_batch(FigureEight(), CascadeSynergetic(), DynamicPlant(), record=False,
                          **{"duration_s": 10.0, **options})


# simulate_batch's options -> the scenario key of each
RUN_OPTIONS = {"duration_s": "duration_s", "dt_s": "dt_s", "seed": "seed",
               "integrator": "integrator", "steady_from_s": "metrics.steady_from_s",
               "recovery_threshold_m": "metrics.recovery_threshold_m"}
RUN_CASES = [
    ("duration_s", "ten"), ("duration_s", -1.0), ("duration_s", math.inf),
    ("dt_s", 0.0), ("dt_s", math.nan), ("dt_s", 20.0), ("dt_s", 0.003),
    ("seed", -3), ("seed", 1.5), ("seed", "7"), ("seed", False),
    ("integrator", "rk45"), ("integrator", 4),
    ("steady_from_s", -1.0), ("steady_from_s", math.inf), ("steady_from_s", 10.0),
    ("steady_from_s", 12.5), ("recovery_threshold_m", math.nan), ("recovery_threshold_m", 0),
    ("recovery_threshold_m", -0.05), ("recovery_threshold_m", math.inf),
]


@pytest.mark.parametrize("option, value", RUN_CASES, ids=[f"{o}={v!r}" for o, v in RUN_CASES])
def test_run_option_refused_alike_by_simulate_and_a_file(option, value, tmp_path):
    """Includes the checks across keys: dt dividing the duration, the steady window inside it."""
    api = api_message(lambda: _run(**{option: value}))
    raw = _merge({"duration_s": 10.0, "metrics": {"steady_from_s": 0.0}},
                 _nested(RUN_OPTIONS[option], value))
    assert toml_message(raw, tmp_path) == api
    assert api.split(": ")[0] in (RUN_OPTIONS[option], "duration_s")  # dt_s = 0.003 names both


INITIAL_CASES = [(name, value) for name, rule in INITIAL_STATE.items()
                 for value in bad_values(rule)]


@pytest.mark.parametrize("name, value", INITIAL_CASES,
                         ids=[f"{n}={v!r}" for n, v in INITIAL_CASES])
def test_initial_state_refused_alike_by_simulate_and_a_file(name, value, tmp_path):
    start = dict.fromkeys(INITIAL_STATE, 0.0) | {name: value}
    api = api_message(lambda: _run(initial_state=tuple(start.values())))
    assert toml_message({"initial": {name: value}}, tmp_path) == api
    assert api.startswith(f"initial.{name}: ")


def test_initial_state_array_is_checked_by_the_same_rules():
    start = np.zeros((3, 5))
    start[2, 2] = 3e6
    message = api_message(lambda: _run(initial_state=start, seed=[0, 1, 2]))
    assert message.startswith("initial.theta_rad: should be less than or equal to 1e+06")


@pytest.mark.parametrize("value", [math.inf, "two", True])
def test_expression_constants_refused_alike(value, tmp_path):
    api = api_message(lambda: ExpressionReference("a * t", "t", {"a": value}))
    raw = {"trajectory": {"kind": "expression", "x": "a * t", "y": "t",
                          "constants": {"a": value}}}
    assert toml_message(raw, tmp_path) == api
    assert api.startswith("trajectory.constants.a: ")


def test_controller_model_uses_the_robot_rules(tmp_path):
    api = api_message(lambda: RobotParams(mass_kg=-2.0))
    toml = toml_message({"controller": {"model": {"mass_kg": -2.0}}}, tmp_path)
    assert toml == api.replace("robot.", "controller.model.", 1)


def test_valid_values_are_normalised_alike():
    """An integer where a float is expected is taken as that float on both paths."""
    s = sc.validate({"robot": {"mass_kg": 30}, "sensor": {"delay_steps": 2}}, "x")
    assert s.robot.mass_kg == RobotParams(mass_kg=30).mass_kg == 30.0
    assert isinstance(s.robot.mass_kg, float) and isinstance(RobotParams(mass_kg=30).mass_kg, float)
    assert Sensors(delay_steps=2).delay_steps == s.sensor.delay_steps == 2
