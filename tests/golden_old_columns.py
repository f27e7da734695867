"""The golden cases with the columns that timeseries.csv gained left out: proof that a change
which only appends columns leaves every old one byte for byte as it was.

    .venv/bin/python tests/golden_old_columns.py [--no-mujoco | --mujoco-only] [--case CASE]
        [--against REV]

Runs each case of tests/golden.py (as `hashes` does) and compares with tests/data/golden.json
(with --against REV: that file as git commit REV holds it, e.g. f48962e, the last before the
wheel columns, once golden.json holds the hashes with them):
every pinned file but timeseries.csv by its sha256 as it is, timeseries.csv by the sha256 of
its bytes with the ADDED columns (the last ones of each line, whose names the header must end
with) cut off. Prints `same: CASE` or `DIFFERENT: CASE (files)` per case; exits 1 on any
difference. For the wheel columns of issue 26 (results.LOG_SIGNALS' last four), checked
before tests/data/golden.json was written anew with them.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from golden import CASES, EXPECTED, MUJOCO_CASES
from syntrack.cli import main

ADDED = ("phi_right_rad", "phi_left_rad", "omega_wheel_right_rad_s", "omega_wheel_left_rad_s")
TIMESERIES = "timeseries.csv"


def without_added_columns(csv: bytes, added: tuple[str, ...] = ADDED) -> bytes:
    """The CSV's bytes with its last len(added) columns cut off each line (the header's last
    names must be `added`: ValueError otherwise). Its values are numbers, never quoted."""
    lines = csv.split(b"\n")
    header = lines[0].split(b",")
    if tuple(name.decode() for name in header[-len(added):]) != added:
        raise ValueError(f"the header does not end with {', '.join(added)}")
    kept = [line.rsplit(b",", len(added))[0] if line else line for line in lines]
    return b"\n".join(kept)


def old_hashes(case: str) -> dict[str, str]:
    """sha256 of each pinned file of `syntrack CASE --no-plots --quiet`, timeseries.csv's
    without the added columns."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "out"
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = main([*case.split(), "--no-plots", "--quiet", "--out", str(out)])
        assert code == 0, f"syntrack {case} exited {code}"
        found = {}
        for name in CASES[case]:
            data = (out / name).read_bytes()
            if name == TIMESERIES:
                data = without_added_columns(data)
            found[name] = hashlib.sha256(data).hexdigest()
        return found


if __name__ == "__main__":
    args = sys.argv[1:]
    picked = [args[i + 1] for i, a in enumerate(args) if a == "--case"]
    cases = [case for case in CASES
             if not ("--no-mujoco" in args and case in MUJOCO_CASES)
             and not ("--mujoco-only" in args and case not in MUJOCO_CASES)
             and (not picked or case in picked)]
    expected = EXPECTED
    if "--against" in args:
        rev = args[args.index("--against") + 1]
        expected = json.loads(subprocess.run(
            ["git", "show", f"{rev}:tests/data/golden.json"], capture_output=True, text=True,
            check=True, cwd=Path(__file__).resolve().parent).stdout)
    failed = False
    for case in cases:
        found = old_hashes(case)
        differing = [name for name, h in found.items() if expected.get(case, {}).get(name) != h]
        failed = failed or bool(differing)
        print(f"DIFFERENT: {case} ({', '.join(differing)})" if differing else f"same: {case}",
              flush=True)
    sys.exit(1 if failed else 0)
