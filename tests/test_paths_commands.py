"""Path scenarios tracked: the issue's acceptance (the paper's square as waypoints and a
200-point corridor loop, at 10 N m, no disturbances: steady RMSE <= 5 mm, no feedforward
torque sample above 10 N m), and the other commands accept a path scenario (through the
reference table, like any reference)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from syntrack.scenario import Setup, load
from syntrack.trajectories import reference_table

ROOT = Path(__file__).resolve().parents[1]
CLEAN = ["disturbance.slip.enabled=false", "disturbance.torque_noise.enabled=false"]


@pytest.mark.parametrize("example", ["path-square", "path-corridor"])
def test_a_path_at_10_Nm_tracks_within_5_mm_with_its_feedforward_within_the_limit(example):
    scenario, label = load(str(ROOT / "examples" / f"{example}.toml"), CLEAN)
    assert scenario.robot.max_wheel_torque_Nm == 10.0
    setup = Setup.of(scenario, label)
    result = setup.simulate()
    assert result.metrics.steady["rmse_position_m"] <= 5e-3
    ref = reference_table(setup.reference, scenario.dt_s, setup.n_steps)
    limits = setup.reference.plan.limits
    tau = limits.feedforward_torques(*(ref[:, k] for k in range(3, 7)))
    assert max(np.abs(t).max() for t in tau) <= 10.0


def _syntrack(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "syntrack", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=600)


SHORT = ["--set", "duration_s=6", "--set", "metrics.steady_from_s=2"]


@pytest.mark.parametrize("command", [
    ["compare", "--no-plots"],
    ["montecarlo", "--runs", "2", "--no-plots"],
    ["animate", "--format", "gif", "--fps", "2", "--size", "160x120", "--quiet"],
    ["tune", "--generations", "1", "--candidates", "4", "--runs-per-candidate", "1",
     "--holdout", "1", "--no-plots", "--quiet"],
], ids=lambda command: command[0])
def test_the_other_commands_accept_a_path_scenario(command, tmp_path):
    out = tmp_path / ("out.gif" if command[0] == "animate" else "out")
    done = _syntrack(command[0], str(ROOT / "examples" / "path-corridor.toml"), *command[1:],
                     *SHORT, "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert out.exists()
    if command[0] != "animate":
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest
    if command[0] == "tune":  # the tuned scenario is still the path, and loads
        tuned = (out / "tuned.toml").read_text()
        assert 'kind = "path"' in tuned
        assert _syntrack("show", str(out / "tuned.toml"), cwd=tmp_path).returncode == 0


def test_profile_png_is_written_for_a_path_scenario_and_for_no_other(tmp_path):
    from syntrack.plotting.profile import PROFILE_NAME, save_scenario_profile

    scenario, _ = load(str(ROOT / "examples" / "path-square.toml"))
    written = save_scenario_profile(scenario, tmp_path / "path")
    assert written == [tmp_path / "path" / PROFILE_NAME]
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert save_scenario_profile(load("paper-square")[0], tmp_path / "square") == []


def test_the_resolved_scenario_plans_the_same_path():
    from syntrack.scenario import validate

    scenario, label = load(str(ROOT / "examples" / "path-square.toml"))
    again = validate(tomllib.loads(scenario.to_toml()), "resolved")
    assert again.trajectory == scenario.trajectory
    assert Setup.of(again).reference == Setup.of(scenario, label).reference
