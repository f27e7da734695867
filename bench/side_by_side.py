"""Speed of two or more commits side by side: has a change made syntrack slower?

    .venv/bin/python bench/side_by_side.py b8aef2e HEAD [--rounds 4]

Each commit is checked out in a temporary git worktree and measured in new processes with its
own numba cache, the commits interleaved round by round so that a burst of load on this
shared machine hits them alike: a warm single run of clean paper-eight (100 s, 20 000 steps),
a batch of 2000 such runs, a batch of 2000 runs of paper-eight with its disturbances (torque
noise and slips, the seeds 0..1999), all with transcendentals = "libm" (what a commit without
the key computes with), the same with simulate_batch(transcendentals="poly") (libm where a
commit has no such option), and the per-call Python overhead (a 0.05 s run).
Prints the best of the rounds for each (the least disturbed figure), with the ratio to the
first commit.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, time
from syntrack import scenario as sc
try:  # libm, the reference, where a commit has the key (its default became "auto")
    sc.load("paper-eight", ["transcendentals=libm"])
    libm = ["transcendentals=libm"]
except Exception:  # a commit before the key: libm is all it has
    libm = []
clean = ["disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false", *libm]
setup = sc.Setup.of(*sc.load("paper-eight", clean))
disturbed = sc.Setup.of(*sc.load("paper-eight", libm))
short = sc.Setup.of(*sc.load("paper-eight", [*clean, "duration_s=0.05",
                                              "metrics.steady_from_s=0.01"]))
setup.simulate(); setup.simulate_batch(record=False, seed=list(range(200)))
disturbed.simulate_batch(record=False, seed=list(range(200)))
try:
    disturbed.simulate_batch(record=False, seed=[0], transcendentals="poly")
    poly = {"transcendentals": "poly"}
except TypeError:  # a commit before the option
    poly = {}
disturbed.simulate_batch(record=False, seed=list(range(200)), **poly)
for _ in range(50):
    short.simulate()

def best(f, n):
    times = []
    for _ in range(n):
        t = time.perf_counter(); f(); times.append(time.perf_counter() - t)
    return min(times)

print(json.dumps({
    "single_ms": 1e3 * best(setup.simulate, 30),
    "batch_Msteps_s": 2000 * setup.n_steps / best(
        lambda: setup.simulate_batch(record=False, seed=list(range(2000))), 5) / 1e6,
    "disturbed_Msteps_s": 2000 * disturbed.n_steps / best(
        lambda: disturbed.simulate_batch(record=False, seed=list(range(2000))), 5) / 1e6,
    "poly_Msteps_s": 2000 * disturbed.n_steps / best(
        lambda: disturbed.simulate_batch(record=False, seed=list(range(2000)), **poly), 5) / 1e6,
    "overhead_us": 1e6 * best(short.simulate, 300),
}))
"""


def measure(checkout: Path, cache: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(checkout / "src"), "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("commits", nargs="+", help="commits to compare, the first the baseline")
    parser.add_argument("--rounds", type=int, default=4)
    args = parser.parse_args()
    # a SIGTERM (e.g. from `timeout`) must still remove the worktrees in the finally below
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    with tempfile.TemporaryDirectory() as tmp:
        checkouts = []
        for i, commit in enumerate(args.commits):
            path = Path(tmp) / f"c{i}"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                            str(path), commit], check=True)
            checkouts.append(path)
        try:
            for path in checkouts:  # compile into each cache once, untimed
                measure(path, path / ".numba-cache")
            best: list[dict] = [{} for _ in checkouts]
            for r in range(args.rounds):
                for i, path in enumerate(checkouts):
                    got = measure(path, path / ".numba-cache")
                    for key, value in got.items():
                        better = max if key.endswith("Msteps_s") else min
                        best[i][key] = better(best[i].get(key, value), value)
                print(f"round {r + 1} of {args.rounds} done", file=sys.stderr)
        finally:
            for path in checkouts:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(path)], check=False)
    print(f"best of {args.rounds} rounds, interleaved; ratio to {args.commits[0]}")
    print("| commit | warm single run | batch (2000 robots) | batch with disturbances "
          "| the same, poly | Python per call |")
    print("|---|---:|---:|---:|---:|---:|")
    for commit, b in zip(args.commits, best, strict=True):
        base = best[0]
        print(f"| {commit} | {b['single_ms']:.2f} ms ({b['single_ms'] / base['single_ms']:.3f}) "
              f"| {b['batch_Msteps_s']:.2f} M steps/s "
              f"({b['batch_Msteps_s'] / base['batch_Msteps_s']:.3f}) "
              f"| {b['disturbed_Msteps_s']:.2f} M steps/s "
              f"({b['disturbed_Msteps_s'] / base['disturbed_Msteps_s']:.3f}) "
              f"| {b['poly_Msteps_s']:.2f} M steps/s "
              f"({b['poly_Msteps_s'] / base['poly_Msteps_s']:.3f}) "
              f"| {b['overhead_us']:.0f} µs ({b['overhead_us'] / base['overhead_us']:.3f}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
