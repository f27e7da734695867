"""c/include/syntrack_kinds.h, the C library's per-kind tables, written from the simulator's
declaration (c_kinds.py: the registry's kinds and rules, deploy/config.py's tables):

    python -m syntrack.deploy.c_tables --write    # or: make -C c tables
    python -m syntrack.deploy.c_tables --check    # exit 1 when the checked-in file differs

The header holds the kind enum, each OneOf gain's enum, the gain structs and X-macro lists
(X(...) called once per entry) of the gains' members, statuses, checks, combination rules and
defaults, and the plausible ranges of the shared members and the robot's parameters
(c_ranges.py); syntrack.h includes it and expands them into syn_config_t and syn_status_t, and
syn_config.c into syn_init's checks, syn_status_name and syn_config_default. The laws
(syn_controller.c's control_step, syn_laws.h) stay hand-written.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from syntrack.deploy.c_kinds import CGain, CTables, tables
from syntrack.deploy.c_ranges import CRange, ranges, robot_ranges
from syntrack.deploy.config import c_number
from syntrack.models import COULOMB_SMOOTHING_RAD_S

C_DIR = Path(__file__).resolve().parents[3] / "c"
KINDS_HEADER = C_DIR / "include" / "syntrack_kinds.h"
COMMAND = "python -m syntrack.deploy.c_tables --write"


def _macro(head: str, entries: list[str]) -> list[str]:
    """#define head \\ with one entry a line (an empty list: nothing)."""
    if not entries:
        return [f"#define {head}", ""]
    return [f"#define {head} \\", *(f"    {e} \\" for e in entries[:-1]), f"    {entries[-1]}", ""]


def _kind_enum(t: CTables) -> list[str]:
    if any(not 0 <= k.code < 32 for k in t.kinds):
        raise ValueError("c_tables: a kind's code is outside 0 .. 31 (SYN_KIND_BIT's range)")
    lines = ["/* The controller kinds with a C port: the codes of the simulator's registry, each",
             " * with its controller.kind and the registry's description. */", "typedef enum {"]
    for i, k in enumerate(t.kinds):
        text = textwrap.wrap(f"{k.name}: {k.doc}", 88)
        lines += [f"    /* {text[0]}", *(f"       {more}" for more in text[1:])]
        lines[-1] += " */"
        lines.append(f"    {k.enum_name} = {k.code}" + ("," if i < len(t.kinds) - 1 else ""))
    lines += ["} syn_kind_t;", "", "/* A kind's bit in a set of kinds (every code is below 32). */",
              "#define SYN_KIND_BIT(kind) (1u << (unsigned)(kind))", "",
              "/* X(KIND, NAME): every kind, its name as a string. */"]
    return lines + _macro("SYN_KINDS(X)", [f'X({k.enum_name}, "{k.short_name}")'
                                           for k in t.kinds])


def _option_enums(t: CTables) -> list[str]:
    lines = []
    for e in t.enums:
        users = [g.path for gains in t.groups.values() for g in gains if g.enum == e]
        lines += [f"/* {', '.join(users)}: the choices of the Python field, coded in order. */",
                  "typedef enum {"]
        for code, (name, option) in enumerate(zip(e.names, e.options, strict=True)):
            comma = "," if code < len(e.names) - 1 else ""
            lines.append(f"    {name} = {code}{comma} /* \"{option}\" */")
        tests = " || ".join(f"(x) == {name}" for name in e.names)
        lines += [f"}} {e.type_name};", f"#define {e.valid_macro}(x) ({tests})", ""]
    return lines


def _comment(g: CGain) -> str:
    if g.enum is not None:
        return f"{g.enum.type_name}"
    if g.check == "flag":
        return "0 or 1"
    return f"[{g.unit}]" if g.unit else "derived from the Python gains by the kind's pack"


def _gain_structs(t: CTables) -> list[str]:
    lines = ["/* Each inner loop's gains: syn_config_t's member of the same name. */"]
    for group, gains in t.groups.items():
        kinds = ", ".join(k.enum_name for k in t.kinds_of(group))
        lines += [f"typedef struct {{ /* {kinds} */"]
        for g in gains:
            lines.append(f"    {'int' if g.is_int else 'syn_real_t'} {g.name}; /* {_comment(g)} */")
        lines += [f"}} syn_{group}_gains_t;", ""]
    lines.append("/* The gain structs' members of syn_config_t, in this order. */")
    return lines + _macro("SYN_GAIN_MEMBERS", [f"syn_{group}_gains_t {group};"
                                               for group in t.groups])


def _lists(t: CTables) -> list[str]:
    gains = [g for group in t.groups.values() for g in group]
    rules = [r for k in t.kinds for r in k.rules]
    lines = ["/* X(GROUP, MEMBER, IS_INT): every gain member, 1 for an int. */"]
    lines += _macro("SYN_GAIN_FIELDS(X)", [f"X({g.group}, {g.name}, {int(g.is_int)})"
                                           for g in gains])
    lines.append('/* X(STATUS, NAME): the gains\' syn_status_t, "group.member" their name. */')
    lines += _macro("SYN_GAIN_STATUSES(X)", [f'X({g.status}, "{g.path}")' for g in gains])
    lines.append("/* X(STATUS, NAME): a kind's combination rules (SYN_FINITE_DIFFERENCE_NEEDS). */")
    lines += _macro("SYN_RULE_STATUSES(X)", [f'X({r.status}, "{r.message}")' for r in rules])
    lines += ["/* X(KINDS, TEST, GROUP, MEMBER, STATUS, LOW, HIGH): syn_init's checks of the",
              " * gains, in order, each for the kinds that have it (KINDS: a set of SYN_KIND_BIT);",
              " * TEST(value, LOW, HIGH) is syn_config.c's positive (finite, > 0, within the",
              " * plausible range [LOW, HIGH] the field declares: 0 and INFINITY where none), flag",
              " * (0 or 1) or choice (an enum's code, LOW .. HIGH). */"]
    lines += _macro("SYN_GAIN_CHECKS(X)", [
        f"X({' | '.join(f'SYN_KIND_BIT({k.enum_name})' for k in t.kinds_with(g))}, {g.check}, "
        f"{g.group}, {g.name}, {g.status}, {_bound(g, g.low)}, {_bound(g, g.high)})"
        for g in gains])
    lines += ["/* X(KIND, GROUP, MEMBER, STATUS): with SYN_DERIVATIVE_FINITE_DIFFERENCE the",
              " * kind needs the flag set (its Python class refuses it off); checked after its",
              " * gains. */"]
    lines += _macro("SYN_FINITE_DIFFERENCE_NEEDS(X)", [
        f"X({r.kind_enum}, {r.gain.group}, {r.gain.name}, {r.status})" for r in rules])
    lines.append("/* X(GROUP, MEMBER, VALUE): syn_config_default's gains, each kind's default. */")
    return lines + _macro("SYN_GAIN_DEFAULTS(X)", [f"X({g.group}, {g.name}, {g.default_c})"
                                                   for g in gains])


def _bound(g: CGain, value: float) -> str:
    return str(int(value)) if g.is_int else _real(value)


def _real(value: float) -> str:
    return f"SYN_LITERAL({c_number(value)})"


def _ranges() -> list[str]:
    lines = ["/* SYN_VALID_<MEMBER>(x): syn_init's test of each real member every kind shares, the",
             " * simulator's rule (c_ranges.py): within (finite, > 0, in [low, high]),",
             " * within_or_inf (+inf: no limit) or within_or_zero (0: no friction),",
             " * syn_config.c's. */"]
    for r in ranges():
        lines.append(f"#define SYN_VALID_{r.upper}(x) {r.check}((x), {_real(r.low)}, "
                     f"{_real(r.high)})")
    robot = robot_ranges()
    lines += ["", "/* X(STATUS, NAME): syn_model_from_robot's statuses, one a physical parameter",
              " * (robot.py's RobotParams, its order). */"]
    lines += _macro("SYN_ROBOT_STATUSES(X)", [f'X({_robot_status(r)}, "{r.path}")'
                                              for r in robot])
    lines += ["/* X(PARAMETER, STATUS, TEST, LOW, HIGH): syn_model_from_robot's checks, in order;",
              " * PARAMETER its argument of the field's name, TEST(value, LOW, HIGH) as above. */"]
    return lines + _macro("SYN_ROBOT_CHECKS(X)", [
        f"X({r.name}, {_robot_status(r)}, {r.check}, {_real(r.low)}, {_real(r.high)})"
        for r in robot])


def _constants() -> list[str]:
    return ["/* The Coulomb feedforward's smooth sign, tanh(phi' / this) of a wheel speed phi'",
            " * [rad/s] (models.COULOMB_SMOOTHING_RAD_S). */",
            f"#define SYN_COULOMB_SMOOTHING_RAD_S {_real(COULOMB_SMOOTHING_RAD_S)}", ""]


def _robot_status(r: CRange) -> str:
    return f"SYN_BAD_{r.upper}"


def header_text(t: CTables | None = None) -> str:
    """The text of syntrack_kinds.h for the registry as it is now (or the tables given)."""
    t = tables() if t is None else t
    lines = [
        "/* syntrack_kinds.h: the controller kinds' tables, generated from the simulator's",
        " * declaration (the controller registry, syntrack/deploy/config.py) by",
        f" *     {COMMAND}",
        " * Do not edit: change the declaration and regenerate. Included by syntrack.h, which",
        " * expands these lists into syn_config_t and syn_status_t. */",
        "#ifndef SYNTRACK_KINDS_H",
        "#define SYNTRACK_KINDS_H",
        "",
        *_kind_enum(t),
        *_option_enums(t),
        *_gain_structs(t),
        *_lists(t),
        *_ranges(),
        *_constants(),
        "#endif /* SYNTRACK_KINDS_H */",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    text = header_text()
    if args == ["--write"]:
        KINDS_HEADER.write_text(text)
        print(f"wrote {KINDS_HEADER}")
        return 0
    if args == ["--check"]:
        if KINDS_HEADER.read_text() == text:
            return 0
        print(f"{KINDS_HEADER} differs from the declaration: run `{COMMAND}`")
        return 1
    if not args:
        sys.stdout.write(text)
        return 0
    print("usage: python -m syntrack.deploy.c_tables [--write | --check]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
