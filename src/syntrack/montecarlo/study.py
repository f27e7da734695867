"""Running a Monte Carlo study: N runs of a scenario with sampled parameters, streamed to
runs.csv, and the few runs kept recorded (--record-sample K, samples.csv).

Rows are simulated chunk by chunk in the compiled loop on all cores, metrics only, and each
chunk is appended to runs.csv in one write (a file only ever holds whole chunks, also when
interrupted); memory does not grow with N.
"""

from __future__ import annotations

import dataclasses
import io
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from syntrack.errors import UserError
from syntrack.memory_budget import available_memory_bytes
from syntrack.montecarlo.packing import named_components, pack_runs
from syntrack.montecarlo.rows import batch_columns, column_rows, columns, columns_text, csv_header
from syntrack.montecarlo.sampling import Variation, run_seeds, sampled_rows
from syntrack.scenario import Setup

FIRST_CHUNK_RUNS = 32  # short, so that the first progress comes early
MIN_CHUNK_RUNS, MAX_CHUNK_RUNS = 64, 4096
CHUNK_TARGET_S = 4.0  # later chunks are sized to take about this long


# what the summary's exact percentiles and the distribution figure hold at once, per run: a
# metric column and the recovery times with their censoring flags, or the figure's six columns
SUMMARY_BYTES_PER_RUN = 48


def check_runs(n_runs, variations: list[Variation]) -> None:
    """Refuse a study whose --runs or --vary cannot be run (before any work)."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise UserError(f"--runs: expected an integer >= 1, got {n_runs!r}")
    need, have = SUMMARY_BYTES_PER_RUN * n_runs, available_memory_bytes()
    if need > 0.8 * have:  # refused before the study, not an out-of-memory after it
        raise UserError(f"--runs {n_runs}: the summary's exact statistics need "
                        f"{need / 2**30:.1f} GiB, more than the {have / 2**30:.1f} GiB of memory "
                        f"available; use fewer runs")
    keys = [v.key for v in variations]
    for key in keys:
        if keys.count(key) > 1:
            raise UserError(f"--vary {key}: given more than once")


def chunk_columns(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                  stop: int) -> list:
    """The runs.csv columns (`batch_columns`) of runs start..stop-1, simulated together."""
    seeds, values, batch = simulate_runs(setup, variations, master_seed, range(start, stop),
                                         record=False)
    return batch_columns(range(start, stop), seeds, values, batch)


def chunk_values(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                 stop: int) -> list[list]:
    """The rows of runs start..stop-1 (simulated together), one list per run in the order of
    `columns(variations)`: Python ints, floats (None where there is no value), bools and None
    or a string for divergence_cause."""
    return column_rows(columns(variations),
                       chunk_columns(setup, variations, master_seed, start, stop))


def _chunk_text(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                stop: int) -> str:
    """The runs.csv lines of runs start..stop-1 (simulated together), without header."""
    return columns_text(chunk_columns(setup, variations, master_seed, start, stop))


def simulate_runs(setup: Setup, variations: list[Variation], master_seed: int, runs,
                  record: bool):
    """(seeds, sampled values, BatchResult) of the given run indices, simulated together."""
    runs = list(runs)
    seeds = run_seeds(master_seed, runs)
    values = sampled_rows(seeds, variations)
    packed = pack_runs(setup, variations, values)
    # a sample that breaks a rule: the per-run path below raises, naming the first such run
    if packed is not None and packed[1] is None:
        return seeds, values, setup.simulate_batch(record=record, seed=seeds, **packed[0])
    parts = [named_components(setup, variations, i, seed, vals)
             for i, seed, vals in zip(runs, seeds, values, strict=True)]
    controllers, plants, noises, initials = (list(c) for c in zip(*parts, strict=True))
    batch = setup.simulate_batch(
        record=record, seed=seeds, initial_state=np.array(initials),
        controller=controllers, plant=plants, torque_noise=noises,
    )
    return seeds, values, batch


def _append_whole(file: io.RawIOBase, data: bytes) -> None:
    """Append data to an unbuffered file; if anything interrupts, cut the file back, so it
    never holds part of it."""
    committed = file.tell()
    try:
        view = memoryview(data)
        while view:
            view = view[file.write(view):]
    except BaseException:
        file.truncate(committed)
        file.seek(committed)
        raise


def _next_chunk(runs: int, elapsed_s: float) -> int:
    """Runs of the next chunk: about CHUNK_TARGET_S at the last chunk's rate."""
    if elapsed_s <= 0.0:
        return MAX_CHUNK_RUNS
    return int(min(MAX_CHUNK_RUNS, max(MIN_CHUNK_RUNS, runs * CHUNK_TARGET_S / elapsed_s)))


def run_study(setup: Setup, n_runs: int, master_seed: int, variations: list[Variation],
              rows_path: Path, progress: Callable[[int], None] | None = None, *,
              first_chunk_runs: int = FIRST_CHUNK_RUNS, chunk_runs: int | None = None) -> None:
    """Simulate n_runs of the scenario, metrics only, streaming runs.csv rows to rows_path.

    The file (created or replaced) gets its header, then each chunk's rows in run order in
    one write. The first chunk has `first_chunk_runs` runs; later ones `chunk_runs`, or by
    default a size that takes about CHUNK_TARGET_S (MIN_CHUNK_RUNS to MAX_CHUNK_RUNS).
    Chunking never changes a row. `progress(n)` is called after each chunk is written. If
    anything raises, the file holds exactly the completed chunks and the exception goes on.
    """
    check_runs(n_runs, variations)
    header = csv_header(variations)
    with open(rows_path, "wb", buffering=0) as file:
        _append_whole(file, header.encode())
        start, size = 0, max(1, first_chunk_runs)
        while start < n_runs:
            stop = min(n_runs, start + size)
            started = time.perf_counter()
            text = _chunk_text(setup, variations, master_seed, start, stop)
            _append_whole(file, text.encode())
            elapsed = time.perf_counter() - started
            if progress is not None:
                progress(stop - start)
            size = chunk_runs if chunk_runs is not None else _next_chunk(stop - start, elapsed)
            start = stop


def simulate_probe(setup: Setup, variations: list[Variation], master_seed: int, robots: int,
                   steps: int) -> None:
    """The first `steps` steps of run 0, as `robots` robots in one batch, metrics only,
    thrown away: what probe.measure times. Run 0 is the one check_first_run accepted, so the
    probe refuses nothing the study would not refuse as it does."""
    s = setup.scenario
    short = dataclasses.replace(setup, n_steps=steps, scenario=s.model_copy(update={
        "duration_s": steps * s.dt_s,
        "metrics": s.metrics.model_copy(update={"steady_from_s": 0.0})}))
    simulate_runs(short, variations, master_seed, [0] * robots, record=False)


# --- sampled trajectories (--record-sample K) -----------------------------------------------

SAMPLE_PERIOD_S = 0.05  # samples.csv keeps a row per run every this many seconds (20 Hz)
RECORD_CHUNK_RUNS = 16  # recorded runs simulated together (each holds its whole time series)
SAMPLE_COLUMNS = ("run", "seed", "t_s", "x_m", "y_m", "theta_rad", "x_ref_m", "y_ref_m",
                  "position_error_m")


def sampled_runs(n_runs: int, k: int) -> list[int]:
    """The runs that --record-sample K keeps: K evenly spaced run indices, floor(j N / K) for
    j = 0 .. K-1 (run 0 first), so that they do not depend on the results."""
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= n_runs:
        raise UserError(f"--record-sample: expected an integer from 1 to --runs ({n_runs}), "
                        f"got {k!r}")
    return [j * n_runs // k for j in range(k)]


def record_samples(setup: Setup, variations: list[Variation], master_seed: int,
                   runs: list[int], path: Path) -> None:
    """Simulate the given runs again, recorded (the same runs as their rows of runs.csv: a
    run does not depend on its batch), and write their trajectories to `path` (samples.csv):
    SAMPLE_COLUMNS, one row per run every round(SAMPLE_PERIOD_S / dt) steps, up to where a
    diverged run stopped. Memory: RECORD_CHUNK_RUNS time series at a time."""
    import pandas as pd

    stride = max(1, round(SAMPLE_PERIOD_S / setup.scenario.dt_s))
    header = True
    with open(path, "w", newline="") as file:
        for start in range(0, len(runs), RECORD_CHUNK_RUNS):
            chunk = runs[start:start + RECORD_CHUNK_RUNS]
            seeds, _, batch = simulate_runs(setup, variations, master_seed, chunk, record=True)
            frames = []
            for j, (i, seed) in enumerate(zip(chunk, seeds, strict=True)):
                run = batch.run(j)
                rows = slice(None, None, stride)
                columns = {name: run[name][rows] for name in SAMPLE_COLUMNS[2:]}
                n = len(columns["t_s"])
                frames.append(pd.DataFrame({"run": np.full(n, i), "seed": np.full(n, seed),
                                            **columns}))
            pd.concat(frames).to_csv(file, index=False, header=header)
            header = False
