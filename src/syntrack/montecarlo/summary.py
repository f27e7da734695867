"""A Monte Carlo study's summary, computed from the rows written to runs.csv (complete or
not), read back in chunks without pandas; and runs.csv read back as a DataFrame (`read_rows`).

Censored recovery times: unrecovered slips are censored values (syntrack.censoring): counted
(`not_recovered`), ranked above every recovered run, and a statistic that depends on them
reads "not recovered". Runs without slips have no recovery time and are left out; diverged
runs are left out of every statistic.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from syntrack.censoring import censored_stats
from syntrack.censoring import stats as _stats
from syntrack.metrics import METRIC_NAMES, WINDOWS
from syntrack.montecarlo.rows import INT_COLUMNS
from syntrack.montecarlo.sampling import Variation

READ_CHUNK_ROWS = 100_000
SUMMARY_BUDGET_BYTES = 128 * 2**20  # metric columns held at once while summarizing
MAX_LISTED_SEEDS = 1000


def _complete_rows(rows_path: Path) -> int:
    """Rows of the file that end with a newline (a torn last line is left out)."""
    lines = 0
    with open(rows_path, "rb") as f:
        while block := f.read(1 << 24):
            lines += block.count(b"\n")
    return max(0, lines - 1)


def _chunks(rows_path: Path, columns: list[str] | None, n_rows: int):
    import pandas as pd

    if n_rows == 0:
        yield pd.read_csv(rows_path, usecols=columns, nrows=0)
        return
    # every float read back as written (pandas 3 parses exactly by default, and deprecates
    # the option; pandas 2's default parser can miss the last bit)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    yield from pd.read_csv(rows_path, usecols=columns, nrows=n_rows, chunksize=READ_CHUNK_ROWS,
                           **exact)


def _column_chunks(rows_path: Path, names: list[str], n_rows: int):
    """The named columns of the first n_rows rows of runs.csv, READ_CHUNK_ROWS rows at a
    time, without pandas (its import is most of a summary's time): dicts of arrays, run,
    seed and unrecovered_slips int64, diverged bool, every other float64 (NaN where empty,
    read back exactly: numpy parses with Python's correctly rounded float)."""
    with open(rows_path, newline="") as file:
        header = file.readline().rstrip("\n").split(",")
        where = [header.index(name) for name in names]
        last = len(header) - 1  # divergence_cause, the only field that may be quoted, is last
        left = n_rows
        while left > 0:
            lines = list(itertools.islice(file, min(left, READ_CHUNK_ROWS)))
            if not lines:  # fewer rows than counted: the file changed under us
                break
            left -= len(lines)
            fields = [line.rstrip("\n").split(",", last) for line in lines]
            chunk = {}
            for name, j in zip(names, where, strict=True):
                cells = [f[j] for f in fields]
                if name == "diverged":
                    chunk[name] = np.array(cells) == "True"
                elif name in INT_COLUMNS:
                    chunk[name] = np.array(cells, dtype=np.int64)
                else:
                    chunk[name] = np.array([c or "nan" for c in cells], dtype=float)
            yield chunk


def read_rows(rows_path: Path, columns: list[str] | None = None):
    """runs.csv (its complete rows) as a pandas DataFrame, floats exactly as written."""
    import pandas as pd

    return pd.concat(list(_chunks(Path(rows_path), columns, _complete_rows(rows_path))),
                     ignore_index=True)


def _worst_in(chunk, best_rmse: float | None) -> int | None:
    """Index in chunk of its first diverged run, else of its largest steady position RMSE if
    that beats best_rmse (None: anything does); None otherwise."""
    diverged = chunk["diverged"]
    if diverged.any():
        return int(np.argmax(diverged))
    rmse = np.nan_to_num(chunk["steady.rmse_position_m"], nan=-math.inf)
    k = int(np.argmax(rmse))
    return k if best_rmse is None or rmse[k] > best_rmse else None


def summarize(rows_path: Path, variations: list[Variation], n_planned: int) -> dict:
    """The study's summary from the rows written to rows_path (complete or not).

    mean, std, p5, p50, p95, max of each metric over the runs that did not diverge
    (`max_recovery_time_s` with censoring, see the module docstring); diverged runs counted,
    the first MAX_LISTED_SEEDS of their seeds listed; the worst run (the first diverged, else
    the largest steady position RMSE) with its seed and sampled values. Memory: the file is
    read in chunks; at most SUMMARY_BUDGET_BYTES of metric values (or one column) are held.
    """
    rows_path = Path(rows_path)
    keys = [v.key for v in variations]
    n_rows = _complete_rows(rows_path)
    first = ["run", "seed", *keys, "diverged", "unrecovered_slips", "max_recovery_time_s",
             "steady.rmse_position_m"]
    # the metrics a pass holds (of at most n_rows runs); the first pass also reads `first`
    names = [f"{w}.{k}" for w in WINDOWS for k in METRIC_NAMES]
    per_pass = max(1, SUMMARY_BUDGET_BYTES // (8 * max(1, n_rows)))
    groups = [names[g:g + per_pass] for g in range(0, len(names), per_pass)]
    values: dict[str, list[np.ndarray]] = {name: [] for name in groups[0]}
    ok_parts, recovery_parts, censored_parts = [], [], []
    n_runs = n_diverged = n_unrecovered = 0
    seeds: list[int] = []
    worst, worst_rmse, worst_diverged = None, -math.inf, False
    for chunk in _column_chunks(rows_path, list(dict.fromkeys([*first, *groups[0]])), n_rows):
        n_runs += len(chunk["run"])
        diverged = chunk["diverged"]
        ok = ~diverged
        ok_parts.append(ok)
        for name in groups[0]:
            values[name].append(chunk[name][ok])
        n_diverged += int(diverged.sum())
        seeds += [int(s) for s in chunk["seed"][diverged][:MAX_LISTED_SEEDS - len(seeds)]]
        unrecovered = chunk["unrecovered_slips"][ok] > 0
        n_unrecovered += int(unrecovered.sum())
        times = chunk["max_recovery_time_s"][ok]
        has_slips = unrecovered | ~np.isnan(times)
        recovery_parts.append(times[has_slips])
        censored_parts.append(unrecovered[has_slips])
        if not worst_diverged:
            k = _worst_in(chunk, worst_rmse if worst is not None else None)
            if k is not None:
                worst_diverged = bool(diverged[k])
                worst_rmse = float(chunk["steady.rmse_position_m"][k])
                worst = {"run": int(chunk["run"][k]), "seed": int(chunk["seed"][k]),
                         "values": {key: float(chunk[key][k]) for key in keys}}
    ok = np.concatenate(ok_parts) if ok_parts else np.zeros(0, dtype=bool)
    stats = {}
    for g, group in enumerate(groups):
        if g > 0:
            values = {name: [] for name in group}
            offset = 0
            for chunk in _column_chunks(rows_path, group, n_rows):
                mask = ok[offset:offset + len(chunk[group[0]])]
                offset += len(mask)
                for name in group:
                    values[name].append(chunk[name][mask])
        for name in group:
            stats[name] = _stats(np.concatenate(values[name]) if values[name] else np.zeros(0))
            del values[name]
    stats["max_recovery_time_s"] = censored_stats(
        np.concatenate(recovery_parts) if recovery_parts else np.zeros(0),
        np.concatenate(censored_parts) if censored_parts else np.zeros(0, dtype=bool))
    return {
        "runs": n_runs,
        "runs_planned": n_planned,
        "complete": n_runs == n_planned,
        "varied": [v.text for v in variations],
        "metrics": stats,
        "diverged": {"count": n_diverged, "seeds": seeds},
        "unrecovered_slip_runs": n_unrecovered,
        "worst_run": worst,
    }
