"""How often glibc's two x86-64 builds of its libm functions disagree.

    .venv/bin/python scripts/libm_builds.py [--json FILE]

glibc picks, by CPU, an FMA build of sin, cos, exp, atan2, pow, ... (CPUs with AVX2 and FMA) or
an SSE2 build (older CPUs). This evaluates each function (through Python's `math`, which calls
glibc) on the same 10^6 arguments in two new interpreters, one as this CPU runs it and one with
the FMA build switched off (GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA), and counts the
arguments whose results differ: why syntrack's results where the compiled loop calls libm are
promised bit for bit only across CPUs with AVX2 and FMA (docs/reproducibility.md).
On a CPU without FMA, or outside glibc, both runs use the same build and nothing
differs.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

SSE2_BUILDS = "glibc.cpu.hwcaps=-AVX2,-FMA"
N_ARGUMENTS = 1_000_000
FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "atan": math.atan,
    "atan2": lambda v: math.atan2(v, 0.7), "exp": lambda v: math.exp(min(v, 700.0)),
    "log": lambda v: math.log(abs(v) + 1e-300), "pow": lambda v: min(abs(v), 1e200) ** 1.5,
    "tanh": math.tanh,
}


def arguments() -> np.ndarray:
    """The same 10^6 arguments in every process: uniform on [-100, 100] and [-2, 2], and
    magnitudes log-uniform over 2^-29 .. 2^29 (numpy's PCG64 with seed 7, scaled exactly by
    powers of two: no libm call, so both processes get the same bits)."""
    rng = np.random.default_rng(7)
    n = N_ARGUMENTS // 10
    return np.concatenate([rng.uniform(-100, 100, 3 * n), rng.uniform(-2, 2, 3 * n),
                           np.ldexp(rng.uniform(1, 2, 4 * n), rng.integers(-29, 29, 4 * n))])


def values() -> dict[str, bytes]:
    """Each function's results on `arguments()`, as float64 bytes."""
    x = arguments().tolist()
    return {name: np.array([f(v) for v in x]).tobytes() for name, f in FUNCTIONS.items()}


def in_new_process(env: dict[str, str]) -> dict[str, np.ndarray]:
    done = subprocess.run([sys.executable, __file__, "--emit"], env={**os.environ, **env},
                          capture_output=True, check=True)
    blobs = json.loads(done.stdout)
    return {name: np.frombuffer(bytes.fromhex(blob)) for name, blob in blobs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write {function: {differ, of}} to this file")
    parser.add_argument("--emit", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.emit:
        print(json.dumps({name: blob.hex() for name, blob in values().items()}))
        return
    default = in_new_process({})
    sse2 = in_new_process({"GLIBC_TUNABLES": SSE2_BUILDS})
    table = {name: {"differ": int((default[name] != sse2[name]).sum()), "of": N_ARGUMENTS}
             for name in FUNCTIONS}
    for name, row in table.items():
        print(f"{name:6s} {row['differ']:6d} of {row['of']} arguments differ")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(table, f, indent=1)


if __name__ == "__main__":
    main()
