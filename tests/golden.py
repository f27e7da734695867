"""Golden results: hashes of what the commands write for the built-in scenarios, a comparison
and a Monte Carlo study, pinned so that a refactoring that claims to change nothing is checked
bit for bit (`tests/test_golden.py`, `tests/needs_mujoco/test_golden_mujoco.py`).

The hashes are in tests/data/golden.json. Regenerate them only for a change that means to
alter results, and say so in its commit:
    .venv/bin/python tests/golden.py --write
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import sys
import tempfile
from pathlib import Path

from syntrack.cli import main

# (command arguments after `syntrack`, without --out) -> the files whose hashes are pinned
CASES = {
    "run paper-square": ["metrics.json", "timeseries.csv"],
    "run paper-eight": ["metrics.json", "timeseries.csv"],
    "run mujoco-square": ["metrics.json", "timeseries.csv"],
    "run mujoco-eight": ["metrics.json", "timeseries.csv"],
    "compare paper-eight --runs 2": ["comparison.csv"],
    "montecarlo paper-eight --runs 200 --vary robot.mass_kg=uniform:-20%,+20%":
        ["runs.csv", "summary.json"],
    # the reference arithmetic (transcendentals = "auto" is poly where the SIMD lanes run)
    "run paper-square --set transcendentals=libm": ["metrics.json", "timeseries.csv"],
    "run paper-eight --set transcendentals=libm": ["metrics.json", "timeseries.csv"],
    "compare paper-eight --runs 2 --set transcendentals=libm": ["comparison.csv"],
    "montecarlo paper-eight --runs 200 --vary robot.mass_kg=uniform:-20%,+20% --set "
    "transcendentals=libm": ["runs.csv", "summary.json"],
}
MUJOCO_CASES = {"run mujoco-square", "run mujoco-eight"}

GOLDEN_FILE = Path(__file__).resolve().parent / "data" / "golden.json"
EXPECTED: dict[str, dict[str, str]] = json.loads(GOLDEN_FILE.read_text())


def hashes(case: str) -> dict[str, str]:
    """sha256 of each pinned file that `syntrack CASE --no-plots --quiet` writes."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "out"
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = main([*case.split(), "--no-plots", "--quiet", "--out", str(out)])
        assert code == 0, f"syntrack {case} exited {code}"
        return {name: hashlib.sha256((out / name).read_bytes()).hexdigest()
                for name in CASES[case]}


if __name__ == "__main__":
    found = {case: hashes(case) for case in CASES}
    if sys.argv[1:] == ["--write"]:
        GOLDEN_FILE.write_text(json.dumps(found, indent=1) + "\n")
    for case, files in found.items():
        print(f"{'same' if EXPECTED.get(case) == files else 'DIFFERENT'}: {case}")
