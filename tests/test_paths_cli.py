"""Path scenarios through the command line: a waypoint file that cannot be followed gets one
line and exit 2; a file is read relative to the scenario file; the resolved scenario records
the limits the path was planned for."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

GOOD_CSV = "x_m,y_m\n0,0\n6,0\n6,4\n0,4\n"
BAD = {
    "identical-points": ("x_m,y_m\n0,0\n3,0\n3,0\n3,3\n", "", "are the same point"),
    "corner-too-sharp": ("x_m,y_m\n0,0\n5,0\n0,0.4\n", "", "sharper than corners = \"smooth\""),
    "too-short": (GOOD_CSV, "loop = true\nmax_accel_m_s2 = 0.001\n",
                  "too short for its limits"),
    "missing-column": ("x,y_m\n0,0\n1,0\n", "", "has no column x_m"),
    "not-a-number": ("x_m,y_m\n0,0\n1,zero\n", "", "line 3: expected numbers"),
    "missing-file": (None, "", "cannot read"),
}


def _syntrack(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run([sys.executable, "-m", "syntrack", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=300)


def _scenario(folder: Path, csv_text: str | None, extra: str) -> Path:
    (folder / "data").mkdir()
    if csv_text is not None:
        (folder / "data" / "path.csv").write_text(csv_text)
    scenario = folder / "data" / "scenario.toml"
    scenario.write_text('duration_s = 2.0\n[metrics]\nsteady_from_s = 1.0\n[trajectory]\n'
                        'kind = "path"\nfile = "path.csv"\n'
                        f"max_speed_m_s = 1.0\n{extra}")
    return scenario


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_waypoint_file_that_cannot_be_followed_exits_2_with_one_line(case, tmp_path):
    csv_text, extra, message = BAD[case]
    scenario = _scenario(tmp_path, csv_text, extra)
    done = _syntrack("run", str(scenario), "--no-plots", "--out", str(tmp_path / "out"),
                     cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr
    assert not (tmp_path / "out").exists()


def test_the_file_is_read_relative_to_the_scenario_and_the_limits_are_recorded(tmp_path):
    scenario = _scenario(tmp_path, GOOD_CSV, "[robot]\nmax_wheel_torque_Nm = 10.0\n"
                         "[actuator]\nmax_wheel_speed_rad_s = 40.0\n")
    out = tmp_path / "out"
    done = _syntrack("run", str(scenario), "--no-plots", "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    resolved = tomllib.loads((out / "scenario.toml").read_text())["trajectory"]
    assert Path(resolved["file"]) == tmp_path / "data" / "path.csv"
    assert resolved["robot"]["max_wheel_torque_Nm"] == 10.0
    assert resolved["max_wheel_speed_rad_s"] == 40.0
    again = _syntrack("run", str(out / "scenario.toml"), "--no-plots", "--out",
                      str(tmp_path / "again"), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert ((tmp_path / "again" / "timeseries.csv").read_bytes()
            == (out / "timeseries.csv").read_bytes())
