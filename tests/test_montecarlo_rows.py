"""runs.csv rows computed as columns: the same text as csv.writer over the per-run objects
(RunMetrics, metric_rows) that they replace, and read back exactly without pandas."""

import csv
import io
import math
import subprocess
import sys

import numpy as np
import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.csv_text import TextColumn, csv_field, table_csv_bytes
from syntrack.metrics import ACC_COUNT, METRIC_NAMES, N_ACC, window_metric_table, window_metrics
from syntrack.montecarlo import rows as mc_rows
from syntrack.montecarlo import study as mc_study
from syntrack.montecarlo import summary as mc_summary

SHORT = ["duration_s=24", "metrics.steady_from_s=10"]


def writer_text(rows: list[list]) -> str:
    """The text csv.writer gives, None and NaN as empty fields (the rows' old writer)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    for row in rows:
        writer.writerow(["" if x is None or (isinstance(x, float) and math.isnan(x)) else x
                         for x in row])
    return buffer.getvalue()


def test_window_metric_table_is_window_metrics_of_each_window():
    rng = np.random.default_rng(3)
    acc = rng.uniform(0, 5, (7, 2, N_ACC))
    acc[..., ACC_COUNT] = rng.integers(0, 4, (7, 2))  # some empty windows
    acc[2, 1, ACC_COUNT] = 0
    table = window_metric_table(acc)
    assert table.shape == (7, 2, len(METRIC_NAMES))
    for i in range(7):
        for w in range(2):
            one = window_metrics(acc[i, w])
            assert list(one) == list(METRIC_NAMES)
            got = dict(zip(METRIC_NAMES, table[i, w].tolist(), strict=True))
            assert np.array_equal(list(got.values()), list(one.values()), equal_nan=True)
            if acc[i, w, ACC_COUNT] == 0:
                assert all(math.isnan(x) for x in one.values())
            else:  # the RMSE from its sum of squares, the rest as accumulated
                assert one["rmse_position_m"] == math.sqrt(acc[i, w, 1] / acc[i, w, 0])
    assert math.isnan(table[2, 1, 0])


def test_table_csv_bytes_is_csv_writer_text():
    rng = np.random.default_rng(5)
    n = 400
    bits = rng.integers(0, 2**64, n, dtype=np.uint64, endpoint=False)
    floats = bits.view(np.float64).copy()
    floats[:12] = [np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, 1e16, 1e-5, 0.1, 1e22, -1.5,
                   2.0**53]
    ints = rng.integers(-2**63, 2**63, n, dtype=np.int64, endpoint=False)
    ints[:3] = [0, -2**63, 2**63 - 1]
    flags = rng.random(n) < 0.5
    cells = (None, "plain", 'a, "quoted" one', "two\nlines", "")
    codes = rng.integers(0, len(cells), n)
    text = TextColumn(codes, tuple("" if c is None else c for c in cells))
    got = table_csv_bytes([ints, floats, flags, text, np.arange(n, dtype=np.uint32)]).decode()
    rows = [[int(ints[i]), float(floats[i]), bool(flags[i]), cells[codes[i]], i]
            for i in range(n)]
    assert got == writer_text(rows)
    assert csv_field('x"y') == '"x""y"'
    # a line of one empty field is quoted, as csv.writer writes it
    assert table_csv_bytes([np.array([np.nan, 2.0])]).decode() == writer_text([[None], [2.0]])
    with pytest.raises(ValueError, match="one length"):
        table_csv_bytes([np.zeros(2), np.zeros(3, dtype=np.int64)])


def test_chunk_rows_are_those_of_the_per_run_metrics():
    """Diverged runs (T_v_s below dt/2) and unrecovered slips (low k_x) included: the columns'
    text is csv.writer's over metric_rows (RunMetrics), and chunk_values/csv_lines (the
    campaign's workers) give the same rows and text."""
    s, label = sc.load("paper-eight", SHORT)
    setup = sc.Setup.of(s, label)
    v = [mc.parse_variation("controller.T_v_s=uniform:0.0001,0.01", s),
         mc.parse_variation("controller.k_x=uniform:0.2,3", s)]
    runs = range(3, 43)
    seeds, values, batch = mc_study.simulate_runs(setup, v, 11, runs, record=False)
    rows = [[i, seed, *vals, *(row[c] for c in mc.RESULT_COLUMNS)]
            for i, seed, vals, row in zip(runs, seeds, values, batch.metric_rows(),
                                          strict=True)]
    expected = writer_text(rows)
    assert ",True," in expected  # diverged runs, with their time and cause
    assert any(r[-4] > 0 and not r[-3] for r in rows)  # unrecovered slips of a run that lived
    table = mc_rows.batch_columns(runs, seeds, values, batch)
    assert mc_rows.columns_text(table) == expected
    assert mc_rows.column_rows(mc.columns(v), table) == rows
    values = mc.chunk_values(setup, v, 11, 3, 43)
    assert values == rows
    assert mc.csv_lines(values) == expected
    assert mc.csv_lines([]) == ""


def test_rows_read_back_exactly_without_pandas(tmp_path):
    rng = np.random.default_rng(8)
    n = 50
    header = ["run", "seed", "x", "unrecovered_slips", "diverged", "divergence_cause"]
    x = rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64)
    x[~np.isfinite(x)] = np.nan
    x[:2] = [np.nan, -0.0]
    seeds = rng.integers(0, 2**63, n, dtype=np.int64)
    seeds[0] = 2**63 - 1
    diverged = rng.random(n) < 0.3
    cause = TextColumn(diverged.astype(np.int64), ("", "a cause, quoted"))
    path = tmp_path / "runs.csv"
    path.write_bytes((",".join(header) + "\n").encode() + table_csv_bytes(
        [np.arange(n), seeds, x, np.arange(n) % 3, diverged, cause]) + b"7,7,1.5,0,Tr")
    chunks = list(mc_summary._column_chunks(path, header[:5], n))
    assert len(chunks) == 1
    got = chunks[0]
    assert got["x"].dtype == np.float64 and got["seed"].dtype == np.int64
    assert np.array_equal(got["x"].view(np.uint64)[1:], x.view(np.uint64)[1:])
    assert math.isnan(got["x"][0])
    assert np.array_equal(got["seed"], seeds) and np.array_equal(got["diverged"], diverged)
    assert np.array_equal(got["unrecovered_slips"], np.arange(n) % 3)


def test_a_summary_does_not_import_pandas(tmp_path):
    s, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1"])
    path = tmp_path / "runs.csv"
    mc.run_study(sc.Setup.of(s, label), 5, 1, [], path)
    code = ("import sys; from syntrack import montecarlo as mc; "
            f"mc.summarize({str(path)!r}, [], 5); print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
