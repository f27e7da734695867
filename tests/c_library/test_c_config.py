"""syntrack export-c: the header compiles warning-free in both precisions and gives syn_init
the simulator's numbers; the binding refuses a config the library refuses, naming the field."""

import subprocess
from pathlib import Path

import pytest

from syntrack.cli import main
from syntrack.controllers import CascadeSynergetic
from syntrack.deploy.binding import CController
from syntrack.deploy.config import config_fields
from syntrack.errors import UserError

C_DIR = Path(__file__).resolve().parents[2] / "c"

PROGRAM = r"""
#include <stdio.h>
#include "syntrack_config.h"
int main(void)
{
    static const syn_config_t config = SYNTRACK_CONFIG;
    syn_controller_t ctl;
    syn_status_t status = syn_init(&ctl, &config);
    printf("%s %d %.17g %.17g %.17g %.17g\n", syn_status_name(status), (int)config.kind,
           (double)config.k_x, (double)config.pi.kp_v, (double)config.model.linear_inertia_kg,
           (double)config.max_wheel_torque_Nm);
    return status != SYN_OK;
}
"""
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]


def test_header_compiles_and_initialises(tmp_path):
    out = tmp_path / "fw"
    assert main(["export-c", "paper-eight", "--set", "controller.kind=cascade-pi",
                 "--set", "controller.k_x=1.7", "--set", "robot.max_wheel_torque_Nm=9.5",
                 "--out", str(out)]) == 0
    (out / "main.c").write_text(PROGRAM)
    from syntrack.controllers.baselines import CascadePI
    from syntrack.robot import RobotParams

    pi = CascadePI(k_x=1.7, model=RobotParams(max_wheel_torque_Nm=9.5))
    kp_v = pi.gains()[0]
    for precision in ("double", "float"):
        exe = tmp_path / f"fw-{precision}"
        subprocess.run(["cc", *FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                        f"-I{out}", str(out / "main.c"), *map(str, sorted(
                            (C_DIR / "src").glob("*.c"))), "-lm", "-o", str(exe)], check=True)
        status, kind, k_x, kp, m_v, limit = subprocess.run(
            [str(exe)], capture_output=True, text=True, check=True).stdout.split()
        assert (status, kind) == ("ok", "2")
        if precision == "double":  # the simulator's numbers, to the bit
            assert (float(k_x), float(kp), float(limit)) == (1.7, kp_v, 9.5)
            assert float(m_v) == RobotParams().linear_inertia_kg
        else:
            assert float(kp) == pytest.approx(kp_v, rel=1e-7)
    assert main(["export-c", "paper-eight", "--set", "robot.max_wheel_torque_Nm=9.5",
                 "--out", str(out)]) == 2  # exists, no --force


def test_binding_names_the_field_the_library_refuses():
    fields = config_fields(CascadeSynergetic(), 0.005, 10.0)
    assert CController(fields).lib is not None
    with pytest.raises(UserError, match="synergetic.T_omega_s"):
        CController({**fields, "synergetic.T_omega_s": -0.1})
    with pytest.raises(UserError, match="max_wheel_torque_Nm"):
        CController({**fields, "max_wheel_torque_Nm": 0.0}, "float")


DEFAULTS = r"""
#include <stdio.h>
#include "syntrack.h"
int main(void)
{
    syn_config_t c;
    syn_model_t m;
    syn_status_t status = syn_model_from_robot(&m, 27.0, 0.5, 0.732, 0.0025, 0.0012, 0.05,
                                               0.0975, 0.164, 10.0);
    syn_config_default(&c);
    printf("%s %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
           syn_status_name(status), m.chassis_mass_kg, m.linear_inertia_kg,
           m.angular_inertia_kgm2, c.model.linear_inertia_kg, c.model.angular_inertia_kgm2,
           c.pi.kp_v, c.pi.kp_omega, c.pi.ki_v, c.pi.ki_omega);
    status = syn_model_from_robot(&m, 1.0, 0.5, 0.732, 0.0025, 0.0012, 0.05, 0.0975, 0.164,
                                  10.0);  /* two wheels weigh the whole robot */
    printf("%s\n", syn_status_name(status));
    return 0;
}
"""


def test_model_helper_and_defaults_match_the_simulator(tmp_path):
    from syntrack.controllers.baselines import CascadePI
    from syntrack.robot import P_ANGULAR_INERTIA, P_CHASSIS_MASS, P_LINEAR_INERTIA, RobotParams

    (tmp_path / "d.c").write_text(DEFAULTS)
    exe = tmp_path / "d"
    subprocess.run(["cc", *FLAGS, f"-I{C_DIR / 'include'}", str(tmp_path / "d.c"),
                    *map(str, sorted((C_DIR / "src").glob("*.c"))), "-lm", "-o", str(exe)],
                   check=True)
    first, second = subprocess.run([str(exe)], capture_output=True, text=True,
                                   check=True).stdout.splitlines()
    status, *numbers = first.split()
    assert status == "ok" and second == "robot.wheel_mass_kg"
    p = RobotParams().pack()
    expected = [p[P_CHASSIS_MASS], p[P_LINEAR_INERTIA], p[P_ANGULAR_INERTIA],
                p[P_LINEAR_INERTIA], p[P_ANGULAR_INERTIA], *CascadePI().gains()]
    # the same formulas, in C's order: within a few ulp of Python's (R**2 against R * R)
    assert [float(x) for x in numbers] == pytest.approx(expected, rel=1e-15)


BOUNDED = r"""
#include <stdio.h>
#include "syntrack_config.h"
int main(void)
{
    static const syn_config_t config = SYNTRACK_CONFIG;
    syn_controller_t ctl;
    syn_status_t status = syn_init(&ctl, &config);
    printf("%s %d %.17g %.17g %.17g %d %d %.17g\n", syn_status_name(status), (int)config.kind,
           (double)config.synergetic_integral.T_v_s,
           (double)config.synergetic_integral.lambda_v_rad_s,
           (double)config.synergetic_integral.lambda_omega_rad_s,
           config.synergetic_integral.anti_windup, config.synergetic_integral.attractor,
           (double)config.model.max_wheel_torque_Nm);
    return status != SYN_OK;
}
"""


@pytest.mark.parametrize("kind, options, expected", [
    ("cascade-synergetic-bounded", ["controller.attractor=rational",
                                    "controller.anti_windup=false"], ("6", "0", "1")),
    ("cascade-synergetic-bounded", [], ("6", "1", "0")),
    ("cascade-synergetic-integral", [], ("5", "1", "0")),
])
def test_header_of_the_integral_kinds(tmp_path, kind, options, expected):
    """export-c writes their gains (lambda = integral_ratio / T), the anti-windup flag and the
    bounded kind's attractor unpacked from the packed options, as the simulator packs them."""
    out = tmp_path / "fw"
    sets = [f"controller.kind={kind}", "controller.T_v_s=0.08", "controller.integral_ratio=3",
            "robot.max_wheel_torque_Nm=10", *options]
    assert main(["export-c", "paper-eight", *[a for s in sets for a in ("--set", s)],
                 "--out", str(out)]) == 0
    header = (out / "syntrack_config.h").read_text()
    assert ("SYN_ATTRACTOR_RATIONAL" in header) == (expected[2] == "1")
    (out / "main.c").write_text(BOUNDED)
    exe = tmp_path / "fw-exe"
    subprocess.run(["cc", *FLAGS, f"-I{C_DIR / 'include'}", f"-I{out}", str(out / "main.c"),
                    *map(str, sorted((C_DIR / "src").glob("*.c"))), "-lm", "-o", str(exe)],
                   check=True)
    status, code, T_v, lam_v, lam_omega, anti_windup, attractor, limit = subprocess.run(
        [str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert (status, code, anti_windup, attractor) == ("ok", expected[0], *expected[1:])
    assert (float(T_v), float(lam_v), float(lam_omega), float(limit)) == (
        0.08, 3 / 0.08, 3 / 0.1, 10.0)


def test_binding_names_the_integral_kinds_fields():
    from syntrack.controllers.synergetic_bounded import CascadeSynergeticBounded

    fields = config_fields(CascadeSynergeticBounded(attractor="rational"), 0.005, 10.0)
    assert (fields["synergetic_integral.attractor"], fields["synergetic_integral.anti_windup"]) \
        == (1.0, 1.0)
    assert CController(fields).lib is not None
    with pytest.raises(UserError, match="synergetic_integral.lambda_omega_rad_s"):
        CController({**fields, "synergetic_integral.lambda_omega_rad_s": 0.0})
    with pytest.raises(UserError, match="synergetic_integral.attractor"):
        CController({**fields, "synergetic_integral.attractor": 2.0}, "float")


# --- what export-c refuses: stages the C library does not have, an unlimited torque ----------

LIMITED = ["--set", "robot.max_wheel_torque_Nm=10"]
NOT_IN_C = [  # --set options, and the keys the refusal names
    (["sensor.source=estimate", "sensor.pose_period_s=0.1"],
     ['sensor.source = "estimate"', "sensor.pose_period_s = 0.1"]),
    (["sensor.delay_steps=2"], ["sensor.delay_steps = 2"]),
    (["actuator.motor=true"], ["actuator.motor = true"]),
    (["actuator.motor=true", "actuator.gear_ratio=20"],
     ["actuator.motor = true", "actuator.gear_ratio = 20.0"]),
    (["actuator.max_wheel_speed_rad_s=30"], ["actuator.max_wheel_speed_rad_s = 30.0"]),
]


def _export(tmp_path, *args, out="fw"):
    return main(["export-c", "paper-eight", *args, "--out", str(tmp_path / out)])


def _sets(options):
    return [a for o in options for a in ("--set", o)]


@pytest.mark.parametrize("options, keys", NOT_IN_C, ids=[" ".join(o) for o, _ in NOT_IN_C])
def test_export_c_refuses_a_stage_the_c_library_lacks(tmp_path, capsys, options, keys):
    assert _export(tmp_path, *LIMITED, *_sets(options)) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and all(key in lines[0] for key in keys), lines
    assert "--controller-only" in lines[0]
    assert not (tmp_path / "fw").exists()  # nothing written, not even the folder


@pytest.mark.parametrize("options, keys", NOT_IN_C, ids=[" ".join(o) for o, _ in NOT_IN_C])
def test_export_c_controller_only_writes_the_controller_and_says_what_it_left_out(
        tmp_path, capsys, options, keys):
    assert _export(tmp_path, *LIMITED, out="plain") == 0
    capsys.readouterr()
    assert _export(tmp_path, *LIMITED, *_sets(options), "--controller-only") == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("note: ") and all(k in err[0] for k in keys)
    assert (tmp_path / "fw" / "syntrack_config.h").read_bytes() == (
        tmp_path / "plain" / "syntrack_config.h").read_bytes()


def test_export_c_refuses_an_unlimited_torque(tmp_path, capsys):
    assert _export(tmp_path) == 2  # paper-eight: max_wheel_torque_Nm = inf
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: robot.max_wheel_torque_Nm = inf")
    assert "--allow-unlimited-torque" in lines[0] and not (tmp_path / "fw").exists()
    assert _export(tmp_path, "--allow-unlimited-torque") == 0
    assert "SYN_LITERAL(INFINITY), /* max_wheel_torque_Nm */" in (
        tmp_path / "fw" / "syntrack_config.h").read_text()
    assert capsys.readouterr().err == ""


def test_export_c_of_the_kinematic_law_needs_no_torque_limit(tmp_path):
    sets = ["plant=kinematic", "controller.kind=kinematic",
            "disturbance.torque_noise.enabled=false"]
    assert _export(tmp_path, *_sets(sets)) == 0  # it commands velocities, never torques


def test_export_c_header_is_the_default_when_nothing_is_refused(tmp_path, capsys):
    """The flags change what is refused, never what is written."""
    from syntrack.cli.common import version
    from syntrack.deploy.header import config_header
    from syntrack.scenario import Setup, load

    assert _export(tmp_path, *LIMITED, out="plain") == 0
    assert _export(tmp_path, *LIMITED, "--controller-only", "--allow-unlimited-torque",
                   out="flags") == 0
    assert capsys.readouterr().err == ""
    scenario, label = load("paper-eight", ["robot.max_wheel_torque_Nm=10"])
    expected = config_header(Setup.of(scenario, label), "paper-eight", version())
    for out in ("plain", "flags"):
        assert (tmp_path / out / "syntrack_config.h").read_text() == expected
