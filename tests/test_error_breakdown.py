"""scripts/error_breakdown.py: a run's steady error split by time since a slip, and its time at
each limit, checked against the run's own metrics.json (the identities the split must keep)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from syntrack.cli import main

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("error_breakdown",
                                               ROOT / "scripts" / "error_breakdown.py")
error_breakdown = sys.modules.setdefault("error_breakdown", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(error_breakdown)

# 40 s of paper-square under a tight limit and a wheel-speed limit: slips at 4, 12, ... 36 s,
# both limits reached
RUN = ["run", "paper-square", "--set", "duration_s=40", "--set", "metrics.steady_from_s=10",
       "--set", "robot.max_wheel_torque_Nm=5", "--set", "actuator.max_wheel_speed_rad_s=20",
       "--no-plots", "--quiet"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("breakdown") / "square"
    assert main([*RUN, "--out", str(out)]) == 0
    return out


def test_windows_recompose_the_steady_rmse_and_limits_match_metrics(run_dir, tmp_path):
    target = tmp_path / "b.json"
    assert error_breakdown.main(["--out", str(target), str(run_dir)]) == 0
    got = json.loads(target.read_text())["square"]
    metrics = json.loads((run_dir / "metrics.json").read_text())
    steady = metrics["steady"]["rmse_position_m"]
    assert got["steady_rmse_m"] == pytest.approx(steady, rel=1e-3)  # samples vs time-weighted
    windows = got["windows"]
    assert list(windows) == ["0-1", "1-2", "2-4", "4-"]
    assert sum(w["share"] for w in windows.values()) == pytest.approx(1.0, abs=1e-12)
    # each window's mean square times its share of the samples gives back the whole mean square
    data = np.genfromtxt(run_dir / "timeseries.csv", delimiter=",", names=True,
                         usecols=("t_s", "position_error_m"))
    e2 = data["position_error_m"][data["t_s"] >= 10.0] ** 2
    for w in windows.values():
        if w["share"] > 0:
            n_inside = w["share"] * e2.sum() / w["rms_m"] ** 2
            assert n_inside == pytest.approx(round(n_inside), abs=1e-6)  # a whole sample count
    assert windows["0-1"]["rms_m"] > windows["4-"]["rms_m"]  # a slip's first second is worst
    limits = got["limit_time_s"]
    assert limits["torque"] > 0 and limits["speed"] > 0 and limits["voltage"] == 0
    assert limits["any"] == pytest.approx(metrics["whole"]["saturated_time_s"], abs=1e-9)
    assert max(limits["torque"], limits["speed"]) <= limits["any"] <= (
        limits["torque"] + limits["speed"] + 1e-12)


def test_first_window_is_the_seconds_after_each_slip(run_dir):
    got = error_breakdown.breakdown(run_dir)
    data = np.genfromtxt(run_dir / "timeseries.csv", delimiter=",", names=True,
                         usecols=("t_s", "position_error_m"))
    t, e = data["t_s"], data["position_error_m"]
    after = np.zeros(t.shape, bool)
    for slip in (12.0, 20.0, 28.0, 36.0):  # the slips inside the steady window (from 10 s)
        after |= (t >= slip - 1e-9) & (t < slip + 1.0 - 1e-9)
    assert got["windows"]["0-1"]["rms_m"] == pytest.approx(
        math.sqrt(np.mean(e[after] ** 2)), rel=1e-12)


def test_a_folder_without_a_time_series_is_refused(tmp_path, capsys):
    assert error_breakdown.main(["--out", str(tmp_path / "b.json"), str(tmp_path)]) == 2
    assert "no timeseries.csv" in capsys.readouterr().err
    assert not (tmp_path / "b.json").exists()
