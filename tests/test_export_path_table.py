"""The sampled reference table of `export-c` without a C compiler (deploy/reference_table.py):
its rows are the simulator's reference table, a loop's steady lap is whole control periods
long, an open path ends at rest, and a table over --max-table-bytes is refused in one line
(exit 2) naming its size and the limit. The C lookup: tests/c_library/test_c_table.py."""

import math
from pathlib import Path

import numpy as np
import pytest

from syntrack.cli import main
from syntrack.deploy.reference_table import MAX_TABLE_BYTES, table_header, table_of
from syntrack.paths.reference import PathReference
from syntrack.robot import RobotParams
from syntrack.trajectories import reference_table

SQUARE = ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))
DT_S = 0.005
EXAMPLE = str(Path(__file__).resolve().parents[1] / "examples" / "path-square.toml")


def _path(loop: bool) -> PathReference:
    return PathReference(waypoints_m=SQUARE, loop=loop, corner_tolerance_m=0.05,
                         max_speed_m_s=1.0, robot=RobotParams(max_wheel_torque_Nm=10.0))


def test_a_loop_table_holds_the_first_and_one_steady_lap():
    reference = _path(True)
    table = table_of(reference, DT_S, 10)
    law = reference.plan.law
    assert table.end == "loop"
    assert table.loop_start == math.ceil(law.time_scale * (law.period_start_s + law.window_s)
                                         / DT_S)
    assert abs((table.n_samples - table.loop_start) * DT_S - law.lap_s) <= DT_S / 2
    assert np.array_equal(table.samples, reference_table(reference, DT_S, table.n_samples - 1))
    assert table.row_of(table.n_samples) == table.loop_start
    assert table.size_bytes("double") == 2 * table.size_bytes("float") == table.n_samples * 56
    text = table_header(table, "test", "0")
    assert text.count("{SYN_LITERAL(") == table.n_samples
    assert f"SYN_TABLE_END_LOOP, {table.loop_start}ul" in text


def test_an_open_table_ends_at_rest_and_another_reference_covers_the_run():
    reference = _path(False)
    table = table_of(reference, DT_S, 10)
    assert table.end == "rest" and table.n_samples * DT_S >= reference.plan.law.end_s
    later = reference_table(reference, DT_S, table.n_samples + 100)
    assert (later[table.n_samples:] == table.samples[-1]).all()
    from syntrack.trajectories import FigureEight

    eight = table_of(FigureEight(), DT_S, 400)
    assert (eight.end, eight.n_samples) == ("stop", 401)


def test_a_table_over_the_limit_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "fw"
    assert main(["export-c", EXAMPLE, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert "663096 bytes (11841 samples" in err and f"--max-table-bytes {MAX_TABLE_BYTES}" in err
    assert "control rate" in err and not out.exists()
    assert main(["export-c", EXAMPLE, "--no-reference-table",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["syntrack_config.h"]


@pytest.mark.parametrize("limit", ["-1", "x"])
def test_a_bad_limit_is_a_usage_error(tmp_path, capsys, limit):
    assert main(["export-c", "paper-eight", "--max-table-bytes", limit,
                 "--out", str(tmp_path / "fw")]) == 2
    assert "--max-table-bytes" in capsys.readouterr().err
