"""Golden results: hashes of what the commands write for the built-in scenarios, a comparison
and a Monte Carlo study, pinned so that a refactoring that claims to change nothing is checked
bit for bit (`tests/test_golden.py`, `tests/needs_mujoco/test_golden_mujoco.py`).

The hashes are in tests/data/golden.json. Regenerate them only for a change that means to
alter results, and say so in its commit:
    .venv/bin/python tests/golden.py --write
`--json` prints the hashes instead (tests/test_cpu_paths.py compares them between CPU paths);
`--no-mujoco` leaves out the MuJoCo cases, `--mujoco-only` the others, and `--case CASE`
(repeatable) picks cases.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from syntrack.cli import main
from syntrack.tuning.cma_process import numpy_simd_groups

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


def other_openblas_kernels() -> str:
    """OpenBLAS kernels this CPU runs besides Prescott (those the tune's pycma is held to)."""
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    return "Haswell" if " avx2" in flags and " fma" in flags else "Nehalem"


def generic_cpu(numba_cache: Path) -> dict[str, str]:
    """The environment of a process that runs as on the plainest x86-64: numpy's SIMD dispatch
    off (`numpy_simd_groups`) and numba compiling for a generic CPU (SSE2, no FMA), with its own
    cache (`numba_cache`, compiled anew)."""
    return {"NPY_DISABLE_CPU_FEATURES": numpy_simd_groups(), "NUMBA_CPU_NAME": "generic",
            "NUMBA_CACHE_DIR": str(numba_cache)}


def hashes_elsewhere(env: dict[str, str], *flags: str) -> dict:
    """`hashes` of the cases that `flags` pick (all by default), computed by a new interpreter
    with `env` added to this one's: {case: {file: sha256}}."""
    done = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--json", *flags],
        env={**os.environ, **env},
        capture_output=True, text=True, timeout=900, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.splitlines()[-1])


if __name__ == "__main__":
    args = sys.argv[1:]
    picked = [args[i + 1] for i, a in enumerate(args) if a == "--case"]
    cases = [case for case in CASES
             if not ("--no-mujoco" in args and case in MUJOCO_CASES)
             and not ("--mujoco-only" in args and case not in MUJOCO_CASES)
             and (not picked or case in picked)]
    found = {case: hashes(case) for case in cases}
    if "--json" in args:  # the hashes themselves (tests/test_cpu_paths.py compares them)
        print(json.dumps(found))
        sys.exit(0)
    if "--write" in args:
        GOLDEN_FILE.write_text(json.dumps(found, indent=1) + "\n")
    for case, files in found.items():
        print(f"{'same' if EXPECTED.get(case) == files else 'DIFFERENT'}: {case}")
