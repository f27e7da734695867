"""Every built-in scenario and example, under every controller kind and both integrators,
shortened to 20 s: no non-finite value in any output (the time series, the metrics and what
`syntrack run` writes, the latter over the first 5 s: writing the CSV is what takes the time),
and no divergence. A combination the loader refuses must be one of
the documented refusals, and its message names both keys. The MuJoCo scenarios' torque
controllers run in tests/needs_mujoco/test_every_kind.py.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from syntrack import cli, models
from syntrack import scenario as sc
from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.results import SIGNALS

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
SOURCES = [*sc.builtin_scenarios(), *map(str, EXAMPLES)]
# every registered kind and alias the compiled loop runs; a kind stepped from Python
# (cascade-nmpc, the optimal extra) is tested in tests/needs_optimal/test_nmpc.py
KINDS = sorted(n for k in registry.kinds() if k.in_fast_loop for n in k.names)
PYTHON_STEPPED = {n for k in registry.kinds() if not k.in_fast_loop for n in k.names}
INTEGRATORS = sorted(models.INTEGRATORS)
KINEMATIC_KINDS = {n for k in registry.kinds() if not k.produces_torque for n in k.names}
SHORT = ["duration_s=20.0", "metrics.steady_from_s=10.0"]
SHORTER = ["duration_s=5.0", "metrics.steady_from_s=2.5"]  # for `syntrack run`: one slip, at 4 s

# The loader's documented refusals of combinations that would silently do nothing
# (docs/realism.md): (the combination, the two keys its message must name).
DOCUMENTED_REFUSALS = [
    (lambda s: s["kind"] not in KINEMATIC_KINDS and s["plant"] == "kinematic",
     ("controller.kind", "plant")),  # a torque controller's torques are never applied
    (lambda s: s["kind"] in KINEMATIC_KINDS and s["plant"] != "kinematic",
     ("controller.kind", "plant")),  # the kinematic controller makes no torques
    (lambda s: registry.get(s["kind"]).fixed.get("derivative") == "finite-difference"
     and s["shaping"],
     ("controller.kind", "shaping.enabled")),  # shaping supplies the exact derivative
    (lambda s: s["plant"] == "kinematic" and s["torque_noise"],
     ("disturbance.torque_noise.enabled", "plant")),  # no torques for it to disturb
]


def raw_of(source: str) -> dict:
    """The source's own TOML table (before defaults)."""
    return sc.read_source(source)[0]


def plant_of(source: str) -> str:
    return raw_of(source).get("plant", "dynamic")


def overrides(source: str, kind: str, integrator: str, plant: str,
              short: list[str] = SHORT) -> list[str]:
    """--set assignments: `short`, the controller table replaced by `kind`, on `plant`;
    a kinematic plant has its torque noise off (it would have nothing to disturb)."""
    out = [*short, f'controller={{kind="{kind}"}}', f"integrator={integrator}"]
    if plant != plant_of(source):
        out.append(f'plant="{plant}"')
    if plant == "kinematic":
        out.append("disturbance.torque_noise.enabled=false")
    return out


def combination(source: str, assignments: list[str]) -> dict:
    """What DOCUMENTED_REFUSALS look at, from the raw table with the overrides applied."""
    raw = sc.apply_overrides(raw_of(source), assignments)
    return {
        "kind": raw.get("controller", {}).get("kind", "cascade-synergetic"),
        "plant": raw.get("plant", "dynamic"),
        "shaping": raw.get("shaping", {}).get("enabled", False),
        "torque_noise": raw.get("disturbance", {}).get("torque_noise", {}).get("enabled", True),
    }


def assert_documented_refusal(message: str, source: str, assignments: list[str]) -> None:
    combo = combination(source, assignments)
    keys = [keys for applies, keys in DOCUMENTED_REFUSALS if applies(combo)]
    assert keys, f"refused, but not a documented refusal: {message}"
    assert any(all(k in message for k in pair) for pair in keys), (
        f"the refusal should name both keys of one of {keys}: {message}")


def assert_finite_run(result, scenario) -> None:
    """The recorded run is whole (not diverged) and every output value is finite."""
    m = result.metrics
    assert not m.diverged, f"diverged at {m.diverged_at_s} s: {m.divergence_cause}"
    frame = result.to_pandas()
    assert list(frame.columns) == list(SIGNALS)
    assert len(frame) == round(scenario.duration_s / scenario.dt_s) + 1
    values = frame.to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    assert not bad.any(), f"non-finite {frame.columns[bad.any(axis=0)].tolist()}"
    for window in (m.whole, m.steady):
        assert all(math.isfinite(v) for v in window.values()), window
    assert all(r is None or (math.isfinite(r) and r >= 0) for r in m.recovery_times_s)


def _refuse_constant(name: str):
    raise AssertionError(f"metrics.json holds {name}")


def assert_finite_written(out: Path, scenario) -> None:
    """What `syntrack run` wrote: a time series and metrics with only finite numbers, and the
    resolved scenario."""
    frame = pd.read_csv(out / "timeseries.csv")
    assert list(frame.columns) == list(SIGNALS)
    assert len(frame) == round(scenario.duration_s / scenario.dt_s) + 1
    assert np.isfinite(frame.to_numpy(dtype=float)).all()
    metrics = json.loads((out / "metrics.json").read_text(), parse_constant=_refuse_constant)
    assert metrics["diverged"] is False
    for window in ("whole", "steady"):  # NaN is written as null
        assert all(isinstance(v, float | int) and math.isfinite(v)
                   for v in metrics[window].values()), metrics[window]
    again = sc.validate(tomllib.loads((out / "scenario.toml").read_text()), "written")
    assert again.to_toml() == scenario.to_toml()


def run_cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(argv)
    return code, err.getvalue()


def check_combination(source: str, assignments: list[str], out: Path) -> None:
    """Load, simulate and `syntrack run` one combination, or check it is a documented
    refusal (by the loader and by the command alike)."""
    shorter = [*assignments, *SHORTER]
    argv = ["run", source, *[a for o in shorter for a in ("--set", o)],
            "--out", str(out), "--no-plots", "--quiet"]
    try:
        scenario, label = sc.load(source, assignments)
    except UserError as exc:
        assert_documented_refusal(str(exc), source, assignments)
        code, err = run_cli(argv)
        assert code == 2 and err == f"error: {exc}\n"
        return
    assert_finite_run(sc.Setup.of(scenario, label).simulate(), scenario)
    code, err = run_cli(argv)
    assert (code, err) == (0, "")
    assert_finite_written(out, sc.load(source, shorter)[0])


def cases():
    """(source, kind, integrator, plant): the kinematic kinds on the kinematic plant, the
    others on the source's plant (and, for a kinematic-plant source, on the dynamic one)."""
    for source in SOURCES:
        own = plant_of(source)
        for kind in KINDS:
            if kind in KINEMATIC_KINDS:
                plants = ["kinematic"]
            else:
                plants = [own, "dynamic"] if own == "kinematic" else [own]
            for plant in plants:
                if plant == "mujoco":
                    continue  # tests/needs_mujoco/test_every_kind.py
                for integrator in INTEGRATORS:
                    name = Path(source).stem
                    yield pytest.param(source, kind, integrator, plant,
                                       id=f"{name}-{kind}-{integrator}-{plant}")


@pytest.mark.parametrize(("source", "kind", "integrator", "plant"), list(cases()))
def test_every_scenario_runs_finite_under_every_kind(tmp_path, source, kind, integrator, plant):
    check_combination(source, overrides(source, kind, integrator, plant), tmp_path / "out")


def test_the_cases_cover_every_source_kind_and_integrator():
    covered = {(p.values[0], p.values[1], p.values[2]) for p in cases()}
    mujoco = {s for s in SOURCES if plant_of(s) == "mujoco"}
    want = {(s, k, i) for s in SOURCES for k in KINDS for i in INTEGRATORS
            if s not in mujoco or k in KINEMATIC_KINDS}
    assert covered == want
    assert set(INTEGRATORS) == {"rk4", "euler"}
    assert set(KINDS) | PYTHON_STEPPED == set(sc.CONTROLLER_KINDS) >= {
        "cascade-synergetic", "cascade-synergetic-fd", "cascade-pi", "cascade-computed-torque",
        "cascade-smc", "kinematic"}
    assert {"paper-square", "paper-eight"} <= set(SOURCES) and len(EXAMPLES) >= 3


@pytest.mark.parametrize("source", [s for s in SOURCES if plant_of(s) == "dynamic"][:2])
def test_the_kinematic_controller_off_the_kinematic_plant_is_a_documented_refusal(source):
    assignments = [*SHORT, 'controller={kind="kinematic"}']
    with pytest.raises(UserError) as info:
        sc.load(source, assignments)
    assert_documented_refusal(str(info.value), source, assignments)
