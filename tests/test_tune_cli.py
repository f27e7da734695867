"""`syntrack tune` on the command line: bad input, the outputs, tuned.toml re-run, Ctrl-C."""

from __future__ import annotations

import csv
import json

import pytest

from syntrack.cli import main
from syntrack.tuning import search as search_module

EIGHT = ["paper-eight", "--set", "duration_s=6", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
SMALL = ["--gains", "k_x,T_v_s", "--runs-per-candidate", "4", "--generations", "2",
         "--candidates", "4", "--holdout", "20", "--vary", "robot.mass_kg=uniform:-20%,+20%"]


@pytest.mark.parametrize("extra, words", [
    (["--gains", "k_z"], "'k_z' is not a gain of cascade-synergetic"),
    (["--range", "k_x=-1,5"], "outside k_x's range in the registry"),
    (["--range", "k_x=5,1"], "is not below"),
    (["--objective", "steady.rmse_m"], "'steady.rmse_m' is not a metric"),
    (["--constraint", "steady.max_abs_wheel_torque_Nm=<10"], "expected METRIC<=BOUND"),
    (["--runs-per-candidate", "0"], "--runs-per-candidate"),
    (["--stat", "p99"], "--stat"),
    (["--vary", "controller.k_x=uniform:1,2", "--gains", "k_x"], "cannot also be varied"),
    (["--check", "paper-ate"], "--check 'paper-ate': paper-ate: no such scenario file"),
    (["--check", "paper-eight --set robot.mass_kg=-1"],
     "--check 'paper-eight --set robot.mass_kg=-1': paper-eight: robot.mass_kg"),
    (["--check", "paper-eight --seed 3"], "expected SCENARIO [--set KEY=VALUE ...], got "
     "'--seed'"),
    (["--check", "paper-eight --set controller.kind=cascade-pi"],
     "its controller is cascade-pi, not the tuned cascade-synergetic"),
    (["--check", "paper-eight", "--check", "paper-eight"], "given more than once"),
])
def test_bad_input_exit_2_one_line(tmp_path, capsys, extra, words):
    code = main(["tune", *EIGHT, *extra, "--out", str(tmp_path / "t"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error: ") and words in err, err
    assert not (tmp_path / "t").exists()


def test_outputs_and_tuned_toml_reproduces_its_metrics(tmp_path, capsys):
    out = tmp_path / "tune"
    assert main(["tune", *EIGHT, *SMALL, "--out", str(out), "--quiet"]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {"manifest.json", "scenario.toml", "tuned.toml", "history.csv",
                     "candidates.csv", "convergence.png", "report.md", "report.json"}
    report = json.loads((out / "report.json").read_text())
    assert report["generations_run"] == 2
    assert report["command"].startswith("syntrack tune paper-eight --set duration_s=6")
    with open(out / "history.csv") as f:
        assert len(list(csv.DictReader(f))) == 2
    with open(out / "candidates.csv") as f:
        rows = list(csv.DictReader(f))
    assert len([r for r in rows if r["generation"] != "final"]) == 8
    tuned = {g["name"]: g["tuned"] for g in report["gains"]}
    assert any(r["generation"] == "final" and float(r["k_x"]) == tuned["k_x"] for r in rows)
    assert "in at least 95 % of runs" in report["certificate"]["tuned"]["statement"] or (
        "too few" in report["certificate"]["tuned"]["statement"])  # 20 held-out runs: too few
    assert main(["run", str(out / "tuned.toml"), "--out", str(tmp_path / "again"),
                 "--no-plots", "--quiet"]) == 0
    metrics = json.loads((tmp_path / "again" / "metrics.json").read_text())
    recorded = report["tuned_scenario_run"]
    assert metrics["whole"] == recorded["whole"] and metrics["steady"] == recorded["steady"]
    assert "k_x = " + repr(tuned["k_x"]) in (out / "tuned.toml").read_text()


def test_ctrl_c_still_writes_the_best_so_far(tmp_path, capsys, monkeypatch):
    real, calls = search_module.evaluate, []

    def interrupted_second_generation(*args, **kwargs):
        calls.append(args[4])  # the generation
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(search_module, "evaluate", interrupted_second_generation)
    out = tmp_path / "tune"
    code = main(["tune", *EIGHT, *SMALL, "--out", str(out), "--quiet", "--no-plots"])
    assert code == 130
    assert "interrupted by SIGINT after 1 generation;" in capsys.readouterr().err
    report = json.loads((out / "report.json").read_text())
    assert report["generations_run"] == 1 and report["stop_reason"] == "interrupted"
    assert (out / "tuned.toml").is_file()


def test_compare_tune_same_budget_same_held_out_runs(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", *EIGHT, "--tune", "--controllers",
                 "kinematic-ideal,cascade-pi,cascade-synergetic", "--generations", "1",
                 "--candidates", "3", "--runs-per-candidate", "2", "--holdout", "10",
                 "--out", str(out), "--quiet", "--no-plots"])
    assert code == 0
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    # kinematic-ideal applies no torques: no common budget reaches it, so it is not tuned
    assert [r["controller"] for r in rows] == ["cascade-pi", "cascade-synergetic"]
    reports = {n: json.loads((out / n / "report.json").read_text())
               for n in ("cascade-pi", "cascade-synergetic")}
    assert reports["cascade-pi"]["held_out"]["first_seeds"] == (
        reports["cascade-synergetic"]["held_out"]["first_seeds"])
    assert {g["name"] for g in reports["cascade-pi"]["gains"]} == {
        "k_x", "k_y", "k_theta", "bandwidth_rad_s", "integral_ratio"}
    assert "each controller tuned" in (out / "comparison.md").read_text()
    assert main(["compare", *EIGHT, "--generations", "3", "--quiet"]) == 2
    assert "--generations needs --tune" in capsys.readouterr().err
