"""Lockstep throughput on ROS 2: `syntrack ros run paper-eight` (20 000 control periods, the
controller and the sim as two processes in one network sandbox, every topic recorded), in
periods per second, best of several rounds, the compile cache warm (a first run fills it).

Two rates per round: the lockstep's own, between the recorder's first and last message (what
`ros run` prints), and the whole command's, n_steps over its wall time (the processes' start,
discovery and the outputs included). The target (issue 25) is >= 1 000 periods/s lockstep, 5x
real time at 200 Hz. Each round's bag is also scored (`syntrack score BAG --scenario
paper-eight`) and its metrics compared with the run's own metrics.json: the table says
whether they are equal.

Needs the ros extra, root, `unshare` and `ip` (the command sandboxes itself).

    .venv/bin/python bench/ros_lockstep.py [--rounds N] [--scenario NAME] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = "paper-eight"
TARGET_PERIODS_PER_S = 1000.0
RATE = re.compile(r"(\d+) periods lockstep at (\d+) periods/s")


def one_round(scenario: str, folder: Path) -> dict:
    """One `ros run` into folder/run and its bag scored into folder/scored: {"lockstep",
    "whole"} periods/s and whether the scored metrics equal the run's."""
    run = [sys.executable, "-m", "syntrack", "ros", "run", scenario, "--out",
           str(folder / "run")]
    start = time.perf_counter()
    done = subprocess.run(run, capture_output=True, text=True)
    wall_s = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"ros_lockstep: {' '.join(run[2:])} exited {done.returncode}: "
                         f"{done.stderr.strip().splitlines()[-1:]}")
    found = RATE.search(done.stdout)
    if found is None:
        raise SystemExit(f"ros_lockstep: no rate in the output of ros run: {done.stdout!r}")
    periods, lockstep = int(found.group(1)), float(found.group(2))
    subprocess.run([sys.executable, "-m", "syntrack", "score", str(folder / "run" / "bag"),
                    "--scenario", scenario, "--out", str(folder / "scored"), "--no-plots",
                    "--quiet"], check=True)
    ran, scored = (json.loads((folder / name / "metrics.json").read_text())
                   for name in ("run", "scored"))
    same = all(ran[w] == scored[w] for w in ("whole", "steady"))
    return {"lockstep": lockstep, "whole": periods / wall_s, "periods": periods,
            "score_equal": same}


def ros_lockstep_lines(rounds: int, scenario: str = SCENARIO) -> tuple[list[str], dict]:
    """(markdown lines, the numbers): the best of `rounds` rounds, after one that warms the
    compile cache."""
    results = []
    with tempfile.TemporaryDirectory(prefix="syntrack-ros-bench-") as tmp:
        for i in range(rounds + 1):
            results.append(one_round(scenario, Path(tmp) / f"round-{i}"))
    timed = results[1:]
    best = {key: max(r[key] for r in timed) for key in ("lockstep", "whole")}
    equal = all(r["score_equal"] for r in results)
    lines = ["| ROS 2 lockstep (`syntrack ros run`) | periods | periods/s | target | "
             "`score` = metrics.json |", "|---|---:|---:|---:|---|",
             f"| {scenario}, lockstep (recorder's first to last message) | "
             f"{timed[0]['periods']} | {best['lockstep']:.0f} | >= {TARGET_PERIODS_PER_S:g} | "
             f"{'yes' if equal else 'NO'} |",
             f"| {scenario}, the whole command (start and outputs included) | "
             f"{timed[0]['periods']} | {best['whole']:.0f} | - | - |"]
    return lines, {"rounds": rounds, "scenario": scenario, **best, "score_equal": equal,
                   "target_periods_per_s": TARGET_PERIODS_PER_S}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="best of this many (default 3)")
    ap.add_argument("--scenario", default=SCENARIO, help=f"the scenario (default {SCENARIO})")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = ap.parse_args()
    lines, numbers = ros_lockstep_lines(args.rounds, args.scenario)
    print("\n".join(lines))
    if args.json is not None:
        args.json.write_text(json.dumps(numbers, indent=2) + "\n")
    if numbers["lockstep"] < TARGET_PERIODS_PER_S or not numbers["score_equal"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
