"""The plain-C baseline of syntrack's batch loop: bench/plain_c/loop.c, one process per core.

`build()` compiles loop.c (the C library's controller, syn_step in its double build, driving
a C RK4 plant of eq. 9 corrected, numpy's PCG64 for the torque noise) with the system
compiler at bench time. `write_input` packs a scenario's reference table, robot, noise,
slips and each robot's torque-noise stream into the file loop.c reads, from syntrack's own
objects, so both loops start from the same numbers. `check_same_loop` runs robot 0 in C and
in syntrack and returns the largest position difference relative to the trajectory's size
(the same discrete loop: expected at rounding level, bench/run.py requires <= 1e-9).
`plain_c_rate` runs N robots split over os.cpu_count() processes and returns robot-steps/s
of the whole (wall time from the first start to the last exit).

    .venv/bin/python bench/plain_c.py [--robots N] [--repeats R]   # the check and both rates
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from syntrack.disturbances import Slips, TorqueNoise
from syntrack.pcg64 import STREAM_TORQUE_NOISE, pcg64_streams
from syntrack.scenario import Setup, load
from syntrack.trajectories import reference_table

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "plain_c" / "loop.c"
INCLUDE = HERE.parent / "c" / "include"
# -ffp-contract=off: no fused multiply-add, as numba compiles syntrack's loop (and the C
# library's own Makefile); the two loops then round alike and agree to the last bit.
SAME_LOOP_RTOL = 1e-9  # the same discrete loop: measured 6e-18 clean, 1e-16 disturbed
CFLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-std=c99")


def compiler() -> str:
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise SystemExit(f"bench/plain_c.py: no C compiler ({cc!r}); set CC")
    return cc


def build(folder: Path) -> tuple[Path, str]:
    """Compile loop.c into folder; returns (the executable, the command line used)."""
    exe = folder / "loop"
    cmd = [compiler(), *CFLAGS, f"-I{INCLUDE}", str(SOURCE), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True)
    version = subprocess.run([cmd[0], "--version"], capture_output=True, text=True).stdout
    return exe, f"{version.splitlines()[0] if version else cmd[0]}: {shlex.join(cmd[:5])}"


def paper_eight(disturbed: bool) -> Setup:
    """paper-eight as built in, or with its torque noise and slips off (the clean loop)."""
    overrides = [] if disturbed else ["disturbance.torque_noise.enabled=false",
                                      "disturbance.slip.enabled=false"]
    scenario, label = load("paper-eight", overrides)
    return Setup.of(scenario, label)


def write_input(path: Path, setup: Setup, seeds: list[int]) -> None:
    """The binary input of loop.c (see its read_input) for setup's robots with these seeds."""
    s = setup.scenario
    n_steps = setup.n_steps
    noise: TorqueNoise = setup.torque_noise
    slips: Slips = setup.slips
    slip_steps = slips.steps(s.dt_s, n_steps).astype(np.int64)
    steady_step = int(np.ceil(s.metrics.steady_from_s / s.dt_s - 1e-9))
    header = np.array([n_steps, len(seeds), len(slip_steps), steady_step, int(noise.enabled)],
                      dtype=np.int64)
    values = np.array([s.dt_s, slips.dx_m, slips.dy_m, s.metrics.recovery_threshold_m,
                       *setup.initial_state, noise.force_mean_N, noise.torque_mean_Nm,
                       noise.half_width, *setup.plant.pack()], dtype=np.float64)
    rng = np.stack([pcg64_streams(seed)[STREAM_TORQUE_NOISE] for seed in seeds])
    ref = reference_table(setup.reference, s.dt_s, n_steps)
    with open(path, "wb") as f:
        for part in (header, values, slip_steps, rng.astype(np.uint64),
                     np.ascontiguousarray(ref, dtype=np.float64)):
            f.write(part.tobytes())


def check_same_loop(exe: Path, folder: Path, setup: Setup, seed: int = 0) -> float:
    """Largest |(x, y)_C - (x, y)_syntrack| over robot `seed`'s run, relative to the largest
    |(x, y)| of syntrack's trajectory."""
    data, out = folder / "check.bin", folder / "check_xy.bin"
    write_input(data, setup, [seed])
    subprocess.run([str(exe), str(data), "0", "1", str(out)], check=True, capture_output=True)
    xy_c = np.fromfile(out, dtype=np.float64).reshape(-1, 2)
    run = setup.simulate_batch(record=True, seed=seed).run(0)
    xy = np.column_stack([run["x_m"], run["y_m"]])
    return float(np.hypot(*(xy_c - xy).T).max() / np.hypot(*xy.T).max())


def plain_c_rate(exe: Path, data: Path, n_robots: int, n_steps: int,
                 processes: int | None = None) -> tuple[float, float]:
    """(robot-steps/s, robot-steps per CPU-second) of n_robots (those of the input `data`)
    over `processes` processes (default: one per core), each a contiguous share; wall time
    of the whole set, CPU time (user + system) of the processes."""
    processes = processes or os.cpu_count() or 1
    shares = np.array_split(np.arange(n_robots), processes)
    t = time.perf_counter()
    procs = [subprocess.Popen([str(exe), str(data), str(share[0]), str(len(share))],
                              stdout=subprocess.DEVNULL) for share in shares if len(share)]
    cpu_s = 0.0
    for p in procs:
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        cpu_s += usage.ru_utime + usage.ru_stime
        if p.returncode != 0:
            raise SystemExit(f"bench/plain_c/loop exited with {p.returncode}")
    steps = n_robots * n_steps
    return steps / (time.perf_counter() - t), steps / cpu_s


def syntrack_rate(setup: Setup, n_robots: int,
                  transcendentals: str = "auto") -> tuple[float, float]:
    """(robot-steps/s, robot-steps per CPU-second) of syntrack's batch of n_robots (seeds
    0 .. N-1), metrics only, as `syntrack montecarlo` runs them: the call's wall time, its
    Python prologue included, and this process's CPU time (all threads) over it."""
    t, cpu = time.perf_counter(), os.times()
    setup.simulate_batch(record=False, seed=list(range(n_robots)),
                         transcendentals=transcendentals)
    wall, end = time.perf_counter() - t, os.times()
    steps = n_robots * setup.n_steps
    return steps / wall, steps / (end.user + end.system - cpu.user - cpu.system)


def plain_c_lines(n_robots: int, repeats: int) -> tuple[list[str], str, bool]:
    """Table rows (bench/run.py's columns), a note: syntrack's batch and the plain-C loop
    on paper-eight with its disturbances, the same N robots and seeds, best of `repeats`
    interleaved rounds; and whether the C loop is the same loop (clean robot 0 within
    SAME_LOOP_RTOL of syntrack's)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        exe, how = build(folder)
        clean = check_same_loop(exe, folder, paper_eight(False))
        setup = paper_eight(True)
        noisy = check_same_loop(exe, folder, setup)
        data = folder / "robots.bin"
        write_input(data, setup, list(range(n_robots)))
        syntrack_rate(setup, 2)  # compiled or loaded from the cache before timing
        syntrack_rate(setup, 2, "libm")
        best_syn = best_c = cpu_syn = cpu_c = best_libm = cpu_libm = 0.0
        for _ in range(repeats):
            rate, per_cpu = syntrack_rate(setup, n_robots)
            best_syn, cpu_syn = max(best_syn, rate), max(cpu_syn, per_cpu)
            rate, per_cpu = syntrack_rate(setup, n_robots, "libm")
            best_libm, cpu_libm = max(best_libm, rate), max(cpu_libm, per_cpu)
            rate, per_cpu = plain_c_rate(exe, data, n_robots, setup.n_steps)
            best_c, cpu_c = max(best_c, rate), max(cpu_c, per_cpu)
    steps = n_robots * setup.n_steps
    ok = clean <= SAME_LOOP_RTOL
    cores = os.cpu_count()
    lines = [
        f"| syntrack, batch of N = {n_robots:,}, paper-eight with torque noise and slips, "
        f"metrics only (transcendentals = auto, the default: poly in the SIMD lanes) | "
        f"{steps / best_syn * 1e3:,.0f} ms | {best_syn:,.0f} | | | |",
        f"| syntrack, the same batch, transcendentals = libm (the reference) | "
        f"{steps / best_libm * 1e3:,.0f} ms | {best_libm:,.0f} | | | |",
        f"| plain C, the same loop and N (bench/plain_c/loop.c: syn_step + RK4, {cores} "
        f"processes) | {steps / best_c * 1e3:,.0f} ms | {best_c:,.0f} | | | robot 0: clean "
        f"{clean:.1e}, disturbed {noisy:.1e} ({'agrees' if ok else 'DIFFERS'}: rtol "
        f"{SAME_LOOP_RTOL:g}) |",
    ]
    note = (f"Batch against plain C, paper-eight with disturbances, N = {n_robots:,} on "
            f"{cores} cores (best of {repeats} interleaved rounds): syntrack "
            f"**{best_syn / best_c:.2f}x** plain C in robot-steps/s, {cpu_syn / cpu_c:.2f}x in "
            f"robot-steps per CPU-second ({cpu_syn:,.0f} against {cpu_c:,.0f}: what a busy "
            f"machine's timings distort least); with transcendentals = libm "
            f"**{best_libm / best_c:.2f}x** ({cpu_libm / cpu_c:.2f}x per CPU-second); {how}.")
    return lines, note, ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    lines, note, ok = plain_c_lines(args.robots, args.repeats)
    print("\n".join([*lines, "", note]))
    if not ok:
        sys.exit(1)


if __name__ == "__main__":
    main()
