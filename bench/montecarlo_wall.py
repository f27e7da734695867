"""Wall time of `syntrack montecarlo paper-eight` at two or more commits, side by side.

    .venv/bin/python bench/montecarlo_wall.py main HEAD [--runs 10000] [--rounds 3]
        [--set KEY=VALUE ...]

Each commit is checked out in a temporary git worktree (its own numba cache, filled by an
untimed first study), then `python -m syntrack montecarlo paper-eight --runs N --no-plots
--quiet` runs as a new process for each commit in turn, round after round (a burst of load
hits them alike); prints the best wall time and the best CPU time (user + system, all
threads: what a busy machine distorts least) of each, with the ratios to the first commit.
`--set duration_s=0.05 --set metrics.steady_from_s=0` leaves little but the Python per run.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def study_s(checkout: Path, runs: int, sets: list[str], out: Path) -> tuple[float, float]:
    """(wall time [s], CPU time [s], all threads) of the study in a new process."""
    env = {**os.environ, "PYTHONPATH": str(checkout / "src"),
           "NUMBA_CACHE_DIR": str(checkout / ".numba-cache")}
    extra = [a for s in sets for a in ("--set", s)]
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "syntrack", "montecarlo", "paper-eight",
                             "--runs", str(runs), *extra, "--no-plots", "--quiet", "--force",
                             "--out", str(out)], env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"the study at {checkout} failed")
    return time.perf_counter() - t, usage.ru_utime + usage.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("commits", nargs="+", help="commits to compare, the first the baseline")
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    args = ap.parse_args()
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    with tempfile.TemporaryDirectory() as tmp:
        checkouts = []
        try:
            for i, commit in enumerate(args.commits):
                path = Path(tmp) / f"c{i}"
                subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach",
                                "--quiet", str(path), commit], check=True)
                checkouts.append(path)
            for i, path in enumerate(checkouts):  # compile into each cache, untimed
                # a folder per checkout: --force refuses one an older syntrack wrote (no
                # manifest.json)
                study_s(path, 40, args.sets, Path(tmp) / f"warm{i}")
            best = [float("inf")] * len(checkouts)
            cpu = [float("inf")] * len(checkouts)
            for r in range(args.rounds):
                for i, path in enumerate(checkouts):
                    wall, cpu_s = study_s(path, args.runs, args.sets, Path(tmp) / f"out{i}")
                    best[i], cpu[i] = min(best[i], wall), min(cpu[i], cpu_s)
                print(f"round {r + 1} of {args.rounds} done", file=sys.stderr)
        finally:
            for path in checkouts:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(path)], check=False)
    sets = "".join(f" --set {s}" for s in args.sets)
    print(f"`syntrack montecarlo paper-eight --runs {args.runs}{sets} --no-plots --quiet`, "
          f"best of {args.rounds} interleaved rounds; ratio to {args.commits[0]}")
    print("| commit | wall time | ratio | CPU time (all threads) | ratio |")
    print("|---|---:|---:|---:|---:|")
    for commit, b, c in zip(args.commits, best, cpu, strict=True):
        print(f"| {commit} | {b:.2f} s | {b / best[0]:.3f} | {c:.2f} s | {c / cpu[0]:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
