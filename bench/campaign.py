"""Benchmark of `syntrack montecarlo` on Dask: --workers 2 (a LocalCluster) against the
in-process executor, the same study side by side.

    .venv/bin/python bench/campaign.py [--runs N] [--duration-s T]   # also in bench/run.py
    .venv/bin/python bench/campaign.py --runs 1000000 --executors workers --json m.json

paper-eight with its disturbances (torque noise, slips), robot.mass_kg varied +-20 %. Each
study is a new `syntrack montecarlo` process; measured: wall time, the peak resident memory
(VmHWM, sampled from /proc every SAMPLE_S) of the study's process and of each of its
descendants (the workers), robot-steps/s end to end, and the CPU time of the study and all
its processes (what a loaded machine does not change much). With both executors, runs.csv and
summary.json of the two must be identical (exit 1 otherwise), and the overhead is
(wall on workers - wall in process) / wall in process: on a 2-core machine both use both
cores, so it measures what Dask costs (start-up, shards) against what it gains (each
worker runs its chunks' Python part too, in parallel). Memory is bounded by design: rows
are streamed to runs.csv (in process) or to one shard per chunk (workers), and the summary
reads runs.csv in blocks; the study is refused here if a process passes PEAK_LIMIT_MIB.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

RUNS, DURATION_S = 4096, 10.0  # 8.2e6 robot-steps: a minute or so here
VARY = "robot.mass_kg=uniform:-20%,+20%"
SAMPLE_S = 0.2
PEAK_LIMIT_MIB = 1024  # the bound per process
EXECUTORS = {"in-process": (), "workers": ("--workers", "2")}


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as f:
                    kids = [int(k) for k in f.read().split()]
                out += kids
                todo += kids
        except OSError:
            continue
    return out


def _hwm_kib(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


class PeakMemory:
    """Samples VmHWM (the process's own peak RSS so far) of a process and its descendants
    until stopped; the peak of each process seen, in KiB."""

    def __init__(self, pid: int):
        self.pid, self.peaks, self._stop = pid, {}, threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        while not self._stop.is_set():
            for p in [self.pid, *_descendants(self.pid)]:
                kib = _hwm_kib(p)
                if kib is not None:
                    self.peaks[p] = max(self.peaks.get(p, 0), kib)
            self._stop.wait(SAMPLE_S)

    def stop(self) -> dict:
        self._stop.set()
        self._thread.join()
        own = self.peaks.get(self.pid, 0) / 1024
        others = sorted((kib / 1024 for p, kib in self.peaks.items() if p != self.pid),
                        reverse=True)
        return {"peak_MiB": own, "largest_other_MiB": others[0] if others else 0.0,
                "other_processes": len(others)}


def study(n_runs: int, duration_s: float, out: Path, *extra: str) -> dict:
    """wall_s and the peaks (the study's process, its largest descendant) of one study."""
    exe = Path(sys.executable).parent / "syntrack"
    steady = min(20.0, duration_s / 2)
    cmd = [str(exe), "montecarlo", "paper-eight", "--runs", str(n_runs), "--vary", VARY,
           "--set", f"duration_s={duration_s:g}", "--set", f"metrics.steady_from_s={steady:g}",
           "--no-plots", "--quiet", "--out", str(out), *extra]
    load_before = os.getloadavg()[0]
    started = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    memory = PeakMemory(proc.pid)
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.append(proc.stderr.read()), daemon=True)
    reader.start()
    # wait4: the CPU time of the study and of every process it waited for (its workers)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - started
    proc.returncode = os.waitstatus_to_exitcode(status)
    reader.join()
    peaks = memory.stop()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {''.join(err).strip()[-500:]}")
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, **peaks,
            "load_average_1min": [load_before, os.getloadavg()[0]]}


def measure(n_runs: int = RUNS, duration_s: float = DURATION_S,
            executors: tuple[str, ...] = tuple(EXECUTORS)) -> dict:
    """The studies side by side (exit 1 if their results differ): wall times, rates, peaks,
    the task size and the shard volume."""
    n_steps = round(duration_s / 0.005)
    steps = n_runs * n_steps
    cores = os.cpu_count() or 1
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        study(64, duration_s, tmp / "warm")  # compile or load the cache first
        for name in executors:
            r = study(n_runs, duration_s, tmp / name, *EXECUTORS[name])
            results[name] = {**r, "robot_steps_per_s": steps / r["wall_s"],
                             "robot_steps_per_s_per_core": steps / r["wall_s"] / cores,
                             "runs_per_s": n_runs / r["wall_s"]}
        m = {"runs": n_runs, "steps_per_run": n_steps, "robot_steps": steps, "cores": cores,
             "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), **results}
        if "workers" in results:
            shard_dir = tmp / "workers" / "shards"
            shard_bytes = sum(p.stat().st_size for p in shard_dir.glob("*.parquet"))
            chunk_runs = json.loads((shard_dir / "study.json").read_text())["chunk_runs"]
            m.update(chunk_runs=chunk_runs, tasks=-(-n_runs // chunk_runs),
                     shard_bytes_per_run=shard_bytes / n_runs,
                     shard_MiB_per_1e6_runs=shard_bytes / n_runs * 1e6 / 2**20)
        if len(results) == 2:
            same = all((tmp / "in-process" / f).read_bytes() == (tmp / "workers" / f).read_bytes()
                       for f in ("runs.csv", "summary.json"))
            if not same:
                raise SystemExit("montecarlo --workers 2: runs.csv or summary.json differ from "
                                 "the in-process study")
            here, dask = results["in-process"], results["workers"]
            m.update(identical=same, overhead=(dask["wall_s"] - here["wall_s"]) / here["wall_s"],
                     cpu_overhead=(dask["cpu_s"] - here["cpu_s"]) / here["cpu_s"])
    over = [f"{n} {r[k]:.0f} MiB" for n, r in results.items()
            for k in ("peak_MiB", "largest_other_MiB") if r[k] > PEAK_LIMIT_MIB]
    if over:
        raise SystemExit(f"a process passed {PEAK_LIMIT_MIB} MiB: {', '.join(over)}")
    # the former keys, for bench/run.py and docs
    m["in_process"], m["workers_2"] = results.get("in-process"), results.get("workers")
    return m


def distributed_lines(n_runs: int = RUNS, duration_s: float = DURATION_S) -> list[str]:
    """The markdown lines of the comparison (exit 1 if the results differ)."""
    m = measure(n_runs, duration_s)
    here, dask = m["in_process"], m["workers_2"]
    lines = ["", f"`syntrack montecarlo paper-eight --runs {n_runs:,}` ({duration_s:g} s runs, "
             f"disturbances on, {VARY}; {m['robot_steps']:.2g} robot-steps), the same study "
             "side by side (bench/campaign.py):", "",
             "| executor | wall | robot-steps/s | peak memory: study process | largest worker "
             "process |", "|---|---|---|---|---|"]
    for name, r in (("in this process (default)", here),
                    (f"`--workers 2` (LocalCluster, {m['tasks']} tasks of {m['chunk_runs']:,} "
                     "runs)", dask)):
        worker = f"{r['largest_other_MiB']:.0f} MiB" if r["other_processes"] else "-"
        lines.append(f"| {name} | {r['wall_s']:.1f} s | {r['robot_steps_per_s']:,.0f} | "
                     f"{r['peak_MiB']:.0f} MiB | {worker} |")
    lines += ["", f"Overhead of `--workers 2` against in-process: {m['overhead']:+.1%} wall, "
              f"{m['cpu_overhead']:+.1%} CPU time; "
              "runs.csv and summary.json identical; shards "
              f"{m['shard_bytes_per_run']:,.0f} bytes a run "
              f"({m['shard_MiB_per_1e6_runs']:,.0f} MiB per 10^6 runs)."]
    return lines


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=RUNS)
    ap.add_argument("--duration-s", type=float, default=DURATION_S)
    ap.add_argument("--executors", default=",".join(EXECUTORS),
                    help=f"comma-separated, of {', '.join(EXECUTORS)} (default both)")
    ap.add_argument("--json", type=Path, default=None, metavar="PATH",
                    help="write the measurements there instead of printing the table")
    args = ap.parse_args()
    chosen = tuple(e.strip() for e in args.executors.split(",") if e.strip())
    if not chosen or any(e not in EXECUTORS for e in chosen):
        ap.error(f"--executors: expected some of {', '.join(EXECUTORS)}")
    if args.json is not None:
        args.json.write_text(json.dumps(measure(args.runs, args.duration_s, chosen),
                                        indent=2) + "\n")
    elif len(chosen) == 2:
        print("\n".join(distributed_lines(args.runs, args.duration_s)))
    else:
        print(json.dumps(measure(args.runs, args.duration_s, chosen), indent=2))
