"""syntrack_config.h records what the scenario ran the controller on: its [trajectory] and
[initial] tables, as TOML in the header's comment (the firmware has its own reference and
start; syn_step reads neither)."""

import tomllib

from syntrack.cli import main
from syntrack.deploy.header import made_with_lines
from syntrack.scenario import load

EXPRESSION = ('trajectory={kind="expression", x="3*cos(w*t) + 2*sin(0.1*t) + t*t/50", '
              'y="sin(w*t)", constants={w=0.3}}')


def _tables(lines: list[str]) -> dict:
    """The TOML the comment lines hold (a wrapped line continues the one before)."""
    text = "".join(("\n" if not line.startswith(" *      ") else " ") + line[5:].strip()
                   for line in lines)
    return tomllib.loads(text)


def test_header_records_the_trajectory_and_the_initial_state(tmp_path):
    sets = ["robot.max_wheel_torque_Nm=10", "initial.y_m=-1.5", "initial.theta_rad=0.25"]
    assert main(["export-c", "paper-square", *[a for s in sets for a in ("--set", s)],
                 "--out", str(tmp_path)]) == 0
    header = (tmp_path / "syntrack_config.h").read_text().splitlines()
    start = header.index(" * Simulated with (the scenario's reference and start; syn_step "
                         "reads neither):")
    recorded = _tables(header[start + 1:header.index(" */")])
    assert recorded == {
        "trajectory": {"kind": "square", "amplitude_m": 10.0, "frequency_rad_s": 0.2},
        "initial": {"x_m": 0.0, "y_m": -1.5, "theta_rad": 0.25, "v_m_s": 0.0,
                    "omega_rad_s": 0.0}}


def test_a_long_expression_wraps_and_reads_back():
    scenario, _ = load("paper-eight", [EXPRESSION])
    lines = made_with_lines(scenario)
    assert len(lines) == 3 and all(len(line) <= 92 for line in lines)
    assert _tables(lines)["trajectory"] == scenario.trajectory.model_dump()
