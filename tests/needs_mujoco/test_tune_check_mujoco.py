"""`syntrack tune --check mujoco-eight`: the held-out runs repeated in MuJoCo."""

import json

from syntrack.cli import main


def test_tune_checked_on_the_mujoco_twin(tmp_path, capsys, mujoco):
    twin = "mujoco-eight --set duration_s=2 --set metrics.steady_from_s=1"
    out = tmp_path / "tune"
    code = main(["tune", "paper-eight", "--set", "duration_s=2", "--set",
                 "metrics.steady_from_s=1", "--set", "robot.max_wheel_torque_Nm=10",
                 "--gains", "k_x", "--runs-per-candidate", "2", "--generations", "1",
                 "--candidates", "2", "--holdout", "3", "--check", twin, "--out", str(out),
                 "--no-plots"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    (check,) = report["checks"]
    assert check["check"] == twin and check["scenario"] == "mujoco-eight"
    assert check["runs"] == 3
    for gains in ("initial", "tuned"):
        assert check[gains]["runs"] == 3
        # a different plant (and shaping on): not the eq. (9) numbers
        assert check[gains]["p95"] != report["held_out"][gains]["p95"]
    assert f"| `{twin}` | initial |" in (out / "report.md").read_text()
    assert f"  --check {twin} (3 runs): p95 steady.rmse_position_m " in capsys.readouterr().out
