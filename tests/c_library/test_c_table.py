"""syntrack export-c's reference table (syntrack_reference.h) and the C lookup
syn_reference_table_at: the double build returns the simulator's reference table
(trajectories.reference_table) bit for bit at every sample, the float build its rounding to
float; past the end a loop wraps to its steady lap, an open path rests, any other reference
says SYN_TABLE_PAST_END; a table over --max-table-bytes is refused with exit 2."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

from syntrack.cli import main
from syntrack.deploy.reference_table import table_of
from syntrack.scenario import Setup, load
from syntrack.trajectories import REF_V, reference_table

C_DIR = Path(__file__).resolve().parents[2] / "c"
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
EXTRA_STEPS = 700  # steps looked up past the table's end

PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include "syntrack_reference.h"
int main(int argc, char **argv)
{
    unsigned long k, last = argc > 1 ? strtoul(argv[1], 0, 10) : 0ul;
    syn_reference_t r;
    if (syn_reference_table_at(0, 0u, &r) != SYN_BAD_POINTER
        || syn_reference_table_at(&syntrack_reference_table, 0u, 0) != SYN_BAD_POINTER) {
        return 3;
    }
    for (k = 0; k <= last; k++) {
        int status = (int)syn_reference_table_at(&syntrack_reference_table, k, &r);
        printf("%d %a %a %a %a %a %a %a\n", status == (int)SYN_TABLE_PAST_END ? 1 : status,
               (double)r.x_m, (double)r.y_m, (double)r.theta_rad, (double)r.v_m_s,
               (double)r.omega_rad_s, (double)r.dv_m_s2, (double)r.domega_rad_s2);
    }
    return 0;
}
"""

LOOP = """
name = "table-loop"
duration_s = 30.0
[robot]
max_wheel_torque_Nm = 10.0
[trajectory]
kind = "path"
waypoints_m = [[0, 1], [1, 0], [0, -1], [-1, 0]]
loop = true
corner_tolerance_m = 0.05
max_speed_m_s = 1.0
"""
OPEN = LOOP.replace('"table-loop"', '"table-open"').replace("loop = true", "loop = false")
STOP = LOOP.replace('"table-loop"', '"table-stop"').replace('corner_tolerance_m = 0.05',
                                                            'corners = "stop"')


def _looked_up(tmp_path: Path, scenario: str, extra: list[str]) -> tuple:
    """Export the scenario's table, look every step up in both builds: (the Setup, the
    ReferenceTable, {precision: (statuses, rows)})."""
    out = tmp_path / "fw"
    assert main(["export-c", scenario, *extra, "--out", str(out)]) == 0
    setup = Setup.of(*load(scenario))
    table = table_of(setup.reference, setup.scenario.dt_s, setup.n_steps)
    last = table.n_samples + EXTRA_STEPS
    (out / "main.c").write_text(PROGRAM)
    looked = {}
    for precision in ("double", "float"):
        exe = tmp_path / f"table-{precision}"
        subprocess.run(["cc", *FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                        f"-I{out}", str(out / "main.c"), str(C_DIR / "src" / "syn_table.c"),
                        "-o", str(exe)], check=True)
        lines = subprocess.run([str(exe), str(last)], capture_output=True, text=True,
                               check=True).stdout.split("\n")[:-1]
        words = [line.split() for line in lines]
        looked[precision] = (np.array([int(w[0]) for w in words]),
                             np.array([[float.fromhex(v) for v in w[1:]] for w in words]))
    return setup, table, looked


def _check_rows(setup, table, looked) -> np.ndarray:
    """The simulator's rows equal the lookup's within the table (double: its bits; float: its
    rounding); returns the rows the lookup gives at every step."""
    n = table.n_samples
    simulated = reference_table(setup.reference, setup.scenario.dt_s, n - 1)
    doubles, floats = looked["double"][1], looked["float"][1]
    assert np.array_equal(doubles[:n], simulated)  # bit for bit
    assert np.array_equal(floats[:n], simulated.astype(np.float32).astype(float))
    rows = [table.row_of(k) for k in range(len(doubles))]
    assert np.array_equal(doubles, simulated[rows])
    return doubles


def test_a_loop_path_table_is_the_simulators_and_wraps_to_its_steady_lap(tmp_path):
    scenario = tmp_path / "loop.toml"
    scenario.write_text(LOOP)
    setup, table, looked = _looked_up(tmp_path, str(scenario), [])
    assert table.end == "loop" and 0 < table.loop_start < table.n_samples
    doubles = _check_rows(setup, table, looked)
    assert not looked["double"][0].any() and not looked["float"][0].any()
    # past the end: the true reference, to the lap's rounding to whole periods (dt_s / 2)
    dt_s = setup.scenario.dt_s
    truth = reference_table(setup.reference, dt_s, len(doubles) - 1)
    seam = np.hypot(*(doubles[:, :2] - truth[:, :2]).T)
    assert seam[table.n_samples:].max() <= truth[:, REF_V].max() * dt_s / 2 + 1e-9


@pytest.mark.parametrize(("text", "extra", "end", "past_end_status"), [
    (OPEN, [], "rest", 0),
    (STOP.replace("loop = true", "loop = false"), [], "rest", 0),
    (LOOP.replace('kind = "path"', 'kind = "figure-eight"').split("waypoints_m")[0],
     ["--reference-table", "--max-table-bytes", "400000"], "stop", 1),
])
def test_open_and_other_tables_past_their_end(tmp_path, text, extra, end, past_end_status):
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(text)
    setup, table, looked = _looked_up(tmp_path, str(scenario), extra)
    assert table.end == end
    doubles = _check_rows(setup, table, looked)
    n = table.n_samples
    for statuses, _ in looked.values():
        assert not statuses[:n].any() and (statuses[n:] == past_end_status).all()
    if end == "rest":  # at rest at its end: the simulator's reference stays the last row
        later = reference_table(setup.reference, setup.scenario.dt_s, len(doubles) - 1)
        assert np.array_equal(doubles, later)


def test_a_table_over_the_limit_is_refused(tmp_path, capsys):
    scenario = tmp_path / "loop.toml"
    scenario.write_text(LOOP)
    out = tmp_path / "fw"
    assert main(["export-c", str(scenario), "--max-table-bytes", "1000",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "over --max-table-bytes 1000" in err and "bytes (" in err
    assert not out.exists()
    # a reference that is not a path: no table unless asked
    assert main(["export-c", "paper-eight", "--set", "robot.max_wheel_torque_Nm=10",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["syntrack_config.h"]
