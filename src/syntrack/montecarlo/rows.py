"""runs.csv's rows: its columns (`columns`), a batch's rows computed as columns together
(`batch_columns`, no object per run), and the compiled formatter that writes them
(`columns_text`, the one that writes rows, in this process and in a campaign's workers).
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.csv_text import TextColumn, table_csv_bytes
from syntrack.divergence import DIVERGENCE_CAUSES
from syntrack.metrics import METRIC_NAMES, WINDOWS, window_metric_table
from syntrack.montecarlo.sampling import Variation
from syntrack.results import BatchResult

RESULT_COLUMNS = (
    *(f"{w}.{k}" for w in WINDOWS for k in METRIC_NAMES),
    "max_recovery_time_s", "unrecovered_slips", "diverged", "diverged_at_s", "divergence_cause",
)
"""runs.csv columns after run, seed and the varied keys (those of BatchResult.metric_rows)."""


def columns(variations: list[Variation]) -> list[str]:
    """The header of runs.csv for these variations."""
    return ["run", "seed", *(v.key for v in variations), *RESULT_COLUMNS]


INT_COLUMNS = ("run", "seed", "unrecovered_slips")
_TEXT_COLUMNS = ("diverged", "divergence_cause")  # bools and texts (None: an empty field)
_CAUSE_TEXTS = tuple(DIVERGENCE_CAUSES.get(code) for code in range(max(DIVERGENCE_CAUSES) + 1))


def batch_columns(runs, seeds: list[int], values: list[list[float]],
                  batch: BatchResult) -> list:
    """The runs.csv columns of a batch (in the order of `columns(variations)`), each of shape
    (N,) and computed together: run, seed, unrecovered_slips int64; the sampled values, the
    metrics (NaN where a window has no value or it is not finite), max_recovery_time_s (NaN
    without slips or with one not recovered from) and diverged_at_s (NaN if it did not)
    float64; diverged bool; divergence_cause a TextColumn (None: it did not diverge)."""
    n = len(batch)
    metrics = window_metric_table(batch.acc).reshape(n, len(WINDOWS) * len(METRIC_NAMES))
    metrics[~np.isfinite(metrics)] = np.nan
    recovery = batch.recovery_s
    unrecovered = np.isnan(recovery).sum(axis=1)
    max_recovery = np.full(n, np.nan)
    recovered = (unrecovered == 0) & (recovery.shape[1] > 0)
    if recovered.any():
        max_recovery[recovered] = recovery[recovered].max(axis=1)
    diverged = batch.cause != 0
    sampled = np.array(values, dtype=float).reshape(n, len(values[0]) if n else 0)
    return [np.asarray(list(runs), dtype=np.int64), np.array(seeds, dtype=np.int64),
            *sampled.T, *metrics.T, max_recovery, unrecovered.astype(np.int64), diverged,
            np.where(diverged, batch.diverged_at_s, np.nan),
            TextColumn(batch.cause.astype(np.int64), _CAUSE_TEXTS)]


def _is_float_column(name: str) -> bool:
    return name not in INT_COLUMNS and name not in _TEXT_COLUMNS


def column_rows(names: list[str], table: list) -> list[list]:
    """Rows of the columns of `batch_columns` (names: their header), as Python values: ints,
    floats (None for NaN), bools, and None or a string for divergence_cause."""
    cells = []
    for name, column in zip(names, table, strict=True):
        if isinstance(column, TextColumn):
            cells.append([column.cells[c] for c in column.codes.tolist()])
        elif _is_float_column(name):
            cells.append([None if x != x else x for x in column.tolist()])
        else:
            cells.append(column.tolist())
    return [list(row) for row in zip(*cells, strict=True)]


def rows_columns(rows: list[list]) -> list:
    """The columns of rows of `column_rows` (the inverse): what `columns_text` writes."""
    n_values = (len(rows[0]) if rows else 2 + len(RESULT_COLUMNS)) - 2 - len(RESULT_COLUMNS)
    names = ["run", "seed", *([""] * n_values), *RESULT_COLUMNS]
    table = []
    for j, name in enumerate(names):
        cells = [row[j] for row in rows]
        if name == "divergence_cause":
            texts = tuple(dict.fromkeys(cells))
            code = {text: k for k, text in enumerate(texts)}
            table.append(TextColumn(np.array([code[c] for c in cells], dtype=np.int64), texts))
        elif name == "diverged":
            table.append(np.array(cells, dtype=bool))
        elif _is_float_column(name):
            table.append(np.array([math.nan if x is None else x for x in cells], dtype=float))
        else:
            table.append(np.array(cells, dtype=np.int64))
    return table


def columns_text(table: list) -> str:
    """runs.csv lines of columns of `batch_columns` (csv.writer's text of the rows' values:
    None and NaN empty, floats by repr, ints, True/False, the cause's text): the one
    function that writes rows, in this process and in a campaign's workers (`csv_lines`)."""
    table = [TextColumn(c.codes, tuple("" if t is None else t for t in c.cells))
             if isinstance(c, TextColumn) else c for c in table]
    return table_csv_bytes(table).decode()


def csv_lines(rows: list[list]) -> str:
    """runs.csv lines of rows of `chunk_values` (None empty, floats by repr)."""
    return columns_text(rows_columns(rows)) if rows else ""


def csv_header(variations: list[Variation]) -> str:
    """The header line of runs.csv."""
    return ",".join(columns(variations)) + "\n"
