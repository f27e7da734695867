"""c/include/syntrack_kinds.h is what the generator writes from the declaration; the binding's
structs lay out as the C compiler lays out the header's; syn_config_default gives every kind's
default gains exactly; and a new kind with a C port gets its enum, gain struct, statuses, checks
and defaults in C from its Python declaration alone."""

import ctypes
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from syntrack.constraints import FLAG, ruled
from syntrack.controllers import registry
from syntrack.controllers.cascade import DERIVATIVE, TorqueController, pack_controller
from syntrack.controllers.layout import N_CTRL_PARAMS
from syntrack.deploy import config
from syntrack.deploy.binding import _structs, library
from syntrack.deploy.c_kinds import tables
from syntrack.deploy.c_tables import COMMAND, KINDS_HEADER, header_text
from syntrack.errors import UserError

C_DIR = Path(__file__).resolve().parents[2] / "c"
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror"]


def test_the_kinds_header_is_what_the_generator_writes():
    assert KINDS_HEADER.read_text() == header_text(), (
        f"{KINDS_HEADER} differs from the declaration: regenerate it with `{COMMAND}` "
        "(or `make -C c tables`)")


def test_the_tables_agree_with_deploy_config():
    t = tables()
    names, inner, integers = config.kind_names(), config.inner_gains(), config.integer_fields()
    assert [k.enum_name for k in t.kinds] == [names[c] for c in sorted(names)]
    attractor = {g.path: g for gains in t.groups.values() for g in gains}[
        "synergetic_integral.attractor"]
    assert attractor.enum.names == ("SYN_ATTRACTOR_TANH", "SYN_ATTRACTOR_RATIONAL")
    for kind in t.kinds:  # every packed slot's member, in its order, then what is unpacked
        paths = [g.path for g in kind.gains]
        assert paths[:len(inner[kind.code])] == list(inner[kind.code])
        assert all(g.is_int == (g.path in integers) for g in kind.gains)


def _all_members() -> list[str]:
    """Every syn_config_t member by name: the union of each kind's config fields."""
    names = {}
    for kind in tables().kinds:
        names.update(dict.fromkeys(config.packed_fields(kind.code, np.zeros(N_CTRL_PARAMS),
                                                        0.005, 10.0)))
    return list(names)


def _offset(struct_type, member: str) -> int:
    offset = 0
    for part in member.split("."):
        offset += getattr(struct_type, part).offset
        struct_type = dict(struct_type._fields_)[part]
    return offset


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_bindings_structs_have_the_headers_layout(tmp_path, precision):
    members = _all_members()
    lines = [f'    printf("{m} %u\\n", (unsigned)offsetof(syn_config_t, {m}));' for m in members]
    (tmp_path / "layout.c").write_text(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"syntrack.h\"\nint main(void)\n{\n"
        + "\n".join(lines) + '\n    printf("sizeof %u\\n", (unsigned)sizeof(syn_config_t));\n'
        "    return 0;\n}\n")
    exe = tmp_path / "layout"
    subprocess.run(["cc", *FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                    str(tmp_path / "layout.c"), "-o", str(exe)], check=True)
    printed = dict(line.split() for line in subprocess.run(
        [str(exe)], capture_output=True, text=True, check=True).stdout.splitlines())
    Config = _structs(ctypes.c_float if precision == "float" else ctypes.c_double)[0]
    assert len(members) == 43  # 6 common, 20 gains, 9 model, 7 shaping, the torque limit
    assert {m: _offset(Config, m) for m in members} == {m: int(printed[m]) for m in members}
    assert ctypes.sizeof(Config) == int(printed["sizeof"])


def test_syn_config_default_has_every_kinds_default_gains():
    lib, (Config, *_) = library("double")
    c = Config()
    lib.syn_config_default(ctypes.byref(c))
    for kind in tables().kinds:
        for g in kind.gains:  # the kind's default build, packed: the same double
            assert getattr(getattr(c, g.group), g.name) == g.default, g.path


# --- a new kind: its C tables from its declaration --------------------------------------------

CTRL_CASCADE_HOLD = 9


@dataclass(frozen=True)
class CascadeHold(TorqueController):
    """A sketch of a new kind: one gain, a flag finite differences need, a gain it derives."""

    K_s: float = registry.gain(3.5, "1/s")
    hold: bool = ruled(True, FLAG)
    derivative: str = ruled("analytic", DERIVATIVE)
    kind = CTRL_CASCADE_HOLD
    inner_gains = registry.InnerGains(("K_s", "K_double_s", "hold"), c_kind="SYN_KIND_HOLD",
                                      c_struct="hold", integers=("hold",))

    def __post_init__(self):
        super().__post_init__()
        if self.derivative == "finite-difference" and not self.hold:
            raise UserError("controller.hold: finite differences need it")

    def pack(self) -> np.ndarray:
        return pack_controller(self, K_s=self.K_s, K_double_s=2.0 * self.K_s,
                               hold=float(self.hold))


NEW_KIND = r"""
#include <stdio.h>
#include "syntrack.h"
int main(void)
{
    syn_config_t c;
    syn_controller_t ctl;
    syn_config_default(&c);
    c.kind = SYN_KIND_HOLD;
    printf("%.17g %.17g %d %s\n", c.hold.K_s, c.hold.K_double_s, c.hold.hold,
           syn_status_name(syn_init(&ctl, &c)));
    c.hold.K_double_s = -1.0;
    printf("%s\n", syn_status_name(syn_init(&ctl, &c)));
    c.hold.K_double_s = 7.0;
    c.hold.hold = 0;
    c.derivative = SYN_DERIVATIVE_FINITE_DIFFERENCE;
    printf("%s\n", syn_status_name(syn_init(&ctl, &c)));
    return 0;
}
"""


@pytest.fixture
def hold_kind():
    kind = registry.register(registry.ControllerKind(
        "cascade-hold", CTRL_CASCADE_HOLD, CascadeHold, "A new kind (test_c_tables)."))
    yield kind
    registry.unregister("cascade-hold")


def test_a_new_kind_gets_its_c_tables_from_its_declaration(tmp_path, hold_kind):
    text = header_text()
    assert "SYN_KIND_HOLD = 9" in text and "} syn_hold_gains_t;" in text
    include = tmp_path / "include"
    include.mkdir()
    shutil.copy(C_DIR / "include" / "syntrack.h", include)
    shutil.copy(C_DIR / "include" / "syntrack_table.h", include)  # c/src/syn_table.c's
    (include / "syntrack_kinds.h").write_text(text)
    (tmp_path / "main.c").write_text(NEW_KIND)
    exe = tmp_path / "new-kind"
    subprocess.run(["cc", *FLAGS, f"-I{include}", str(tmp_path / "main.c"),
                    *map(str, sorted((C_DIR / "src").glob("*.c"))), "-lm", "-o", str(exe)],
                   check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == [
        "3.5 7 1 ok", "hold.K_double_s", "derivative: finite differences with hold.hold = 0"]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_bindings_controller_has_the_headers_size(tmp_path, precision):
    """syn_controller_t (config, memory and the init mark) as ctypes lays it out: a shorter
    structure would let syn_init write past it."""
    (tmp_path / "size.c").write_text(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"syntrack.h\"\nint main(void)\n{\n"
        '    printf("%u %u\\n", (unsigned)sizeof(syn_controller_t),\n'
        "           (unsigned)offsetof(syn_controller_t, initialised));\n    return 0;\n}\n")
    exe = tmp_path / "size"
    subprocess.run(["cc", *FLAGS, f"-DSYN_REAL={precision}", f"-I{C_DIR / 'include'}",
                    str(tmp_path / "size.c"), "-o", str(exe)], check=True)
    size, offset = map(int, subprocess.run([str(exe)], capture_output=True, text=True,
                                           check=True).stdout.split())
    from syntrack.deploy import binding

    Controller = binding._structs(ctypes.c_float if precision == "float" else ctypes.c_double)[-1]
    assert (ctypes.sizeof(Controller), Controller.initialised.offset) == (size, offset)
