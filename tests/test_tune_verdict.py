"""`syntrack tune`: an infeasible result is never called tuned (exit 4), and `--check` repeats
the held-out runs on other scenarios, initial and tuned gains side by side."""

from __future__ import annotations

import dataclasses
import json

from syntrack.cli import main
from syntrack.tuning import pipeline

SHORT = ["--set", "duration_s=6", "--set", "metrics.steady_from_s=2"]
EIGHT = ["paper-eight", *SHORT, "--seed", "2"]
SMALL = ["--gains", "k_x,T_v_s", "--runs-per-candidate", "4", "--generations", "2",
         "--candidates", "4", "--holdout", "20"]
TORQUE = "steady.max_abs_wheel_torque_Nm"


def test_infeasible_constraint_exits_4_names_the_miss_and_writes_no_tuned_toml(tmp_path,
                                                                             capsys):
    out = tmp_path / "tune"
    # without a torque limit, the slips ask for tens of N m in the steady window
    code = main(["tune", *EIGHT, *SMALL, "--constraint", f"{TORQUE}<=5", "--out", str(out),
                 "--quiet", "--no-plots"])
    assert code == 4
    stdout = capsys.readouterr().out.splitlines()
    assert stdout[0].startswith("not tuned: no gains meet the constraints; the best candidate "
                                "is in best-infeasible.toml")
    assert stdout[1].startswith(f"  {TORQUE}<=5: met by no candidate; the best missed it by ")
    miss = float(stdout[1].split("missed it by ")[1].split()[0])
    worst = float(stdout[1].split(f"({TORQUE} ")[1].split()[0])
    assert miss > 10 and abs(worst - (5 + miss)) < 0.1  # 4 significant digits each
    assert "breaking it in 4 of 4 final-choice runs" in stdout[1]
    assert "gains break steady.max_abs_wheel_torque_Nm<=5 in 20 of 20 runs" in stdout[2]
    md = (out / "report.md").read_text().splitlines()
    assert md[3:5] == stdout[:2]  # after the title and the opening fence
    assert not (out / "tuned.toml").exists()
    assert "controller" in (out / "best-infeasible.toml").read_text()
    report = json.loads((out / "report.json").read_text())
    assert report["feasible"] is False and report["gains_file"] == "best-infeasible.toml"
    assert report["headline"][:2] == stdout[:2]


def test_feasible_constraint_exits_0_with_tuned_toml(tmp_path, capsys):
    out = tmp_path / "tune"
    code = main(["tune", *EIGHT, "--set", "robot.max_wheel_torque_Nm=10", *SMALL,
                 "--constraint", f"{TORQUE}<=10", "--out", str(out), "--no-plots"])
    assert code == 0
    assert capsys.readouterr().out.startswith("paper-eight: 2 generations")
    assert (out / "tuned.toml").is_file() and not (out / "best-infeasible.toml").exists()
    report = json.loads((out / "report.json").read_text())
    assert report["feasible"] is True and report["headline"] == []


def test_check_repeats_the_held_out_runs_side_by_side(tmp_path, capsys):
    heavy = tmp_path / "heavy-eight.toml"
    heavy.write_text('name = "heavy-eight"\nduration_s = 6.0\n[robot]\nmass_kg = 40.0\n'
                     'max_wheel_torque_Nm = 10.0\n[trajectory]\nkind = "figure-eight"\n'
                     '[initial]\ny_m = 2.0\n[metrics]\nsteady_from_s = 2.0\n')
    same = "paper-eight --set duration_s=6 --set metrics.steady_from_s=2 " \
           "--set robot.max_wheel_torque_Nm=10"
    out = tmp_path / "tune"
    code = main(["tune", "paper-eight", *SHORT, "--seed", "3", "--set",
                 "robot.max_wheel_torque_Nm=10", *SMALL, "--generations", "3", "--candidates",
                 "6", "--vary", "robot.mass_kg=uniform:-20%,+20%", "--check", same,
                 "--check", str(heavy), "--out", str(out), "--no-plots"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert any(g["tuned"] != g["initial"] for g in report["gains"])  # seed 3: k_x moves
    same_check, heavy_check = report["checks"]
    # the tune's own scenario as a check: its held-out runs, bit for bit
    assert same_check["check"] == same and same_check["runs"] == 20
    for gains in ("initial", "tuned"):
        assert same_check[gains] == report["held_out"][gains]
    assert heavy_check["scenario"] == "heavy-eight"
    assert heavy_check["runs"] == 20
    assert heavy_check["initial"]["p95"] != report["held_out"]["initial"]["p95"]
    assert heavy_check["initial"]["p95"] != heavy_check["tuned"]["p95"]
    md = (out / "report.md").read_text()
    assert "## Checked on other scenarios" in md
    assert md.count(f"| `{heavy}` | initial |") == 1 and md.count(f"| `{heavy}` | tuned |") == 1
    stdout = capsys.readouterr().out
    assert f"  --check {heavy} (20 runs): p95 steady.rmse_position_m " in stdout


def test_check_where_the_tuned_gains_diverge_warns_first(tmp_path, capsys, monkeypatch):
    real = pipeline.search

    def choosing_fast_inner_loops(*args, **kwargs):
        result = real(*args, **kwargs)
        # T = 0.01 s is fine at dt = 0.005 s (and 10 N m) but not at dt = 0.05 s: the
        # synergetic law's discrete step 1 - dt / T = -4 diverges; T = 0.1 s gives 0.5
        result.tuned = dataclasses.replace(result.tuned, gains={"T_v_s": 0.01,
                                                                "T_omega_s": 0.01})
        return result

    monkeypatch.setattr(pipeline, "search", choosing_fast_inner_loops)
    coarse = "paper-eight --set duration_s=6 --set metrics.steady_from_s=2 --set dt_s=0.05"
    out = tmp_path / "tune"
    code = main(["tune", *EIGHT, "--set", "robot.max_wheel_torque_Nm=10", "--gains",
                 "T_v_s,T_omega_s", "--runs-per-candidate", "2", "--generations", "1",
                 "--candidates", "2", "--holdout", "5", "--check", coarse, "--out", str(out),
                 "--no-plots"])
    assert code == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == (f"warning: --check {coarse}: the tuned gains diverged in 5 of 5 runs "
                     "(the initial gains in 0)")
    assert (out / "report.md").read_text().splitlines()[3] == first
    report = json.loads((out / "report.json").read_text())
    assert report["checks"][0]["tuned"]["diverged"] == 5
    assert report["held_out"]["tuned"]["diverged"] == 0
