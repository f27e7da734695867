"""The controller registry: one record per kind, read by the schema, compare, the CLI and the
compiled dispatch; and a worked example of adding a controller (a plain PD inner loop)."""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Annotated

import numpy as np
import pytest
from pydantic import Field, create_model

from syntrack import compare
from syntrack import scenario as sc
from syntrack.constraints import POSITIVE, RULE, ruled, ruled_fields
from syntrack.controllers import control_step, registry
from syntrack.controllers.cascade import DERIVATIVE, check_controller, pack_controller
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.controllers.shaping import Shaping
from syntrack.errors import UserError
from syntrack.robot import RobotParams

KINDS = registry.kinds()
IDS = [k.name for k in KINDS]


def test_registry_lists_every_kind_once_with_distinct_codes():
    assert {n for k in KINDS for n in k.names} == set(sc.CONTROLLER_KINDS)
    assert registry.names() == list(sc.CONTROLLER_KINDS)
    by_code = {}
    for k in KINDS:
        assert by_code.setdefault(k.code, k.cls) is k.cls  # a code is one class's
    assert compare.CONTROLLERS == tuple(registry.compared())
    assert set(compare.CONTROLLERS) <= set(sc.CONTROLLER_KINDS)


@pytest.mark.parametrize("kind", KINDS, ids=IDS)
def test_each_gain_declares_unit_default_range_and_scale(kind):
    assert kind.gains, kind.name
    assert [g.name for g in kind.gains][:3] == ["k_x", "k_y", "k_theta"]  # law (19)'s
    for g in kind.gains:
        assert g.unit and g.scale in registry.SCALES
        assert g.valid(g.default) and g.low <= g.default <= g.high
        assert not g.valid(math.nan)
        if g.scale == "log":
            assert g.low >= 0 and not g.valid(g.low if g.low > 0 else 0.0)
    spec = sc.CONTROLLER_KINDS[kind.name]
    # the schema's table is the class's ruled fields, defaults included (one declaration)
    table = {k: f.default for k, f in spec.model_fields.items() if k not in ("kind", "model")}
    assert table == {f.name: f.default for f in ruled_fields(kind.cls)
                     if f.name not in kind.fixed}
    assert ("model" in spec.model_fields) == kind.produces_torque


@pytest.mark.parametrize("kind", KINDS, ids=IDS)
def test_components_are_built_by_field_name(kind):
    """Every gain set to its own value lands in the field of that name."""
    plant = "dynamic" if kind.produces_torque else "kinematic"
    values = {g.name: g.default * (1.1 + 0.01 * i) for i, g in enumerate(kind.gains)}
    sets = [f"plant={plant}", f"controller.kind={kind.name}",
            "disturbance.torque_noise.enabled=false"]
    s, label = sc.load("paper-eight", sets + [f"controller.{k}={v!r}" for k, v in values.items()])
    ctrl = sc.Setup.of(s, label).controller
    assert type(ctrl) is kind.cls and ctrl.kind == kind.code
    for name, value in {**values, **kind.fixed}.items():
        assert getattr(ctrl, name) == value, name


def _step(code, cp, state=(0.3, -0.2, 0.4, 0.5, 0.1)):
    return control_step(code, cp, np.zeros(N_CTRL_STATE), 0.005, 0.0, 0.0, 0.0, 0.8, 0.2, 0.05,
                        0.01, *state)


def test_every_registered_code_reaches_its_own_branch():
    """Same inputs, each code: finite and pairwise different outputs (no code falls through to
    another's law); a code with no branch gives NaN commands and torques. The model has a
    torque limit: without one, cascade-synergetic-bounded is cascade-synergetic-integral."""
    model = RobotParams(max_wheel_torque_Nm=20.0)
    outs = {}
    for kind in KINDS:
        ctrl = kind.build(**({"model": model} if kind.produces_torque else {}))
        out = _step(kind.code, ctrl.pack())
        assert all(math.isfinite(x) for x in out), kind.name
        outs[kind.code] = out[5:7]
    assert len(set(outs.values())) == len(outs), outs
    cp = registry.get("cascade-synergetic").build(model=model).pack()
    for code in (max(outs) + 1, -1, 99):
        out = _step(code, cp)
        assert all(math.isnan(x) for x in out[3:7]), code
        assert all(math.isfinite(x) for x in out[:3] + out[7:])


def test_register_refuses_clashes():
    pi = registry.get("cascade-pi")
    with pytest.raises(ValueError, match="registered twice"):
        registry.register(registry.ControllerKind("cascade-pi", pi.code, pi.cls, "again"))
    with pytest.raises(ValueError, match="not the code"):
        registry.register(registry.ControllerKind("other", pi.code + 1, pi.cls, "wrong code"))
    with pytest.raises(ValueError, match="without a unit"):
        registry.register(registry.ControllerKind("no-unit", 98, _NoUnit, "no unit"))
    with pytest.raises(ValueError, match="scale"):
        registry.gain(1.0, "s", scale="cubic")


def test_cli_help_and_compare_read_the_registry(capsys, monkeypatch):
    from syntrack.cli import main

    monkeypatch.setenv("COLUMNS", "1000")  # no wrapping inside a hyphenated name
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in compare.CONTROLLERS:
        assert name in text
    assert compare.parse_controllers(",".join(registry.names())) == registry.names()


# --- the worked example: a plain PD inner loop ---------------------------------------------
#
# Adding a controller touches three files. 1. Its module (here, this fixture): the class with
# its gains declared by `registry.gain`, its kernel, and `registry.register(ControllerKind(...))`
# with a new code. 2. dispatch.py: import the module (that registers it: the scenario schema,
# CONTROLLER_KINDS, compare and the CLI help then list it) and one `elif kind == CTRL_...:` branch
# calling its kernel. 3. Its tests. Without step 2 the kind's code reaches no branch, and a run
# stops as diverged instead of running another law: shown below.

CTRL_CASCADE_PD = 99


@dataclass(frozen=True)
class CascadePD:
    """Law (19) with a PD loop per channel: tau = Kp (v_c - v) + Kd (v_c' - v') (sketch)."""

    k_x: float = registry.gain(2.8, "1/s")
    k_y: float = registry.gain(0.1, "m^2/s")
    k_theta: float = registry.gain(0.1, "m^2")
    Kp_v_N_s: float = registry.gain(25.0, "N s")
    Kp_omega_Nm_s: float = registry.gain(10.0, "N m s")
    model: RobotParams = field(default_factory=RobotParams)
    derivative: str = ruled("analytic", DERIVATIVE)
    shaping: Shaping = field(default_factory=Shaping)
    kind: int = field(default=CTRL_CASCADE_PD, init=False, repr=False)
    produces_torque = True

    def __post_init__(self):
        check_controller(self)

    def pack(self) -> np.ndarray:
        return pack_controller(self.k_x, self.k_y, self.k_theta,
                               (self.Kp_v_N_s, self.Kp_omega_Nm_s), self.derivative, self.model,
                               self.shaping)


@dataclass(frozen=True)
class _NoUnit:
    k_x: float = dataclasses.field(default=1.0, metadata={RULE: POSITIVE})  # no unit
    kind: int = field(default=98, init=False, repr=False)
    produces_torque = True


@pytest.fixture
def pd_kind():
    kind = registry.register(registry.ControllerKind(
        "cascade-pd", CTRL_CASCADE_PD, CascadePD, "PD velocity loops (worked example).",
        compare_name="cascade-pd", compare_rank=1000))  # after every built-in kind
    yield kind
    registry.unregister("cascade-pd")
    assert "cascade-pd" not in registry.names()


def test_worked_example_pd_is_registered_and_fails_loudly_without_a_branch(pd_kind):
    assert registry.get("cascade-pd") is pd_kind
    assert "cascade-pd" in registry.names() and registry.compared()[-1] == "cascade-pd"
    assert [g.name for g in pd_kind.gains] == ["k_x", "k_y", "k_theta", "Kp_v_N_s",
                                               "Kp_omega_Nm_s"]
    assert [g.unit for g in pd_kind.gains][3:] == ["N s", "N m s"]
    # the schema table comes from the class (a module imported by dispatch.py is in the
    # built-in schema; registered late, here, the test extends the union itself)
    spec = sc.controller_spec(pd_kind)
    union = Annotated[typing.Union[(*sc.CONTROLLER_SPECS.values(), spec)],  # noqa: UP007
                      Field(discriminator="kind")]
    schema = create_model("PDScenario", __base__=sc.Scenario,
                          controller=(union, sc.SynergeticSpec()))
    raw, label = sc.read_source("paper-eight")
    raw = sc.apply_overrides(raw, ["controller.kind=cascade-pd", "controller.Kp_v_N_s=30.0"])
    with pytest.raises(Exception, match="Kp_v_N_s"):  # its rules apply to a file's values
        schema.model_validate({**raw, "controller": {"kind": "cascade-pd", "Kp_v_N_s": -1.0}})
    setup = sc.Setup.of(schema.model_validate(raw), label)
    assert isinstance(setup.controller, CascadePD) and setup.controller.Kp_v_N_s == 30.0
    run = setup.simulate()  # no branch in dispatch.py for code 99: NaN torques, a loud stop
    assert run.diverged and run.metrics.diverged_at_s == 0.0
    with pytest.raises(UserError, match="greater than 0"):
        CascadePD(Kp_v_N_s=0.0)
