"""Benchmark of `syntrack tune`: one generation of 16 candidates x 32 runs of 100 s.

    .venv/bin/python bench/tune.py      # also a section of bench/run.py

paper-eight at 10 N m per wheel, robot.mass_kg varied +-20 %, the five gains of the cascade:
one generation is pycma's ask, the draw of the common runs, ONE simulate_batch call of
512 robots, the scoring and pycma's tell. Side by side: the same 512 runs as a plain
simulate_batch call (one controller, no tuner). The tuner's Python share is the generation's
wall time outside the compiled loop (scalar_loop.simulate_packed, timed by a wrapper) over the
whole. Best of several repeats.
"""

from __future__ import annotations

import sys
import time

CANDIDATES, RUNS = 16, 32
SETS = ["robot.max_wheel_torque_Nm=10"]
VARY = "robot.mass_kg=uniform:-20%,+20%"


def tune_lines(repeats: int = 3) -> list[str]:
    import syntrack.scalar_loop as simulate_module
    from syntrack import scenario as sc
    from syntrack.tuning import pipeline
    from syntrack.tuning.generation import draw_runs
    from syntrack.tuning.search import _cma, evaluate

    scenario, label = sc.load("paper-eight", SETS)
    p = pipeline.prepare(scenario, label, pipeline.TuneRequest(varies=(VARY,),
                                                               candidates=CANDIDATES,
                                                               runs_per_candidate=RUNS))
    kernel_s = [0.0]
    real = simulate_module.simulate_packed

    def timed(*args):
        t = time.perf_counter()
        real(*args)
        kernel_s[0] += time.perf_counter() - t

    simulate_module.simulate_packed = timed
    try:
        es = _cma(p.space, scenario.seed, CANDIDATES, 100)
        evaluate(p.setup, p.variations, p.objective, scenario.seed, 0, 2, [
            p.space.start_values()])  # compile or load the cache
        best_wall, best_kernel = float("inf"), 0.0
        for g in range(repeats):
            kernel_s[0] = 0.0
            t = time.perf_counter()
            xs = es.ask()
            done = evaluate(p.setup, p.variations, p.objective, scenario.seed, g, RUNS,
                            [p.space.values(x) for x in xs])
            es.tell(xs, [float(e.rank) for e in done])
            wall = time.perf_counter() - t
            if wall < best_wall:
                best_wall, best_kernel = wall, kernel_s[0]
        runs = draw_runs(p.setup, p.variations, scenario.seed, 0, RUNS)
        seeds = runs.seeds * CANDIDATES
        plain = float("inf")
        for _ in range(repeats):
            t = time.perf_counter()
            p.setup.simulate_batch(record=False, seed=seeds)
            plain = min(plain, time.perf_counter() - t)
    finally:
        simulate_module.simulate_packed = real
    n = CANDIDATES * RUNS
    steps = n * round(scenario.duration_s / scenario.dt_s)
    share = 1.0 - best_kernel / best_wall
    return [
        "",
        f"`syntrack tune`, one generation: {CANDIDATES} candidates x {RUNS} runs of "
        f"{scenario.duration_s:g} s (paper-eight, 10 N m, {VARY}, 5 gains), best of "
        f"{repeats}:",
        "",
        "| what | wall time | robot-steps/s |",
        "|---|---:|---:|",
        f"| one tune generation (ask, draw, one batched call, score, tell) | {best_wall:.2f} s "
        f"| {steps / best_wall:,.0f} |",
        f"| the same {n} runs, one plain simulate_batch call | {plain:.2f} s "
        f"| {steps / plain:,.0f} |",
        "",
        f"The tuner's Python share of the generation (outside the compiled loop): "
        f"{100 * share:.1f} % ({best_wall - best_kernel:.3f} s of {best_wall:.2f} s).",
    ]


if __name__ == "__main__":
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    print("\n".join(tune_lines(repeats)))
