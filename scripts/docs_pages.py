"""The documentation site's generated parts, from the code itself, so that they cannot drift.

    python scripts/docs_pages.py controllers      # print one generated part as markdown
    python scripts/docs_pages.py schema | help run | scenarios

A page of docs/ asks for a part with a line of its own, `<!-- generated: NAME [ARG] -->`
(NAME one of GENERATORS); `mkdocs build` (mkdocs.yml's `hooks:`) calls `on_page_markdown`,
which puts the part in place of the line. The parts:

- `controllers`: the controller registry (syntrack.controllers.registry): each kind with its
  laws, its packed inner gains (its `inner_gains` declaration's slots, in packing order), its
  gains (unit, default, valid range, tuning scale) and other settings, and whether the C
  library (syntrack.deploy.config) and the SIMD lane loop (syntrack.lanes) run it;
- `schema`: every key of a scenario file (syntrack.scenario.Scenario, the pydantic schema
  generated from the components' rules), with its type, unit, default and rule;
- `help COMMAND`: `syntrack COMMAND --help`, formatted 100 columns wide;
- `scenarios`: the built-in scenarios and their descriptions.

Nothing here imports mkdocs: tests/test_docs_pages.py tests the generators on the dev extra.
The output depends on the code only (no time, no terminal width), so the same sources give
the same pages.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import sys
import typing

MARKER = re.compile(r"^<!-- generated: ([a-z-]+)(?: ([a-z-]+))? -->$", re.MULTILINE)
HELP_COLUMNS = 100
# name suffixes and the units they stand for, longest first (scenario keys carry their units)
SUFFIX_UNITS = (
    ("_V_s_rad", "V s/rad"), ("_Nm_A", "N m/A"), ("_rad_s2", "rad/s²"), ("_m_s2", "m/s²"),
    ("_per_rev", "1/rev"), ("_rad_s", "rad/s"), ("_kgm2", "kg m²"), ("_m_s", "m/s"),
    ("_ticks", "ticks"), ("_steps", "steps"), ("_ohm", "Ω"), ("_rad", "rad"), ("_kg", "kg"),
    ("_Nm", "N m"), ("_m", "m"), ("_s", "s"), ("_V", "V"), ("_N", "N"),
)


def unit_of(name: str) -> str:
    """The unit a key's name carries (`mass_kg`: kg), or "" when the name carries none."""
    for suffix, unit in SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def value_text(value) -> str:
    """A default as a scenario file writes it: 2.8, inf, true, "rk4"."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "inf" if value == math.inf else "-inf" if value == -math.inf else repr(value)
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def rule_text(rule) -> str:
    """A constraints rule in words: `> 0, finite; plausible 0.001 .. 1e5 kg`."""
    from syntrack.constraints import Flag, Number, OneOf, PlainName, _fmt, _fmt_range

    if isinstance(rule, Flag):
        return "true or false"
    if isinstance(rule, OneOf):
        return "one of " + ", ".join(f"`{o}`" for o in rule.options)
    if isinstance(rule, PlainName):
        return (f"a plain name: letters, digits, `-` `_` `.`, no leading `.`, at most "
                f"{rule.max_chars} characters")
    assert isinstance(rule, Number), rule
    parts = ["integer" if rule.integer else "number"]
    parts += [f"{op} {_fmt(b)}" for op, b in ((">", rule.gt), ("≥", rule.ge), ("≤", rule.le))
              if b is not None]
    if not rule.integer:
        parts.append("finite" if rule.finite else "inf allowed")
    text = ", ".join(parts)
    if rule.plausible is not None:
        low, high = rule.plausible
        text += f"; plausible {_fmt_range(low)} .. {_fmt_range(high)} {rule.unit}".rstrip()
    if rule.note:
        text += f" ({rule.note})"
    return text


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]


# -- controllers -------------------------------------------------------------------------------

def _laws(kind) -> str:
    """The first paragraph of the kind's class docstring: which equations it runs."""
    doc = (kind.cls.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(line.strip() for line in doc.splitlines())


def _runs_in_c(kind) -> bool:
    from syntrack.deploy.config import c_ports

    return kind.code in c_ports()


def _packed_gains(kind) -> str:
    """The kind's packed inner-gain slots in order (registry.InnerGains), the options slot with
    the members it packs; "none" where it has none."""
    gains = kind.inner_gains
    options = gains.options
    slots = [f"`{n}`" + (f" ({', '.join(options.members)})"
                         if options is not None and n == options.slot else "")
             for n in gains.slots]
    return ", ".join(slots) or "none"


def _runs_in_lanes(kind) -> bool:
    """Whether the SIMD lane loop runs the kind at its defaults (dynamic plant, RK4, nothing
    beyond the paper): the question lanes.covered_robots answers for a batch."""
    import numpy as np

    from syntrack.lanes import covered_robots
    from syntrack.models import INTEGRATOR_RK4, PLANT_DYNAMIC

    cp = kind.build().pack()[None, :]
    return bool(covered_robots(PLANT_DYNAMIC, kind.code, INTEGRATOR_RK4, cp,
                               np.zeros(1, dtype=bool))[0])


def controllers() -> str:
    """Every registered controller kind: a summary table, then each kind's gains and settings."""
    import dataclasses

    from syntrack.constraints import RULE
    from syntrack.controllers import registry

    yes = {True: "yes", False: "no"}
    out = _table(
        ("kind", "what it is", "laws", "torque", "packed inner gains", "C library", "SIMD lanes",
         "in `compare`"),
        [(" / ".join(f"`{n}`" for n in k.names), k.doc, _laws(k), yes[k.produces_torque],
          _packed_gains(k), yes[_runs_in_c(k)], yes[_runs_in_lanes(k)],
          f"`{k.compare_name}`" if k.compare_name else "no") for k in registry.kinds()])
    for k in registry.kinds():
        out += ["", f"### `{k.name}`", "", k.doc + (
            " Fixed: " + ", ".join(f"`{n} = {value_text(v)}`" for n, v in k.fixed.items())
            + "." if k.fixed else ""), ""]
        out += _table(("gain", "unit", "default", "valid values", "tuning scale"),
                      [(f"`{g.name}`", g.unit, value_text(g.default), rule_text(g.rule), g.scale)
                       for g in k.gains])
        gains = {g.name for g in k.gains}
        fields = {f.name: f for f in dataclasses.fields(k.cls)}
        settings = [fields[name] for name in k.options if name not in gains]
        if settings:
            out += ["", *_table(("setting", "default", "valid values"),
                                [(f"`{f.name}`", value_text(f.default),
                                  rule_text(f.metadata[RULE])) for f in settings])]
        if k.produces_torque:
            out += ["", "`[controller.model]` may set any `[robot]` key: what the controller "
                    "believes about the robot (the plant's values where it does not)."]
    return "\n".join(out) + "\n"


# -- the scenario schema -----------------------------------------------------------------------

def _schema_rule(metadata):
    """The constraints rule behind a schema field's metadata: schema._annotation's validator
    closes over it (None for a field without one: a Literal, a plain string, a mapping)."""
    for meta in metadata:
        func = getattr(meta, "func", None)
        if func is not None and func.__closure__:
            cells = dict(zip(func.__code__.co_freevars, func.__closure__, strict=True))
            if "rule" in cells:
                return cells["rule"].cell_contents
    return None


def _leaf_row(name: str, field, units: dict[str, str]) -> tuple[str, ...]:
    from pydantic_core import PydanticUndefined

    rule = _schema_rule(field.metadata)
    ann = field.annotation
    if rule is not None:
        kind = type(rule).__name__
        typ = {"Flag": "bool", "OneOf": "string", "PlainName": "string"}.get(
            kind, "integer" if getattr(rule, "integer", False) else "float")
        text = rule_text(rule)
    elif typing.get_origin(ann) is typing.Literal:
        typ, text = "string", "one of " + ", ".join(f"`{a}`" for a in typing.get_args(ann))
    elif typing.get_origin(ann) is dict:
        inner = _schema_rule(typing.get_args(typing.get_args(ann)[1])[1:])
        typ = "table"
        text = "names = values" if inner is None else "names = values, each " + rule_text(inner)
    else:
        typ, text = "string", "any text"
    if field.default is PydanticUndefined:
        default = "required"
    elif field.default is None:
        default = "omitted"
    elif isinstance(field.default, dict):
        default = "{}" if not field.default else repr(field.default)
    else:
        default = value_text(field.default)
    unit = units.get(name) or getattr(rule, "unit", "") or unit_of(name)
    return (f"`{name}`", typ, unit, default, text)


def _tables(model, path: str, out: list[str], seen: set) -> None:
    """Append the markdown of `[path]` (its leaf keys), then of each sub-table, recursively
    (a table met before, `[controller.model]` of each torque controller, once)."""
    from pydantic import BaseModel

    from syntrack.controllers import registry

    if model in seen:
        return
    seen.add(model)
    kind = model.model_fields.get("kind")
    units, intro = {}, ""
    if path == "controller" and kind is not None:  # the gains' units are the registry's
        units = {g.name: g.unit for g in registry.get(kind.default).gains}
        intro = "Gains and laws: [controllers](controllers.md)."
    leaves, subs, kinds = [], [], []
    for name, field in model.model_fields.items():
        ann = field.annotation
        args = typing.get_args(ann)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            subs.append((name, ann))
        elif args and all(isinstance(a, type) and issubclass(a, BaseModel) for a in args):
            subs += [(name, a) for a in args]
            kinds.append((name, field.default.kind, [n for a in args for n in
                                                      typing.get_args(a.model_fields["kind"]
                                                                      .annotation)]))
        elif name != "kind":
            leaves.append(_leaf_row(name, field, units))
    title = f"`[{path}]`" if path else "top level"
    if kind is not None:
        title = f'`[{path}]` with `kind = "{kind.default}"`'
        aliases = [a for a in typing.get_args(kind.annotation) if a != kind.default]
        if aliases:
            intro += " Also `kind = " + ", ".join(f'"{a}"' for a in aliases) + "`."
    doc = (model.__doc__ or "").strip() if "__doc__" in vars(model) else ""
    if re.match(r"\[[a-z_.]+\]", doc):  # "[robot]: the plant's ..." -> "The plant's ..."
        doc = re.sub(r"^\[[a-z_.]+\]:?\s*", "", doc)
        doc = doc[:1].upper() + doc[1:]
    if leaves:
        out += ["", f"### {title}", ""]
        if doc and path:
            out += [doc, ""]
        if intro:
            out += [intro, ""]
        out += _table(("key", "type", "unit", "default", "rule"), leaves)
    for name, sub in subs:
        for union, default, names in kinds:  # a table whose keys depend on its `kind`
            if union == name and sub is subs[[n for n, _ in subs].index(name)][1]:
                out += ["", f"### `[{name}]`", "", f"Its other keys depend on `kind`: the "
                        f"sections `[{name}]` with `kind = ...` below.", ""]
                out += _table(("key", "type", "unit", "default", "rule"), [
                    ("`kind`", "string", "", value_text(default),
                     "one of " + ", ".join(f"`{n}`" for n in names))])
        _tables(sub, f"{path}.{name}" if path else name, out, seen)


def schema() -> str:
    """Every key of a scenario file, table by table, with its type, unit, default and rule."""
    from syntrack.scenario import Scenario

    out: list[str] = []
    _tables(Scenario, "", out, set())
    return "\n".join(out).lstrip("\n") + "\n"


def schema_keys() -> list[str]:
    """Every leaf key of the schema as a dotted path (each controller and trajectory kind's
    keys once per kind): what the schema page must list."""
    from pydantic import BaseModel

    from syntrack.scenario import Scenario

    keys = []

    def walk(model, prefix):
        for name, field in model.model_fields.items():
            ann, args = field.annotation, typing.get_args(field.annotation)
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, prefix + name + ".")
            elif args and all(isinstance(a, type) and issubclass(a, BaseModel) for a in args):
                for a in args:
                    walk(a, prefix + name + ".")
            else:
                keys.append(prefix + name)

    walk(Scenario, "")
    return keys


# -- the command line --------------------------------------------------------------------------

def commands() -> list[str]:
    """Every subcommand `syntrack --help` lists, in its order."""
    import argparse

    from syntrack.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def help_text(command: str) -> str:
    """`syntrack COMMAND --help` as a fenced block, HELP_COLUMNS wide whatever the terminal."""
    from syntrack.cli import build_parser

    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_COLUMNS)
    buffer = io.StringIO()
    try:
        with contextlib.redirect_stdout(buffer), contextlib.suppress(SystemExit):
            build_parser().parse_args([command, "--help"])
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved
    return "```text\n$ syntrack " + command + " --help\n" + buffer.getvalue().rstrip() + "\n```\n"


def scenarios() -> str:
    """The built-in scenarios (`syntrack scenarios`) as a table."""
    from syntrack.scenario import builtin_scenarios

    return "\n".join(_table(("name", "description"), [
        (f"`{n}`", d) for n, d in builtin_scenarios().items()])) + "\n"


GENERATORS = {"controllers": controllers, "schema": schema, "help": help_text,
              "scenarios": scenarios}


def generate(name: str, arg: str | None = None) -> str:
    """One generated part; ValueError for a name (or a help for a command) that does not exist."""
    if name not in GENERATORS:
        raise ValueError(f"no generated part {name!r}: one of {', '.join(GENERATORS)}")
    if name == "help":
        if arg not in commands():
            raise ValueError(f"`help {arg}`: syntrack has no command {arg!r}")
        return help_text(arg)
    if arg is not None:
        raise ValueError(f"the generated part {name!r} takes no argument, got {arg!r}")
    return GENERATORS[name]()


def expand(markdown: str) -> str:
    """A page's markdown with each `<!-- generated: NAME [ARG] -->` line replaced by its part."""
    return MARKER.sub(lambda m: generate(m.group(1), m.group(2)).rstrip("\n"), markdown)


def on_page_markdown(markdown: str, page=None, config=None, files=None) -> str:
    """The mkdocs hook (mkdocs.yml `hooks:`): expand the page's generated parts."""
    return expand(markdown)


if __name__ == "__main__":
    sys.stdout.write(generate(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None))
