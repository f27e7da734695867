"""`syntrack tune` and `syntrack compare` on --workers 2 (a LocalCluster): every output the same
bytes as in this process (report.json: all but its timings)."""

import re

from syntrack.cli import main

EIGHT = ["paper-eight", "--set", "duration_s=4", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
TUNE = ["--gains", "k_x,T_v_s", "--runs-per-candidate", "12", "--generations", "2",
        "--candidates", "4", "--holdout", "40", "--vary", "robot.mass_kg=uniform:-20%,+20%",
        "--no-plots", "--quiet"]
TIMING = re.compile(r'\n  "timing": \{[^}]*\}')


def outputs(folder) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_tune_on_two_workers_writes_the_in_process_outputs(tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    assert main(["tune", *EIGHT, *TUNE, "--out", str(here)]) == 0
    assert main(["tune", *EIGHT, *TUNE, "--workers", "2", "--out", str(there)]) == 0
    a, b = outputs(here), outputs(there)
    assert sorted(a) == sorted(b) == ["candidates.csv", "history.csv", "report.json",
                                      "report.md", "scenario.toml", "tuned.toml"]
    for name in a:
        if name == "report.json":  # its timings differ, and only they
            assert len(TIMING.findall(a[name].decode())) == 1
            a[name], b[name] = (TIMING.sub("", x[name].decode()) for x in (a, b))
        assert a[name] == b[name], name


def test_compare_on_two_workers_writes_the_in_process_outputs(tmp_path):
    words = ["compare", *EIGHT, "--controllers", "cascade-synergetic,cascade-pi,kinematic-ideal",
             "--runs", "33", "--no-plots", "--quiet"]
    here, there = tmp_path / "here", tmp_path / "there"
    assert main([*words, "--out", str(here)]) == 0
    assert main([*words, "--workers", "2", "--out", str(there)]) == 0
    a, b = outputs(here), outputs(there)
    assert sorted(a) == ["comparison.csv", "comparison.md", "scenario.toml"]
    assert a == b
