"""Shards keep every value as the in-process study writes it: runs.csv put together from
them is csv_lines of the rows byte for byte, also for diverged runs (NaN, None, a cause)."""

import math

import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.campaign import chunks, shards


@pytest.fixture
def variations():
    scenario, _ = sc.load("paper-eight")
    return [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", scenario)]


def _row(i: int, diverged: bool, mass_kg: float) -> list:
    n_metrics = len(mc.RESULT_COLUMNS) - 5
    metrics = [math.nan if diverged and j % 3 == 0 else 0.1 * i + j / 7 for j in range(n_metrics)]
    return [i, mc.run_seed(1, i), mass_kg, *metrics,
            None if diverged else 1.25, 2 if diverged else 0, diverged,
            3.5 if diverged else None, "non-finite state" if diverged else None]


def test_runs_csv_from_shards_is_the_rows_written_in_process(tmp_path, variations):
    plan = chunks.plan(6, 4)
    rows = [_row(i, i in (1, 4), 27.0 + i / 3) for i in range(6)]
    for c in reversed(plan):  # shards arrive in any order
        shards.write(tmp_path, c, shards.encode(rows[c.start:c.stop], variations))
    assert not list(tmp_path.glob("*" + shards.PARTIAL))
    assert shards.complete(tmp_path, plan, variations) == set(plan)
    out = tmp_path / "runs.csv"
    assert shards.write_csv(tmp_path, plan, variations, out) == 6
    assert out.read_text() == mc.csv_header(variations) + mc.csv_lines(rows)
    # the typed columns hold the same values as the shards' runs.csv lines
    import pyarrow.parquet as pq

    back = []
    for c in plan:
        table = pq.read_table(shards.shard_path(tmp_path, c))
        back += [list(r) for r in zip(*(col.to_pylist() for col in table.columns), strict=True)]
    assert mc.csv_lines(back) == mc.csv_lines(rows)


def test_a_value_of_another_type_is_refused_not_converted(variations):
    row = _row(0, False, 27.0)
    row[3] = 1  # an int where a float metric goes would come back as 1.0
    with pytest.raises(TypeError, match="is not a float"):
        shards.encode([row], variations)
    row = _row(0, False, 27.0)
    row[-4] = True  # a bool is not a count of unrecovered slips
    with pytest.raises(TypeError, match="unrecovered_slips"):
        shards.encode([row], variations)
