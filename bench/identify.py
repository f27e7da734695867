"""Benchmark of `syntrack identify`: two 60 s logs (12 001 samples each, wheel columns
included) identified, as the command does it, within IDENTIFY_TARGET_S (issue 26).

    .venv/bin/python bench/identify.py      # exit 1 when slower than the target

The logs are paper-eight runs of the dynamic plant (seeds 1 and 2) written as run folders
(syntrack.identify.synthetic), simulated before the clock starts. Timed: the whole
`syntrack identify RUN1 RUN2 --out DIR` in this process (reading both CSV files, the
fits, 200 bootstrap draws, the output-error cross-check, the held-out predictions, the four
files with fit.png), best of several repeats, each into a fresh --out.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

IDENTIFY_TARGET_S = 5.0


def identify_lines(repeats: int = 3) -> tuple[list[str], float]:
    from syntrack.cli import main
    from syntrack.identify.synthetic import simulated, write_run_folder

    scenario, robot, runs = simulated("paper-eight", ["duration_s=60"], [1, 2])
    with tempfile.TemporaryDirectory() as tmp:
        folders = [str(write_run_folder(Path(tmp) / f"run{i}", scenario, s, robot))
                   for i, s in enumerate(runs)]
        best = float("inf")
        for i in range(repeats):
            started = time.perf_counter()
            code = main(["identify", *folders, "--out", f"{tmp}/out{i}", "--quiet"])
            best = min(best, time.perf_counter() - started)
            if code != 0:
                raise SystemExit(f"syntrack identify exited {code}")
    lines = ["| benchmark | wall time | target |", "|---|---|---|",
             f"| `syntrack identify` of two 60 s logs | {best:.2f} s | <= "
             f"{IDENTIFY_TARGET_S:g} s |"]
    return lines, best


if __name__ == "__main__":
    lines, best = identify_lines()
    print("\n".join(lines))
    sys.exit(0 if best <= IDENTIFY_TARGET_S else 1)
