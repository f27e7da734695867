"""The C library refuses what the simulator refuses, at the edges of the plausible ranges it
declares (c_ranges.py generates them into syntrack_kinds.h): each robot parameter of
syn_model_from_robot against RobotParams, and dt_s, the shaping bounds and the torque limit of
syn_init against their Python rules, at each bound, just inside and just outside."""

import math
import subprocess
from pathlib import Path

import pytest

from syntrack.constraints import RULE, ruled_fields
from syntrack.controllers.shaping import Shaping
from syntrack.deploy.c_ranges import ranges, robot_ranges
from syntrack.errors import UserError
from syntrack.robot import FRICTION_FIELDS, RobotParams
from syntrack.run_options import DT_S

C_DIR = Path(__file__).resolve().parents[2] / "c"
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
PAPER = RobotParams()

PROGRAM = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "syntrack.h"
/* argv: "robot" and nine parameters, or a config member ("dt_s", "shaping.bandwidth_rad_s",
   "max_wheel_torque_Nm") and its value; prints the status's name */
int main(int argc, char **argv)
{
    syn_config_t c;
    syn_controller_t ctl;
    syn_model_t m;
    double v = argc > 2 ? strtod(argv[2], 0) : 0.0;
    if (strcmp(argv[1], "robot") == 0 && argc == 11) {
        printf("%s\n", syn_status_name(syn_model_from_robot(
            &m, strtod(argv[2], 0), strtod(argv[3], 0), strtod(argv[4], 0), strtod(argv[5], 0),
            strtod(argv[6], 0), strtod(argv[7], 0), strtod(argv[8], 0), strtod(argv[9], 0),
            strtod(argv[10], 0))));
        return 0;
    }
    syn_config_default(&c);
    if (strcmp(argv[1], "dt_s") == 0) c.dt_s = v;
    else if (strcmp(argv[1], "max_wheel_torque_Nm") == 0) c.max_wheel_torque_Nm = v;
    else if (strcmp(argv[1], "shaping.bandwidth_rad_s") == 0) c.shaping.bandwidth_rad_s = v;
    else if (strcmp(argv[1], "shaping.max_lateral_accel_m_s2") == 0)
        c.shaping.max_lateral_accel_m_s2 = v;
    else if (strcmp(argv[1], "model.viscous_Nm_s_rad") == 0) c.model.viscous_Nm_s_rad = v;
    else if (strcmp(argv[1], "model.coulomb_Nm") == 0) c.model.coulomb_Nm = v;
    else return 2;
    printf("%s\n", syn_status_name(syn_init(&ctl, &c)));
    return 0;
}
"""


@pytest.fixture(scope="module")
def exe(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ranges")
    (folder / "ranges.c").write_text(PROGRAM)
    out = folder / "ranges"
    subprocess.run(["cc", *FLAGS, f"-I{C_DIR / 'include'}", str(folder / "ranges.c"),
                    *map(str, sorted((C_DIR / "src").glob("*.c"))), "-lm", "-o", str(out)],
                   check=True)
    return out


def _c(exe, *args) -> str:
    argv = [str(exe), *(a if isinstance(a, str) else repr(float(a)) for a in args)]
    return subprocess.run(argv, capture_output=True, text=True, check=True).stdout.strip()


def _edges(low: float, high: float) -> list[float]:
    """Each bound, a hair inside and outside, and far outside."""
    out = [high, high * (1 - 1e-9), high * (1 + 1e-6), high * 10, 1e30]
    if low > 0:
        out += [low, low * (1 + 1e-6), low * (1 - 1e-6), low / 10]
    return out


def _robot_refusal(params: dict) -> str:
    """The key RobotParams' refusal names ("robot.mass_kg"), or "ok"."""
    try:
        RobotParams(**params)
    except UserError as e:
        return str(e).split(":")[0]
    return "ok"


@pytest.mark.parametrize("rule", robot_ranges(), ids=lambda r: r.path)
def test_syn_model_from_robot_refuses_what_robot_params_refuses(exe, rule):
    names = [f.name for f in ruled_fields(RobotParams) if f.name not in FRICTION_FIELDS]
    assert rule.name in names
    values = _edges(rule.low, rule.high)
    assert any(_robot_refusal({rule.name: v}) == rule.path
               for v in values)  # the edges reach the rule
    for value in values:
        params = {**PAPER.to_dict(), rule.name: value}
        python = _robot_refusal(params)
        assert _c(exe, "robot", *(params[n] for n in names)) == python, (rule.path, value)


CONFIG_RULES = {"dt_s": DT_S, "max_wheel_torque_Nm": RobotParams.__dataclass_fields__[
    "max_wheel_torque_Nm"].metadata[RULE], **{
    f"shaping.{f.name}": f.metadata[RULE] for f in ruled_fields(Shaping)
    if f.name in ("bandwidth_rad_s", "max_lateral_accel_m_s2")}, **{
    f"model.{name}": RobotParams.__dataclass_fields__[name].metadata[RULE]
    for name in FRICTION_FIELDS}}  # the friction: 0 (none) valid, as in RobotParams


@pytest.mark.parametrize("path", sorted(CONFIG_RULES))
def test_syn_init_refuses_what_the_simulator_refuses(exe, path):
    generated = {r.path: r for r in ranges()}[path]
    rule = CONFIG_RULES[path]
    assert (generated.low, generated.high) == rule.plausible
    for value in [*_edges(*rule.plausible), 0.0, -0.0, -1e-300]:
        python_ok = rule.problem(value) is None
        assert (_c(exe, path, value) == "ok") == python_ok, (path, value)
    assert (_c(exe, path, math.inf) == "ok") == (rule.problem(math.inf) is None)
