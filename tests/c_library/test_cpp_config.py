"""syntrack.h and the header `syntrack export-c` writes compile warning-free as C++17 (g++, and
clang++ where installed), in both precisions; SYNTRACK_CONFIG's positional initialiser gives the
very bytes a designated one (by member name) gives, in C and in C++, for every kind with a C
port and for a config whose every member differs, so its slot order is syn_config_t's."""

import shutil
import subprocess
from pathlib import Path

import pytest

from syntrack.cli import main
from syntrack.controllers import registry
from syntrack.deploy.c_kinds import enum_names, tables
from syntrack.deploy.config import c_number, config_fields, integer_fields, kind_names
from syntrack.deploy.header import config_layout, initialiser_lines

C_DIR = Path(__file__).resolve().parents[2] / "c"
CXX = ["g++", *(["clang++"] if shutil.which("clang++") else [])]  # g++ is always there
CXX_FLAGS = ["-std=c++17", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
C_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]
PRECISIONS = ("double", "float")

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


def _library_sources():
    return [str(p) for p in sorted((C_DIR / "src").glob("*.c"))]


def test_exported_header_compiles_as_cpp17_and_initialises(tmp_path):
    """The C test's program (test_c_config.py) as C++, linked with the C library compiled as
    C: the same status and the simulator's numbers, to the bit in double."""
    from syntrack.controllers.baselines import CascadePI
    from syntrack.robot import RobotParams

    out = tmp_path / "fw"
    assert main(["export-c", "paper-eight", "--set", "controller.kind=cascade-pi",
                 "--set", "controller.k_x=1.7", "--set", "robot.max_wheel_torque_Nm=9.5",
                 "--out", str(out)]) == 0
    (out / "main.cpp").write_text(PROGRAM)
    kp_v = CascadePI(k_x=1.7, model=RobotParams(max_wheel_torque_Nm=9.5)).gains()[0]
    for precision in PRECISIONS:
        objects = []
        for source in _library_sources():  # the library as C, as a firmware would build it
            obj = tmp_path / f"{Path(source).stem}-{precision}.o"
            subprocess.run(["cc", *C_FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                            "-c", source, "-o", str(obj)], check=True)
            objects.append(str(obj))
        for cxx in CXX:
            exe = tmp_path / f"fw-{cxx}-{precision}"
            subprocess.run([cxx, *CXX_FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                            f"-I{out}", str(out / "main.cpp"), *objects, "-lm", "-o", str(exe)],
                           check=True)
            status, kind, k_x, kp, m_v, limit = subprocess.run(
                [str(exe)], capture_output=True, text=True, check=True).stdout.split()
            assert (status, kind) == ("ok", "2")
            if precision == "double":
                assert (float(k_x), float(kp), float(limit)) == (1.7, kp_v, 9.5)
                assert float(m_v) == RobotParams().linear_inertia_kg
            else:
                assert float(kp) == pytest.approx(kp_v, rel=1e-7)


def _designated(fields: dict[str, float]) -> str:
    """The initialiser export-c wrote before (C99's nested designators): the reference."""
    enums = enum_names(tables())
    values = []
    for member, value in fields.items():
        if member in enums:
            text = enums[member][int(value)]
        elif member in integer_fields():
            text = str(int(value))
        else:
            text = f"SYN_LITERAL({c_number(value)})"
        values.append(f".{member} = {text}")
    return "{" + ", ".join(values) + "}"


def _every_member_distinct() -> dict[str, float]:
    """A value for every member of syn_config_t, the reals all different, the integers valid
    codes that differ where their neighbours could be swapped."""
    integers = {"kind": 6, "derivative": 1, "pi.feedforward": 1,
                "synergetic_integral.anti_windup": 1, "synergetic_integral.attractor": 0,
                "shaping.enabled": 1}
    members = [f"{s}.{m}" if m else s for s, ms in config_layout() for m in (ms or ("",))]
    assert set(integers) == integer_fields() & set(members)
    return {m: float(integers.get(m, (j + 1) / 8)) for j, m in enumerate(members)}


CONFIGS = {  # name: syn_config_t members by name
    "distinct": _every_member_distinct(),
    **{f"default_{code}": config_fields(registry.codes()[code](), 0.005, 10.0)
       for code in sorted(kind_names())},
}

SAME_BYTES = r"""
#include <stdio.h>
#include <string.h>
#include "syntrack.h"
%(defines)s
static void print(const char *name, const syn_config_t *c)
{
    const unsigned char *b = (const unsigned char *)c;
    size_t i;
    printf("%%s ", name);
    for (i = 0; i < sizeof *c; i++) {
        printf("%%02x", b[i]);
    }
    printf("\n");
}
int main(void)
{
%(body)s
    return 0;
}
"""


def _program(with_designated: bool) -> str:
    defines, body = [], []
    for name, fields in CONFIGS.items():
        lines = "\n".join(line.removesuffix("\\").rstrip() for line in initialiser_lines(fields))
        defines.append(f"static const syn_config_t positional_{name} = {{\n{lines}\n}};")
        body.append(f'    print("{name}", &positional_{name});')
        if with_designated:
            defines.append(f"static const syn_config_t designated_{name} = "
                           f"{_designated(fields)};")
            body.append(f"    if (memcmp(&positional_{name}, &designated_{name}, "
                        f"sizeof(syn_config_t)) != 0) {{ printf(\"differs {name}\\n\"); }}")
    return SAME_BYTES % {"defines": "\n".join(defines), "body": "\n".join(body)}


@pytest.mark.parametrize("precision", PRECISIONS)
def test_positional_initialiser_is_the_designated_one_in_c_and_cpp(tmp_path, precision):
    """Static objects, so their padding is zero in both: equal bytes are equal configs."""
    (tmp_path / "c.c").write_text(_program(with_designated=True))
    (tmp_path / "cpp.cpp").write_text(_program(with_designated=False))
    runs = {}
    for compiler, flags, source in [("cc", C_FLAGS, "c.c")] + [
            (cxx, CXX_FLAGS, "cpp.cpp") for cxx in CXX]:
        exe = tmp_path / f"{compiler}-{precision}"
        subprocess.run([compiler, *flags, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                        str(tmp_path / source), "-o", str(exe)], check=True)
        runs[compiler] = subprocess.run([str(exe)], capture_output=True, text=True,
                                        check=True).stdout.splitlines()
    assert not [line for line in runs["cc"] if line.startswith("differs")], runs["cc"]
    assert len(runs["cc"]) == len(CONFIGS)
    for cxx in CXX:
        assert runs[cxx] == runs["cc"]  # C++ gives the C bytes
