"""Benchmark of `syntrack montecarlo` on Dask: --workers 2 (a LocalCluster) against the
in-process executor, the same study side by side.

    .venv/bin/python bench/campaign.py [--runs N] [--duration-s T]   # also in bench/run.py

paper-eight with its disturbances (torque noise, slips), robot.mass_kg varied +-20 %. Each
study is a new `syntrack montecarlo` process; measured: wall time, peak resident memory of
the study's process itself and the largest of its worker processes (RUSAGE_CHILDREN of an
intermediate process that waits for them all), robot-steps/s end to end. runs.csv and
summary.json of the two must be identical (exit 1 otherwise). The overhead is
(wall on workers - wall in process) / wall in process: on a 2-core machine both use both
cores, so it measures what Dask costs (start-up, shards, runs.csv from them).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

RUNS, DURATION_S = 4096, 10.0  # 8.2e6 robot-steps: a minute or so here
VARY = "robot.mass_kg=uniform:-20%,+20%"

# runs the study and reports its own peak and that of its largest (waited-for) descendant
MEASURE = """
import json, os, resource, subprocess, sys, time
t = time.perf_counter()
proc = subprocess.Popen(sys.argv[1:])
_, status, usage = os.wait4(proc.pid, 0)
wall = time.perf_counter() - t
print(json.dumps({"code": os.waitstatus_to_exitcode(status), "wall_s": wall,
                  "peak_MiB": usage.ru_maxrss / 1024}))
"""


def study(n_runs: int, duration_s: float, out: Path, *extra: str) -> dict:
    """wall_s, peak_MiB (the study's process) and workers_peak_MiB of one study."""
    exe = Path(sys.executable).parent / "syntrack"
    steady = min(20.0, duration_s / 2)
    cmd = [str(exe), "montecarlo", "paper-eight", "--runs", str(n_runs), "--vary", VARY,
           "--set", f"duration_s={duration_s:g}", "--set", f"metrics.steady_from_s={steady:g}",
           "--no-plots", "--quiet", "--out", str(out), *extra]
    # the workers are the study's children: a grandchild of this wrapper's
    wrapper = MEASURE + """
import resource
print(json.dumps({"descendants_peak_MiB":
                  resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))
"""
    done = subprocess.run([sys.executable, "-c", wrapper, *cmd], capture_output=True, text=True)
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    if not lines or lines[0]["code"] != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip()[-500:]}")
    return {**lines[0], **lines[1]}


def measure(n_runs: int = RUNS, duration_s: float = DURATION_S) -> dict:
    """The two studies side by side (exit 1 if their results differ): wall times, rates,
    peaks, the task size and the shard volume."""
    import os

    n_steps = round(duration_s / 0.005)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        study(64, duration_s, tmp / "warm")  # compile or load the cache first
        here = study(n_runs, duration_s, tmp / "in-process")
        dask = study(n_runs, duration_s, tmp / "workers", "--workers", "2")
        same = all((tmp / "in-process" / f).read_bytes() == (tmp / "workers" / f).read_bytes()
                   for f in ("runs.csv", "summary.json"))
        shard_dir = tmp / "workers" / "shards"
        shard_bytes = sum(p.stat().st_size for p in shard_dir.glob("*.parquet"))
        chunk_runs = json.loads((shard_dir / "study.json").read_text())["chunk_runs"]
    if not same:
        raise SystemExit("montecarlo --workers 2: runs.csv or summary.json differ from the "
                         "in-process study")
    steps = n_runs * n_steps
    cores = os.cpu_count() or 1
    return {
        "runs": n_runs, "steps_per_run": n_steps, "robot_steps": steps, "cores": cores,
        "identical": same, "chunk_runs": chunk_runs, "tasks": -(-n_runs // chunk_runs),
        "in_process": {**here, "robot_steps_per_s": steps / here["wall_s"],
                       "robot_steps_per_s_per_core": steps / here["wall_s"] / cores},
        "workers_2": {**dask, "robot_steps_per_s": steps / dask["wall_s"],
                      "robot_steps_per_s_per_core": steps / dask["wall_s"] / 2},
        "overhead": (dask["wall_s"] - here["wall_s"]) / here["wall_s"],
        "shard_bytes_per_run": shard_bytes / n_runs,
        "shard_MiB_per_1e6_runs": shard_bytes / n_runs * 1e6 / 2**20,
    }


def distributed_lines(n_runs: int = RUNS, duration_s: float = DURATION_S) -> list[str]:
    """The markdown lines of the comparison (exit 1 if the results differ)."""
    m = measure(n_runs, duration_s)
    here, dask = m["in_process"], m["workers_2"]
    lines = ["", f"`syntrack montecarlo paper-eight --runs {n_runs:,}` ({duration_s:g} s runs, "
             f"disturbances on, {VARY}; {m['robot_steps']:.2g} robot-steps), the same study "
             "side by side (bench/campaign.py):", "",
             "| executor | wall | robot-steps/s | peak memory: study process | largest process "
             "(study or worker) |", "|---|---|---|---|---|"]
    for name, r in (("in this process (default)", here),
                    (f"`--workers 2` (LocalCluster, {m['tasks']} tasks of {m['chunk_runs']:,} "
                     "runs)", dask)):
        lines.append(f"| {name} | {r['wall_s']:.1f} s | {r['robot_steps_per_s']:,.0f} | "
                     f"{r['peak_MiB']:.0f} MiB | {r['descendants_peak_MiB']:.0f} MiB |")
    lines += ["", f"Overhead of `--workers 2` against in-process: {m['overhead']:+.1%} "
              "(mostly the cluster's start-up, fixed per study); runs.csv and summary.json "
              f"identical; shards {m['shard_bytes_per_run']:,.0f} bytes a run "
              f"({m['shard_MiB_per_1e6_runs']:,.0f} MiB per 10^6 runs)."]
    return lines


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=RUNS)
    ap.add_argument("--duration-s", type=float, default=DURATION_S)
    ap.add_argument("--json", type=Path, default=None, metavar="PATH",
                    help="write the measurements there instead of printing the table")
    args = ap.parse_args()
    if args.json is not None:
        args.json.write_text(json.dumps(measure(args.runs, args.duration_s), indent=2) + "\n")
    else:
        print("\n".join(distributed_lines(args.runs, args.duration_s)))
