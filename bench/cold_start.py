"""A newcomer's first commands: `syntrack run paper-eight --no-plots --quiet`, then `syntrack
montecarlo paper-eight --runs 100 --no-plots --quiet` right after it, each a new process,
wall time, cold (the pair with its own empty NUMBA_CACHE_DIR, as on a new machine or after
any change to syntrack's sources) and warm (the same pair again on that cache).

The issue's targets (issue 23, "Start-up"): a cold run <= 10 s, the Monte Carlo after it
<= 5 s. Prints a markdown table; --json FILE writes the same numbers:
{"rounds": N, "cold": {"run_s": .., "montecarlo_s": ..}, "warm": {...}, "targets": {...}},
each the best of the rounds.

    .venv/bin/python bench/cold_start.py [--rounds N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS_S = {"run_s": 10.0, "montecarlo_s": 5.0}
COMMANDS = {
    "run_s": ["run", "paper-eight", "--no-plots", "--quiet"],
    "montecarlo_s": ["montecarlo", "paper-eight", "--runs", "100", "--no-plots", "--quiet"],
}


def _wall_s(argv: list[str], cache: str, out: str) -> float:
    """Wall time [s] of `syntrack *argv --out out` in a new process on that numba cache."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "syntrack", *argv, "--out", out], env=env,
                   check=True)
    return time.perf_counter() - started


def one_round() -> dict[str, dict[str, float]]:
    """{"cold": {...}, "warm": {...}}: the pair on a new empty cache, then again on it."""
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "numba")
        times: dict[str, dict[str, float]] = {"cold": {}, "warm": {}}
        for state in times:
            for key, argv in COMMANDS.items():
                times[state][key] = _wall_s(argv, cache, os.path.join(tmp, f"{state}-{key}"))
        return times


def cold_start_lines(rounds: int) -> tuple[list[str], dict]:
    """(markdown lines, the numbers as --json writes them): best of `rounds` rounds."""
    best: dict[str, dict[str, float]] = {}
    for _ in range(rounds):
        for state, times in one_round().items():
            for key, seconds in times.items():
                best.setdefault(state, {})[key] = min(best.get(state, {}).get(key, 1e300),
                                                      seconds)
    lines = ["| `syntrack` command, new process | cold cache | warm cache | target (cold) |",
             "|---|---:|---:|---:|"]
    for key, argv in COMMANDS.items():
        lines.append(f"| `{' '.join(argv)}` | {best['cold'][key]:.1f} s | "
                     f"{best['warm'][key]:.1f} s | <= {TARGETS_S[key]:g} s |")
    return lines, {"rounds": rounds, **best, "targets": TARGETS_S}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1, help="best of this many (default 1)")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = ap.parse_args()
    lines, numbers = cold_start_lines(args.rounds)
    print("\n".join(lines))
    if args.json is not None:
        args.json.write_text(json.dumps(numbers, indent=2) + "\n")


if __name__ == "__main__":
    main()
