"""The controller registry: one record per kind, read by the schema, compare, the CLI, the docs,
the C configuration and the compiled dispatch; and a worked example of adding a controller (a
plain PD inner loop)."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import re
import sys
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import pytest
from numba import njit
from pydantic import Field, create_model

from syntrack import compare
from syntrack import scenario as sc
from syntrack.constraints import POSITIVE, RULE, ruled, ruled_fields
from syntrack.controllers import control_step, registry
from syntrack.controllers.cascade import (
    DERIVATIVE,
    KinematicLaw,
    TorqueController,
    pack_controller,
)
from syntrack.controllers.layout import C_DERIVATIVE, C_G0, C_K_X, N_CTRL_STATE
from syntrack.deploy import config
from syntrack.divergence import DivergenceCause
from syntrack.errors import UserError
from syntrack.robot import RobotParams

KINDS = registry.kinds()
IDS = [k.name for k in KINDS]
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _script(name: str):
    """A module of scripts/ (as tests/test_docs_pages.py loads it)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = sys.modules.setdefault(name, importlib.util.module_from_spec(spec))
    spec.loader.exec_module(module)
    return module


docs_pages = _script("docs_pages")
docs_check = _script("docs_check")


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
    values = {g.name: g.default * (1.1 + 0.01 * i) if not g.rule.integer else g.default + 1 + i
              for i, g in enumerate(kind.gains)}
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
    torque limit: without one, cascade-synergetic-bounded is cascade-synergetic-integral. A
    kind stepped from Python (cascade-nmpc) has no branch: NaN there, never another's law."""
    model = RobotParams(max_wheel_torque_Nm=20.0)
    outs = {}
    for kind in KINDS:
        ctrl = kind.build(**({"model": model} if kind.produces_torque else {}))
        out = _step(kind.code, ctrl.pack())
        if not kind.in_fast_loop:
            assert all(math.isnan(x) for x in out[3:7]), kind.name
            continue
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
    with pytest.raises(ValueError, match="declares no inner_gains"):
        registry.register(registry.ControllerKind("no-gains", 97, _NoInnerGains, "no slots"))
    assert "no-unit" not in registry.names() and "no-gains" not in registry.names()
    with pytest.raises(ValueError, match="scale"):
        registry.gain(1.0, "s", scale="cubic")


def _summary_rows(md: str) -> dict[str, dict[str, str]]:
    """The docs' summary table (docs_pages.controllers, its first table): kind -> column -> cell."""
    header, _, *rows = md.split("\n\n")[0].splitlines()
    columns = docs_check.split_row(header)
    return {cells[0].split(" / ")[0].strip("`"): dict(zip(columns, cells, strict=True))
            for cells in map(docs_check.split_row, rows)}


def test_the_docs_table_shows_each_kinds_packed_inner_gains():
    rows = _summary_rows(docs_pages.controllers())
    assert set(rows) == {k.name for k in KINDS}
    for kind in KINDS:
        gains = kind.inner_gains
        cell = rows[kind.name]["packed inner gains"]
        if not gains.slots:
            assert cell == "none", kind.name
            continue
        assert re.findall(r"`([^`]+)`", cell) == list(gains.slots), kind.name
        if gains.options is not None:
            assert cell.endswith(f"`{gains.options.slot}` ({', '.join(gains.options.members)})")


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
# Adding a controller (numba only) touches three files. 1. Its module (here, this test module):
# the class on `TorqueController` (k_x, k_y, k_theta, shaping, model) with its gains declared
# by `registry.gain`, its kind code (`kind = CODE`) and its packed inner gains
# (`inner_gains = registry.InnerGains(slots, ...)`; the inherited `pack()` places the field of
# each slot's name, a class whose slots are derived overrides it), its kernel, a column constant
# per slot (`inner_gains.column`) and `registry.register(ControllerKind(...))`. 2. dispatch.py:
# import the module (that registers it: the scenario schema, CONTROLLER_KINDS, compare and the
# CLI help then list it) and one `elif kind == CTRL_CASCADE_PD:` branch calling its kernel with
# cp[C_PD_KP_V], cp[C_PD_KP_OMEGA]. 3. Its tests. With no other file edited, the tests below
# show what already works (schema, gains, pack, the docs table, the C configuration) and that
# without step 2 a run stops as diverged instead of running another law.

CTRL_CASCADE_PD = 99


@dataclass(frozen=True)
class CascadePD(TorqueController):
    """Law (19) with a PD loop per channel: tau = Kp (v_c - v) + Kd (v_c' - v') (sketch)."""

    Kp_v_N_s: float = registry.gain(25.0, "N s")
    Kp_omega_Nm_s: float = registry.gain(10.0, "N m s")
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_PD
    inner_gains = registry.InnerGains(("Kp_v_N_s", "Kp_omega_Nm_s"))  # no C port


C_PD_KP_V = CascadePD.inner_gains.column("Kp_v_N_s")
C_PD_KP_OMEGA = CascadePD.inner_gains.column("Kp_omega_Nm_s")


@njit
def pd_torques(cp, v, omega, v_c, omega_c):
    """(tau_v, tau_w) [N m] of the P part, gains read from the packed row as the branch would."""
    return cp[C_PD_KP_V] * (v_c - v), cp[C_PD_KP_OMEGA] * (omega_c - omega)


@dataclass(frozen=True)
class _NoUnit:
    k_x: float = dataclasses.field(default=1.0, metadata={RULE: POSITIVE})  # no unit
    kind = 98
    produces_torque = True
    inner_gains = registry.InnerGains()


@dataclass(frozen=True)
class _NoInnerGains(KinematicLaw):
    kind = 97


@pytest.fixture
def pd_kind():
    kind = registry.register(registry.ControllerKind(
        "cascade-pd", CTRL_CASCADE_PD, CascadePD, "PD velocity loops (worked example).",
        compare_name="cascade-pd", compare_rank=1000))  # after every built-in kind
    yield kind
    registry.unregister("cascade-pd")
    assert "cascade-pd" not in registry.names()


def test_worked_example_pd_is_registered_with_its_gains(pd_kind):
    assert registry.get("cascade-pd") is pd_kind
    assert "cascade-pd" in registry.names() and registry.compared()[-1] == "cascade-pd"
    assert [g.name for g in pd_kind.gains] == ["k_x", "k_y", "k_theta", "Kp_v_N_s",
                                               "Kp_omega_Nm_s"]
    assert [g.unit for g in pd_kind.gains][3:] == ["N s", "N m s"]
    assert [g.default for g in pd_kind.gains] == [2.8, 0.1, 0.1, 25.0, 10.0]
    assert pd_kind.inner_gains is CascadePD.inner_gains
    with pytest.raises(UserError, match="greater than 0"):
        CascadePD(Kp_v_N_s=0.0)


def test_worked_example_pd_packs_its_gains_by_name(pd_kind):
    ctrl = CascadePD(Kp_v_N_s=31.0, Kp_omega_Nm_s=12.5, k_x=3.0)
    cp = ctrl.pack()
    assert (C_PD_KP_V, C_PD_KP_OMEGA) == (C_G0, C_G0 + 1)
    assert cp[C_PD_KP_V] == 31.0 and cp[C_PD_KP_OMEGA] == 12.5
    assert cp[C_K_X] == 3.0 and not cp[C_G0 + 2:C_DERIVATIVE].any()
    assert pd_torques(cp, 0.5, 0.1, 0.7, 0.3) == pytest.approx((31.0 * 0.2, 12.5 * 0.2))
    with pytest.raises(ValueError, match=r"missing \['Kp_omega_Nm_s'\]"):
        pack_controller(ctrl, Kp_v_N_s=1.0)
    with pytest.raises(ValueError, match=r"not slots \['Kd_v'\]"):
        pack_controller(ctrl, Kp_v_N_s=1.0, Kp_omega_Nm_s=1.0, Kd_v=1.0)


def test_worked_example_pd_in_the_schema_and_without_a_branch_diverges(pd_kind):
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
    assert setup.controller.Kp_omega_Nm_s == 10.0  # its default
    run = setup.simulate()  # no branch in dispatch.py for code 99: NaN torques, a loud stop
    assert run.diverged and run.metrics.diverged_at_s == 0.0
    assert run.metrics.divergence_cause == DivergenceCause.NON_FINITE_CONTROL.message


def test_worked_example_pd_in_the_docs_table(pd_kind):
    md = docs_pages.controllers()
    row = _summary_rows(md)["cascade-pd"]
    assert row["packed inner gains"] == "`Kp_v_N_s`, `Kp_omega_Nm_s`"
    assert row["C library"] == "no" and row["in `compare`"] == "`cascade-pd`"
    assert "### `cascade-pd`" in md and "| `Kp_omega_Nm_s` | N m s | 10.0 |" in md


def test_worked_example_pd_in_the_c_configuration(pd_kind, monkeypatch):
    with pytest.raises(UserError, match=r"cascade-pd \(code 99\) has no C implementation"):
        config.config_fields(CascadePD(), 0.005, 10.0)
    # declared with a C port (its syn_kind_t name and struct), it names its members
    monkeypatch.setattr(CascadePD, "inner_gains", registry.InnerGains(
        ("Kp_v_N_s", "Kp_omega_Nm_s"), c_kind="SYN_KIND_PD", c_struct="pd"))
    assert config.c_ports()[CTRL_CASCADE_PD].c_kind == "SYN_KIND_PD"
    fields = config.config_fields(CascadePD(Kp_omega_Nm_s=12.5), 0.005, 10.0)
    assert fields["kind"] == 99.0 and fields["k_x"] == 2.8
    assert fields["pd.Kp_v_N_s"] == 25.0 and fields["pd.Kp_omega_Nm_s"] == 12.5
    assert fields["model.wheel_radius_m"] == RobotParams().wheel_radius_m
