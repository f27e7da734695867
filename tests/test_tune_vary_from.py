"""`tune --vary-from DIR/report.json`: each identified controller.model field varies per run,
normal about its value with its std, truncated to its valid range; the fields fixed at the
prior do not; a missing or malformed report exits 2 with one line; a tiny tune runs with it
and every run's controller model is its drawn values."""

from __future__ import annotations

import json

import numpy as np
import pytest

from syntrack.cli import main
from syntrack.errors import UserError
from syntrack.scenario import load
from syntrack.tuning import pipeline
from syntrack.tuning.generation import draw_runs
from syntrack.tuning.vary_from import TruncatedNormal, valid_range, variations_from_report

EIGHT = ["paper-eight", "--set", "duration_s=3", "--set", "metrics.steady_from_s=1",
         "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
TINY = ["--gains", "k_x", "--runs-per-candidate", "3", "--generations", "1",
        "--candidates", "2", "--holdout", "4"]


def _report(tmp_path, fields=None):
    fields = {
        "controller.model.mass_kg": {"value": 27.0, "std": 0.5, "identified": True,
                                     "prior": 27.0},
        "controller.model.com_offset_m": {"value": 0.05, "std": 0.004, "identified": True,
                                          "prior": 0.05},
        "controller.model.wheel_mass_kg": {"value": 0.5, "std": None, "identified": False,
                                           "prior": 0.5},
    } if fields is None else fields
    path = tmp_path / "report.json"
    path.write_text(json.dumps({"syntrack_identify": 1, "fields": fields}))
    return path


def test_only_identified_fields_vary_about_their_values(tmp_path):
    scenario, _ = load("paper-eight")
    variations, notes = variations_from_report(_report(tmp_path), scenario)
    assert [v.key for v in variations] == ["controller.model.mass_kg",
                                           "controller.model.com_offset_m"]
    mass = variations[0]
    assert (mass.nominal, mass.sigma, (mass.low, mass.high)) == (27.0, 0.5, (1e-3, 1e5))
    assert mass.text.startswith("controller.model.mass_kg=truncated-normal:27+-0.5 in")
    assert notes == []


def test_draws_are_normal_inside_the_range_and_truncated_at_its_ends():
    rng = np.random.default_rng(0)
    wide = TruncatedNormal("controller.model.mass_kg", "truncated-normal", low=1e-3, high=1e5,
                           sigma=0.5, nominal=27.0)
    x = np.array([wide.sample(rng) for _ in range(20000)])
    assert abs(x.mean() - 27.0) < 0.02 and abs(x.std() - 0.5) < 0.02
    low, high = valid_range("com_offset_m")
    near = TruncatedNormal("controller.model.com_offset_m", "truncated-normal", low=low,
                           high=high, sigma=0.01, nominal=2e-6)  # 2e-4 sigma above the end
    y = np.array([near.sample(rng) for _ in range(20000)])
    assert y.min() >= low == 1e-6
    # half a normal: its mean is nominal + sigma sqrt(2 / pi)
    assert abs(y.mean() - (2e-6 + 0.01 * np.sqrt(2 / np.pi))) < 2e-4


def test_each_run_of_a_tune_gets_its_drawn_model(tmp_path):
    scenario, label = load("paper-eight", ["robot.max_wheel_torque_Nm=10"])
    prepared = pipeline.prepare(scenario, label, pipeline.TuneRequest(
        gains="k_x", varies=("robot.mass_kg=uniform:-10%,+10%",),
        vary_from=str(_report(tmp_path))))
    keys = [v.key for v in prepared.variations]
    assert keys == ["robot.mass_kg", "controller.model.mass_kg",
                    "controller.model.com_offset_m"]
    runs = draw_runs(prepared.setup, prepared.variations, 2, 0, 6)
    masses = [values[1] for values in runs.values]
    assert len(set(masses)) == 6 and 25.0 < min(masses) and max(masses) < 29.0
    for values, (controller, plant, _, _) in zip(runs.values, runs.components, strict=True):
        assert plant.robot.mass_kg == values[0]  # --vary: the plant
        assert controller.model.mass_kg == values[1]  # --vary-from: the controller's model
        assert controller.model.com_offset_m == values[2]
        assert controller.model.wheel_mass_kg == 0.5  # fixed at its prior: not varied


def test_a_scenario_whose_robot_is_not_the_identified_one_gets_a_note(tmp_path):
    scenario, _ = load("paper-eight", ["robot.mass_kg=34"])
    _, notes = variations_from_report(_report(tmp_path), scenario)
    assert notes == [f"robot.mass_kg is 34 in the scenario, 27 identified: give --overlay "
                     f"{tmp_path / 'identified.toml'} to simulate the identified robot"]


def test_a_tiny_tune_runs_with_it(tmp_path, capsys):
    out = tmp_path / "tune"
    report = _report(tmp_path)
    code = main(["tune", *EIGHT, *TINY, "--vary-from", str(report), "--set", "robot.mass_kg=34",
                 "--out", str(out)])
    assert code == 0
    err = capsys.readouterr().err
    assert "  varied per run: controller.model.mass_kg=truncated-normal:27+-0.5" in err
    assert "  note: robot.mass_kg is 34 in the scenario, 27 identified: give --overlay" in err
    written = json.loads((out / "report.json").read_text())
    assert [v.split("=")[0] for v in written["varied"]] == ["controller.model.mass_kg",
                                                           "controller.model.com_offset_m"]
    assert f"--vary-from {report}" in written["command"]


@pytest.mark.parametrize("content, words", [
    (None, "no such file"),
    ("{", "not JSON (line 1"),
    ("[]", "no \"fields\" table"),
    (json.dumps({"fields": {"controller.model.mass_kg": {"value": 27.0, "std": 0.5,
                                                         "identified": "yes"}}}),
     "\"identified\" should be true or false"),
    (json.dumps({"fields": {"controller.model.mass_kg": {"value": 27.0, "std": None,
                                                         "identified": True}}}),
     "fields.controller.model.mass_kg: \"std\" should be a finite number, got None"),
    (json.dumps({"fields": {"controller.model.mass_kg": {"value": 27.0, "std": 0.0,
                                                         "identified": True}}}),
     "\"std\" should be positive"),
    (json.dumps({"fields": {"controller.model.mass_kg": {"value": -3.0, "std": 1.0,
                                                         "identified": True}}}),
     "outside the field's valid range"),
    (json.dumps({"fields": {"controller.model.mass_kg": {"value": 27.0, "std": None,
                                                         "identified": False}}}),
     "no field is identified"),
])
def test_a_missing_or_bad_report_exits_2_with_one_line(tmp_path, capsys, content, words):
    path = tmp_path / "report.json"
    if content is not None:
        path.write_text(content)
    code = main(["tune", *EIGHT, *TINY, "--vary-from", str(path), "--out",
                 str(tmp_path / "t"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith(f"error: --vary-from {path}") and words in err
    assert not (tmp_path / "t").exists()


def test_a_field_also_given_to_vary_is_refused(tmp_path):
    scenario, label = load("paper-eight")
    with pytest.raises(UserError, match="--vary-from .* varies it too"):
        pipeline.prepare(scenario, label, pipeline.TuneRequest(
            gains="k_x", varies=("controller.model.mass_kg=normal:1",),
            vary_from=str(_report(tmp_path))))
