"""Benchmarks: syntrack against what a user would write instead, side by side, in one run.

    make bench            # or: .venv/bin/python bench/run.py [--quick]

Scenario: clean paper-eight (figure-eight, start (0, 2, 0), no noise or slips), 100 s at
dt = 0.005 s: 20 000 RK4 steps per robot. Measured in one process, one after the other:
syntrack cold (new processes, with and without a compile cache) and warm, batches of N
robots; python-control's input_output_response and scipy's solve_ivp (RK45) of the same closed
loop in continuous time; a plain-Python RK4 loop of the same discrete loop; the plain-C loop
(bench/plain_c.py: the C library's syn_step and a C RK4 plant, compiled now with the system
compiler, one process per core) against syntrack's batch on paper-eight with its torque noise
and slips, the same N robots and seeds, interleaved rounds. Each peer's whole
trajectory must agree with syntrack's: the largest position difference over the run, relative
to the size of the trajectory (its largest |p|), within a tolerance (1e-9 for the same discrete
loop, 2e-3 for continuous control against control held over 5 ms steps); the bench exits 1
otherwise. Then, as separate processes (wall time and peak resident memory of the whole
`syntrack montecarlo` process): a 10 000-run Monte Carlo of paper-eight with its
disturbances, and a 10^6-run one of 1 s each (200 steps, disturbances on) whose peak must stay
within 1 GiB; and `syntrack animate` of a 100 s run at 4x, 25 fps, 720p (bench/animation.py:
target <= 30 s for the MP4). Prints a markdown table with the machine's description and writes it to
bench/results/latest.md. Timings are wall-clock, best of several repeats. A single run as a user
runs it (bench/whole_process.py): `import syntrack`, `syntrack run paper-eight` with and
without figures and the python-control script of the same loop, each a new process. A
newcomer's first commands (bench/cold_start.py): `syntrack run paper-eight` and a 100-run
Monte Carlo after it, new processes, on an empty numba cache and again warm.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from animation import animation_lines  # noqa: E402
from campaign import distributed_lines  # noqa: E402
from cold_start import cold_start_lines  # noqa: E402
from continuous import python_control_run, solve_ivp_run  # noqa: E402
from floor import floor_rate  # noqa: E402
from plain_c import plain_c_lines  # noqa: E402
from plain_python import simulate_plain  # noqa: E402
from syntrack.controllers import CascadeSynergetic  # noqa: E402
from syntrack.models import DynamicPlant  # noqa: E402
from syntrack.robot import RobotParams  # noqa: E402
from syntrack.simulate import simulate_batch  # noqa: E402
from syntrack.trajectories import FigureEight, reference_table  # noqa: E402
from tune import tune_lines  # noqa: E402
from whole_process import whole_process_lines  # noqa: E402

X0 = (0.0, 2.0, 0.0, 0.0, 0.0)
DURATION_S, DT_S = 100.0, 0.005
N_STEPS = round(DURATION_S / DT_S)
STEADY_FROM_S = 20.0
REFERENCE = FigureEight(10.0, 0.2)
SAME_LOOP_RTOL = 1e-9  # plain Python runs the identical discrete loop (measured 4e-16)
CONTINUOUS_RTOL = 2e-3  # continuous control vs control held over 5 ms steps (measured 8.5e-4)
PLAIN_C_ROBOTS = 1000  # bench/plain_c.py: the batch against plain C, paper-eight disturbed
MC_MEMORY_RUNS = 1_000_000
MC_MEMORY_DURATION_S = 1.0  # 200 steps a run: the rows, not the steps, are what grows
MC_MEMORY_LIMIT_MIB = 1024.0

COLD_SCRIPT = """
import time
t0 = time.perf_counter()
from syntrack.controllers import CascadeSynergetic
from syntrack.models import DynamicPlant
from syntrack.simulate import simulate
from syntrack.trajectories import FigureEight
t1 = time.perf_counter()
simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(), initial_state=(0, 2, 0))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {np.__version__}, numba {numba.__version__}")


def best_of(fn, repeats: int):
    """(best wall time [s], last result)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def run_batch(n: int, record: bool):
    return simulate_batch(REFERENCE, CascadeSynergetic(), DynamicPlant(), initial_state=X0,
                          seed=list(range(n)) if n > 1 else 0, duration_s=DURATION_S, dt_s=DT_S,
                          record=record, steady_from_s=STEADY_FROM_S)


def steady_rmse(xy: np.ndarray, ref_xy: np.ndarray) -> float:
    """Steady position RMSE [m] of positions xy against the reference, both shape (n, 2)."""
    err = np.hypot(*(ref_xy - xy).T)
    t = np.arange(err.shape[0]) * DT_S
    return float(np.sqrt(np.mean(err[t >= STEADY_FROM_S] ** 2)))


def trajectory_difference(xy: np.ndarray, xy_syntrack: np.ndarray) -> float:
    """Largest position difference over the whole run relative to the trajectory's size."""
    return float(np.hypot(*(xy - xy_syntrack).T).max() / np.hypot(*xy_syntrack.T).max())


def cold_start() -> tuple[float, float, float]:
    """(import [s], first run with an empty numba cache [s], first run with it warm [s])."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = []
        for _ in range(2):
            p = subprocess.run([sys.executable, "-c", COLD_SCRIPT], env=env, check=True,
                               capture_output=True, text=True)
            out.append([float(v) for v in p.stdout.split()])
    return out[1][0], out[0][1], out[1][1]


def monte_carlo(n_runs: int, *extra: str) -> tuple[float, float]:
    """(wall time [s], peak resident memory [MiB] of that process alone) of
    `syntrack montecarlo paper-eight --runs n_runs *extra` in a new process."""
    exe = Path(sys.executable).parent / "syntrack"
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        proc = subprocess.Popen([str(exe), "montecarlo", "paper-eight", "--runs", str(n_runs),
                                 *extra, "--no-plots", "--quiet", "--out", f"{out}/mc"])
        _, status, usage = os.wait4(proc.pid, 0)  # this child's own peak, not the largest child's
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"syntrack montecarlo --runs {n_runs} exited with {proc.returncode}")
    return wall, usage.ru_maxrss / 1024


def cli_run_s(repeats: int) -> float:
    """Best wall time of `syntrack run paper-square` (figures and files included), cache warm."""
    exe = Path(sys.executable).parent / "syntrack"
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(exe), "run", "paper-square", "--quiet", "--force", "--out", out]
        subprocess.run(cmd, check=True)  # the first run may fill caches
        return best_of(lambda: subprocess.run(cmd, check=True), repeats)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer repeats; no N = 10000 batch, no 10 000-run Monte Carlo")
    args = ap.parse_args()
    reps = 3 if args.quick else 10
    sizes = (1, 100, 2000) if args.quick else (1, 100, 2000, 10000)

    run_batch(1, True)  # compile, or load the cache, before timing
    import_s, cold_s, cached_s = cold_start()
    t_warm, batch = best_of(lambda: run_batch(1, True), reps)
    rmse_syntrack = float(batch.run_metrics(0).steady["rmse_position_m"])
    t_warm_metrics, _ = best_of(lambda: run_batch(1, False), reps)

    run0 = batch.run(0)
    xy_syntrack = np.column_stack([run0["x_m"], run0["y_m"]])
    ref = reference_table(REFERENCE, DT_S, N_STEPS)
    ref_xy = np.ascontiguousarray(ref[:, :2])
    t_grid = np.arange(N_STEPS + 1) * DT_S
    peers = [
        ("python-control input_output_response (RK45, rtol 1e-8)",
         lambda: python_control_run(t_grid, X0), CONTINUOUS_RTOL),
        ("scipy solve_ivp RK45, Python right-hand side (rtol 1e-8)",
         lambda: solve_ivp_run(t_grid, X0), CONTINUOUS_RTOL),
        ("plain-Python RK4 loop, same discrete loop",
         lambda: simulate_plain(ref, RobotParams(), X0, DT_S), SAME_LOOP_RTOL),
    ]
    peer_rows = []
    for name, fn, rtol in peers:
        t, xy = best_of(fn, 1 if args.quick else 2)
        peer_rows.append((name, t, steady_rmse(xy, ref_xy),
                          trajectory_difference(xy, xy_syntrack), rtol))

    lines = [
        f"Machine: {machine()}",
        f"Scenario: clean paper-eight, {DURATION_S:g} s at dt = {DT_S:g} s "
        f"({N_STEPS} RK4 steps per robot)",
        "",
        "| what | wall time | robot-steps/s | time / syntrack's warm run | steady RMSE "
        "| trajectory vs syntrack's |",
        "|---|---:|---:|---:|---:|---:|",
        f"| syntrack, first run in a new process, empty compile cache | {cold_s:.2f} s | | "
        f"{cold_s / t_warm:,.0f}x | | |",
        f"| syntrack, first run in a new process, compile cache warm | {cached_s * 1e3:.0f} ms "
        f"| | {cached_s / t_warm:,.0f}x | | |",
        f"| **syntrack, one run, warm (full time series)** | **{t_warm * 1e3:.1f} ms** | "
        f"{N_STEPS / t_warm:,.0f} | 1x | {rmse_syntrack:.3e} m | |",
        f"| syntrack, one run, warm, metrics only | {t_warm_metrics * 1e3:.1f} ms | "
        f"{N_STEPS / t_warm_metrics:,.0f} | {t_warm_metrics / t_warm:.2f}x | | |",
    ]
    best_rate = 0.0
    for n in sizes:
        t, _ = best_of(lambda n=n: run_batch(n, False), reps if n <= 100 else 2)
        best_rate = max(best_rate, n * N_STEPS / t)
        lines.append(f"| syntrack, batch of N = {n:,}, metrics only | {t * 1e3:,.0f} ms | "
                     f"{n * N_STEPS / t:,.0f} | | | |")
    floor = floor_rate(2000, N_STEPS)
    poly_floor = floor_rate(2000, N_STEPS, poly=True)
    lines.append(f"| bound: the loop's 12 sin/cos + 1 hypot per step alone, libm, N = 2,000 "
                 f"(bench/floor.py) | | {floor:,.0f} | | | |")
    lines.append(f"| bound: the same with poly_trig in SIMD lanes (what the default, "
                 f"transcendentals = auto, runs here) | | {poly_floor:,.0f} | | | |")
    c_rows, c_note, agree = plain_c_lines(PLAIN_C_ROBOTS // 5 if args.quick else PLAIN_C_ROBOTS,
                                          2 if args.quick else 3)
    lines += c_rows
    for name, t, rmse, diff, rtol in peer_rows:
        ok = diff <= rtol
        agree &= ok
        lines.append(f"| {name} | {t * 1e3:,.0f} ms | {N_STEPS / t:,.0f} | "
                     f"**{t / t_warm:,.0f}x** | {rmse:.3e} m | {diff:.1e} "
                     f"({'agrees' if ok else 'DIFFERS'}: rtol {rtol:g}) |")
    lines += ["", f"`syntrack run paper-square` again (5 figures, 20 001-row CSV): "
              f"{cli_run_s(3):.2f} s wall.",
              f"Import of syntrack in a new process: {import_s * 1e3:.0f} ms. "
              f"The best batch (transcendentals = auto: poly in the lanes) runs at "
              f"{best_rate / poly_floor:.0%} of the poly lanes' transcendental bound "
              f"({best_rate / floor:.0%} of libm's).", c_note, ""]
    process_lines, process_ok = whole_process_lines(2 if args.quick else 5, CONTINUOUS_RTOL)
    lines += [*process_lines, ""]
    lines += [*cold_start_lines(1)[0], ""]  # bench/cold_start.py: empty caches, then warm
    memory_ok = True
    if not args.quick:
        wall, peak = monte_carlo(10000)
        lines.append(f"`syntrack montecarlo paper-eight --runs 10000 --no-plots` (torque noise "
                     f"and slips, 2e8 RK4 steps): {wall:.1f} s wall, peak memory "
                     f"{peak:.0f} MiB, {10000 * N_STEPS / wall:,.0f} robot-steps/s end to end.")
        steps = round(MC_MEMORY_DURATION_S / DT_S)
        wall, peak = monte_carlo(MC_MEMORY_RUNS, "--set", f"duration_s={MC_MEMORY_DURATION_S:g}",
                                 "--set", "metrics.steady_from_s=0")
        memory_ok = peak <= MC_MEMORY_LIMIT_MIB
        lines.append(f"`syntrack montecarlo paper-eight --runs {MC_MEMORY_RUNS:,} --set "
                     f"duration_s={MC_MEMORY_DURATION_S:g} --set metrics.steady_from_s=0 "
                     f"--no-plots` ({steps} steps a run, {MC_MEMORY_RUNS * steps:.0e} RK4 steps): "
                     f"{wall:.1f} s wall, peak memory of the process {peak:.0f} MiB "
                     f"({'within' if memory_ok else 'OVER'} the {MC_MEMORY_LIMIT_MIB:.0f} MiB "
                     "bound).")
    movie_lines, movie_ok = animation_lines(quick=args.quick)
    lines += movie_lines
    lines.append(f"Continuous-time peers control continuously; syntrack holds the control over "
                 f"each {DT_S * 1e3:g} ms step (as the paper's dt), hence the relative tolerance "
                 f"of {CONTINUOUS_RTOL:g} on the whole trajectory; the plain-Python loop is the "
                 f"same discrete loop ({SAME_LOOP_RTOL:g}).")
    lines += tune_lines(2 if args.quick else 3)  # bench/tune.py: one tune generation
    lines += distributed_lines()  # bench/campaign.py: --workers 2 against in-process
    text = "\n".join(lines)
    print(text)
    out = Path(__file__).resolve().parent / "results"
    out.mkdir(exist_ok=True)
    (out / "latest.md").write_text(text + "\n")
    if not (agree and process_ok and memory_ok and movie_ok):
        sys.exit(1)


if __name__ == "__main__":
    main()
