"""Scenario schema: defaults are the paper's, overrides apply, every mistake is one clear line."""

import math
import tomllib

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.errors import UserError
from syntrack.robot import RobotParams


def test_builtins_listed_with_descriptions():
    items = sc.builtin_scenarios()
    assert set(items) >= {"paper-square", "paper-eight"}
    assert all(len(d) > 20 for d in items.values())


def test_paper_eight_resolves_to_paper_values():
    s, label = sc.load("paper-eight")
    assert label == "paper-eight"
    assert (s.duration_s, s.dt_s, s.integrator, s.seed) == (100.0, 0.005, "rk4", 0)
    assert (s.initial.x_m, s.initial.y_m, s.initial.theta_rad) == (0.0, 2.0, 0.0)
    assert s.trajectory.kind == "figure-eight" and s.trajectory.amplitude_m == 10.0
    assert RobotParams(**s.robot.model_dump()) == RobotParams()
    c = s.controller
    assert (c.k_x, c.k_y, c.k_theta, c.T_v_s, c.T_omega_s) == (2.8, 0.1, 0.1, 0.1, 0.1)
    n = s.disturbance.torque_noise
    assert (n.enabled, n.force_mean_N, n.torque_mean_Nm, n.half_width) == (True, -1.0, 1.0, 2.0)
    sl = s.disturbance.slip
    assert (sl.first_s, sl.period_s, sl.dx_m, sl.dy_m) == (4.0, 8.0, 0.5, 0.5)
    assert s.metrics.steady_from_s == 20.0


def test_empty_scenario_is_the_paper_square():
    s = sc.validate({}, "empty")
    assert s.trajectory.kind == "square" and s.initial.y_m == 0.0
    assert s.robot.max_wheel_torque_Nm == math.inf


def test_overrides_are_typed_as_toml_values():
    s, _ = sc.load("paper-eight", ["controller.k_x=2.0", "seed=7", "trajectory.kind=figure-eight",
                                  "disturbance.slip.enabled=false", "robot.max_wheel_torque_Nm=10"])
    assert s.controller.k_x == 2.0 and s.seed == 7 and s.disturbance.slip.enabled is False
    assert s.robot.max_wheel_torque_Nm == 10.0


def test_resolved_toml_round_trips_exactly():
    s, _ = sc.load("paper-square", ["controller.k_x=2.123456789012345", "robot.mass_kg=27.1",
                                   "controller.model.mass_kg=25.0"])
    again = sc.validate(tomllib.loads(s.to_toml()), "resolved")
    setup_a, setup_b = sc.Setup.of(s), sc.Setup.of(again)
    assert setup_a.controller == setup_b.controller
    assert setup_a.plant == setup_b.plant
    assert setup_a.controller.model.mass_kg == 25.0 and setup_a.plant.robot.mass_kg == 27.1
    assert again.to_toml() == s.to_toml()


def test_controller_model_defaults_to_the_plant_robot():
    s, _ = sc.load("paper-eight", ["robot.mass_kg=30"])
    setup = sc.Setup.of(s)
    assert setup.controller.model == setup.plant.robot
    s2, _ = sc.load("paper-eight", ["robot.mass_kg=30", "controller.model.mass_kg=27"])
    setup2 = sc.Setup.of(s2)
    assert setup2.controller.model.mass_kg == 27 and setup2.plant.robot.mass_kg == 30


def test_setup_simulates_the_scenario_deterministically():
    s, _ = sc.load("paper-eight", ["duration_s=10", "metrics.steady_from_s=2"])
    a, b = sc.Setup.of(s).simulate(), sc.Setup.of(s).simulate()
    assert np.array_equal(a.x_m, b.x_m) and len(a.t_s) == 2001


BAD = [
    (["controller.k_xx=1"], "controller.k_xx: unknown key (did you mean 'k_x'?)"),
    (["robot.mass_kg=-1"], "robot.mass_kg: should be greater than 0"),
    (["robot.mass_kg=nan"], "robot.mass_kg: should be a finite number"),
    (["robot.mass_kg=\"heavy\""], "robot.mass_kg: should be a valid number"),
    (["robot.wheel_mass_kg=14"], "robot.wheel_mass_kg: two wheels"),
    (["controller.k_y=-0.1"], "controller.k_y: should be greater than 0"),
    (["controller.T_v_s=0"], "controller.T_v_s: should be greater than 0"),
    (["disturbance.torque_noise.half_width=-2"], "half_width: should be greater than or equal"),
    (["dt_s=200"], "dt_s: 200.0 s is longer than duration_s"),
    (["dt_s=0.003"], "duration_s: 100.0 s is not a whole number of steps"),
    (["disturbance.slip.period_s=0"], "disturbance.slip.period_s: should be greater than 0"),
    (["trajectory.kind=spiral"], "trajectory.kind: 'spiral' is not one of square"),
    (["controller.kind=pid"], "controller.kind: 'pid' is not one of"),
    (["controller.kind=kinematic"], "use plant = \"kinematic\""),
    (["integrator=rk45"], "integrator: 'rk45' is not one of"),
    (["seed=-3"], "seed: should be greater than or equal to 0"),
    (["seed=1.5"], "seed: should be a valid integer"),
    (["metrics.steady_from_s=100"], "metrics.steady_from_s: 100.0 s is not before the end"),
    (["duration_s=1e8"], "GiB, more than the"),
    (["robot=3"], "robot: expected a table"),
    (["trajectory.kind.x=3"], "trajectory.kind is not a table"),
    (["=3"], "expected KEY=VALUE"),
    (["trajectory.kind=expression", "trajectory.x=sin(u)", "trajectory.y=t",
      "trajectory.amplitude_m=1"], "trajectory.amplitude_m: unknown key"),
]


@pytest.mark.parametrize("overrides,expected", BAD)
def test_bad_values_give_one_line_naming_key(overrides, expected):
    with pytest.raises(UserError) as info:
        sc.load("paper-eight", overrides)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("paper-eight: ") or message.startswith("--set")
    assert expected in message


NO_OPS = [  # combinations that would silently do nothing, or could only diverge
    (["shaping.enabled=true", "controller.kind=cascade-synergetic-fd"],
     "controller.derivative: 'finite-difference' (or controller.kind = 'cascade-synergetic-fd') "
     "has no effect with shaping.enabled = true"),
    (["shaping.enabled=true", "controller.kind=cascade-smc",
      "controller.derivative=finite-difference"], "has no effect with shaping.enabled = true"),
    (["controller.kind=cascade-pi", "controller.feedforward=false",
      "controller.derivative=finite-difference"],
     "controller.derivative: 'finite-difference' has no effect with controller.feedforward = "
     "false"),
    (["plant=kinematic"], 'controller.kind: a torque controller has no effect on plant = '
     '"kinematic"'),
    (["plant=kinematic", "controller.kind=kinematic"],
     'disturbance.torque_noise.enabled: torque noise has no effect on plant = "kinematic"'),
    (["initial.theta_rad=2e6"], "initial.theta_rad: should be less than or equal to 1e+06"),
    (["initial.v_m_s=1e4"], "initial.v_m_s: should be less than or equal to 1000 (where a run "
     "counts as diverged), got 10000.0"),
    (["sensor.encoder_ticks_per_rev=1024"],
     "sensor.encoder_ticks_per_rev: has no effect with sensor.source = 'true'"),
    (["sensor.source=estimate", "sensor.pose_noise_m=0.1"],
     "sensor.pose_noise_m: has no effect without a pose source (sensor.pose_period_s = 0)"),
    (["metrics.recovery_threshold_m=nan"], "metrics.recovery_threshold_m: should be a finite"),
]


@pytest.mark.parametrize("overrides,expected", NO_OPS)
def test_no_op_combinations_are_refused_naming_both_keys(overrides, expected):
    with pytest.raises(UserError) as info:
        sc.load("paper-eight", overrides)
    assert expected in str(info.value) and "\n" not in str(info.value)


def test_the_refused_combinations_load_when_made_to_matter():
    for overrides in (["controller.kind=cascade-synergetic-fd"],
                      ["controller.kind=cascade-pi", "controller.derivative=finite-difference"],
                      ["plant=kinematic", "controller.kind=kinematic",
                       "disturbance.torque_noise.enabled=false"],
                      ["initial.theta_rad=1e6"],
                      ["sensor.source=estimate", "sensor.encoder_ticks_per_rev=1024"],
                      ["sensor.source=estimate", "sensor.pose_noise_m=0.1",
                       "sensor.pose_period_s=0.1"]):
        sc.load("paper-eight", overrides)


def test_formula_errors_name_the_key():
    base = {"trajectory": {"kind": "expression", "x": "sin(t)", "y": "t"}}
    for x, expected in [("sin(u)", "trajectory.x: unknown name 'u'"),
                        ("open(t)", "trajectory.x: unknown function 'open'"),
                        ("t.real", "trajectory.x: 't.real' is not allowed"),
                        ("sqrt(t - 1)", "not finite at t = 0 s")]:
        raw = {"trajectory": {**base["trajectory"], "x": x}}
        with pytest.raises(UserError, match="^f.toml: ") as info:
            sc.validate(raw, "f.toml")
        assert expected in str(info.value)


def test_missing_file_and_syntax_error(tmp_path):
    with pytest.raises(UserError, match="no such scenario file, and not a built-in"):
        sc.load(str(tmp_path / "nope.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("duration_s = = 3\n")
    with pytest.raises(UserError, match=r"bad.toml: TOML syntax error: .*line 1"):
        sc.load(str(bad))


def test_scenario_package_one_concern_per_module_none_over_300_lines():
    """schema, loading, components, parts (issue 10 §2, issue 24): small modules, imports one
    way: parts <- schema <- components <- loading (the schema builds no Setup and reads no
    files; what the schema and Setup share is in parts)."""
    import ast
    from pathlib import Path

    folder = Path(sc.__file__).parent
    imports = {}
    for path in folder.glob("*.py"):
        text = path.read_text()
        assert len(text.splitlines()) <= 300, path.name
        tree = ast.parse(text)
        imports[path.stem] = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {"schema", "loading", "components", "parts"} <= set(imports)
    order = ["parts", "schema", "components", "loading"]
    for i, name in enumerate(order):
        above = {f"syntrack.scenario.{m}" for m in order[i + 1:]}
        assert not imports[name] & above, name
    assert sc.Setup.__module__ == "syntrack.scenario.components"


def test_run_options_and_metrics_come_from_simulate_declarations():
    """The top-level keys and [metrics]: simulate's rules and simulate_batch's defaults (issue 10
    §2), but for the scenario's own steady window."""
    import inspect

    from syntrack import run_options as sim
    from syntrack.scenario import schema
    from syntrack.simulate import simulate_batch

    api = inspect.signature(simulate_batch).parameters
    assert schema.RUN_OPTIONS == {"duration_s": sim.DURATION_S, "dt_s": sim.DT_S,
                              "integrator": sim.INTEGRATOR, "seed": sim.SEED,
                              "controller_impl": sim.CONTROLLER_IMPL,
                              "transcendentals": sim.TRANSCENDENTALS}
    assert schema.METRICS_OPTIONS == {"steady_from_s": sim.STEADY_FROM_S,
                                  "recovery_threshold_m": sim.RECOVERY_THRESHOLD_M}
    tables = {**{k: sc.Scenario for k in schema.RUN_OPTIONS},
              **{k: sc.MetricsSpec for k in schema.METRICS_OPTIONS}}
    for name, table in tables.items():
        default = table.model_fields[name].default
        assert default == schema.SCENARIO_DEFAULTS.get(name, api[name].default), name
    assert sc.MetricsSpec().steady_from_s == 20.0  # the paper's window, not the API's 0 s
    assert list(sc.Scenario.model_fields)[:6] == ["name", "description", "duration_s", "dt_s",
                                                  "integrator", "seed"]


def test_expression_table_is_generated_from_the_reference_class():
    import dataclasses

    from syntrack.constraints import EACH
    from syntrack.trajectories import CONSTANT, ExpressionReference

    assert sc.REFERENCES["expression"] is ExpressionReference
    spec = sc.TRAJECTORY_KINDS["expression"]
    assert spec is sc.ExpressionSpec and spec.__name__ == "ExpressionSpec"
    fields = [f.name for f in dataclasses.fields(ExpressionReference) if f.init]
    assert list(spec.model_fields) == ["kind", *fields]
    assert dataclasses.fields(ExpressionReference)[2].metadata[EACH] is CONSTANT
    assert spec.model_fields["x"].is_required() and spec.model_fields["y"].is_required()
    s = sc.validate({"trajectory": {"kind": "expression", "x": "a * t", "y": "t",
                                    "constants": {"a": 2}}}, "x")
    ref = sc.Setup.of(s).reference
    assert ref == ExpressionReference("a * t", "t", {"a": 2.0})
