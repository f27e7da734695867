"""`syntrack ros run` end to end, in the sandbox: the real controller and sim nodes in lockstep
give `syntrack run`'s metrics (to the heading quaternion's last bits: interface.py), and
`syntrack score` on the recorded bag gives `ros run`'s own metrics.json exactly."""

from __future__ import annotations

import json
import math
from pathlib import Path

from syntrack.cli import main

SHORT = ["--set", "duration_s=5", "--set", "metrics.steady_from_s=2",
         "--set", "transcendentals=libm"]


def _numbers(value, path=""):
    """Every number of a metrics.json, by its path."""
    if isinstance(value, dict):
        for key, inner in value.items():
            yield from _numbers(inner, f"{path}.{key}")
    elif isinstance(value, list):
        for i, inner in enumerate(value):
            yield from _numbers(inner, f"{path}[{i}]")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, float(value)


def _metrics(folder: Path) -> dict[str, float]:
    return dict(_numbers(json.loads((folder / "metrics.json").read_text())))


def test_lockstep_gives_the_simulators_metrics_and_score_gives_the_runs(tmp_path):
    ros, sim, scored = tmp_path / "ros", tmp_path / "sim", tmp_path / "scored"
    assert main(["ros", "run", "paper-eight", *SHORT, "--quiet", "--out", str(ros)]) == 0
    assert (ros / "bag" / "metadata.yaml").is_file() and (ros / "timeseries.csv").is_file()
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--out", str(sim)]) == 0
    got, want = _metrics(ros), _metrics(sim)
    assert got.keys() == want.keys() and len(got) > 10
    for key, value in want.items():
        assert math.isclose(got[key], value, rel_tol=1e-12, abs_tol=1e-15), key
    assert main(["score", str(ros / "bag"), "--scenario", "paper-eight", *SHORT, "--no-plots",
                 "--quiet", "--out", str(scored)]) == 0
    assert _metrics(scored) == got
