"""Reading scenarios: built-in names and files, `--overlay` fragments, `--set` overrides, and
validation, with every pydantic error turned into one line naming the file, the key and the
problem.
"""

from __future__ import annotations

import difflib
import tomllib
import typing
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from syntrack.errors import UserError
from syntrack.scenario.components import Setup
from syntrack.scenario.schema import (
    CONTROLLER_KINDS,
    DEFAULT_CONTROLLER,
    TRAJECTORY_KINDS,
    Scenario,
)

BUILTIN_PACKAGE = "syntrack.scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario names -> descriptions."""
    out = {}
    for entry in sorted(resources.files(BUILTIN_PACKAGE).iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text())
            out[entry.name[:-5]] = data.get("description", "")
    return out


def read_source(source: str) -> tuple[dict, str]:
    """Raw TOML table and a label for messages, from a built-in name or a file path."""
    builtin = resources.files(BUILTIN_PACKAGE) / f"{source}.toml"
    if "/" not in source and not source.endswith(".toml") and builtin.is_file():
        text, label = builtin.read_text(), source
    else:
        path = Path(source)
        if path.is_dir():
            raise UserError(f"{source}: is a directory, not a scenario file")
        if not path.is_file():
            names = ", ".join(builtin_scenarios())
            raise UserError(
                f"{source}: no such scenario file, and not a built-in scenario ({names})"
            )
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise UserError(f"{source}: cannot read: {exc}") from None
        label = str(path)
    try:
        return tomllib.loads(text), label
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{label}: TOML syntax error: {exc}") from None


def read_overlay(path: str | Path) -> dict:
    """The TOML table of an --overlay file (a scenario fragment); a missing, unreadable or
    malformed file: a one-line UserError naming it. No scenario key names a file, so none of
    its values is a path to resolve against the fragment's folder."""
    label = f"--overlay {path}"
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{label}: is a directory, not a TOML file")
    if not path.is_file():
        raise UserError(f"{label}: no such file")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{label}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{label}: TOML syntax error: {exc}") from None


def merged(base: dict, overlay: dict) -> dict:
    """base with overlay's keys set, a table of both merged key by key, at every depth (an
    overlay's [controller.model] mass_kg changes that key alone); neither is changed."""
    import copy

    out = dict(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _sets(table: dict, loc: tuple) -> bool:
    """Whether the raw table sets the key at loc (a path of keys) or a table above it."""
    for part in loc:
        if not isinstance(table, dict) or part not in table:
            return False
        table = table[part]
    return True


def parse_override(assignment: str) -> tuple[list[str], Any]:
    """`controller.k_x=2.0` -> (["controller", "k_x"], 2.0); the value is TOML, else text."""
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise UserError(f"--set {assignment!r}: expected KEY=VALUE, e.g. controller.k_x=2.0")
    if len(text.strip().splitlines()) > 1:  # TOML would read the lines after as more keys
        raise UserError(f"--set {assignment!r}: the value spans several lines; give one line")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    return key.split("."), value


def apply_overrides(raw: dict, assignments: list[str]) -> dict:
    """A copy of the raw scenario table with each KEY=VALUE set (dotted keys, tables created)."""
    import copy

    data = copy.deepcopy(raw)
    for assignment in assignments:
        path, value = parse_override(assignment)
        table = data
        for i, part in enumerate(path[:-1]):
            nxt = table.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise UserError(f"--set {assignment}: {'.'.join(path[: i + 1])} is not a table")
            table = nxt
        table[path[-1]] = value
    return data


def _model_at(loc: tuple) -> tuple[type[BaseModel] | None, tuple]:
    """The schema table at a pydantic error location, and the location without union tags."""
    model: type[BaseModel] | None = Scenario
    clean: list = []
    parts = list(loc)
    while parts and model is not None:
        part = parts.pop(0)
        clean.append(part)
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return model, tuple(clean + parts)
        tags = UNION_KINDS.get(part) if len(clean) == 1 else None
        if tags is not None and parts and parts[0] in tags:
            model = tags[parts.pop(0)]
            continue
        ann = field.annotation
        candidates = [a for a in typing.get_args(ann) or (ann,)
                      if isinstance(a, type) and issubclass(a, BaseModel)]
        if not parts:
            return model, tuple(clean)
        model = candidates[0] if candidates else None
    return model, tuple(clean + parts)


def _describe(error: dict) -> tuple[str, str]:
    """(dotted key, problem) for one pydantic error."""
    model, loc = _model_at(tuple(error["loc"]))
    key = ".".join(str(p) for p in loc) or "(top level)"
    kind = error["type"]
    value = error.get("input")
    if kind == "extra_forbidden":
        name = str(loc[-1])
        known = list(model.model_fields) if model is not None else []
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (known keys: {', '.join(known)})"
        if len(loc) == 2 and loc[0] in UNION_KINDS and not close:
            hint += (f"; a new {loc[0]}.kind keeps the file's other {loc[0]} keys: replace the "
                     f"table, e.g. --set '{loc[0]}={{kind=\"...\"}}'")
        return key, f"unknown key{hint}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return f"{key}.kind", (
            f"{error.get('ctx', {}).get('tag', value)!r} is not one of "
            f"{', '.join(UNION_KINDS.get(str(loc[0]), {}))}"
        )
    if kind == "literal_error":
        return key, f"{value!r} is not one of {error['ctx']['expected']}"
    if kind in ("model_type", "dict_type"):
        return key, f"expected a table, got {value!r}"
    if kind == "missing":
        return key, "is required"
    if kind == "value_error":  # a rule's problem at a key, or a check across keys (no key)
        return (key if error["loc"] else ""), str(error["ctx"]["error"])
    return key, f"{error['msg'].replace('Input should be', 'should be')}, got {value!r}"


UNION_KINDS = {"trajectory": TRAJECTORY_KINDS, "controller": CONTROLLER_KINDS}
DEFAULT_KINDS = {"trajectory": "square", "controller": DEFAULT_CONTROLLER}


def validate(raw: dict, label: str, layers: list[tuple[dict, str]] | tuple = (),
             set_keys: list[list[str]] | tuple = (), folder: Path | None = None) -> Scenario:
    """Validate a raw table into a Scenario, or raise a one-line UserError naming `label`, or
    the label of the last of `layers` ((table, label): the --overlay fragments merged into raw,
    in order) that sets the key at fault, unless one of set_keys (the --set keys applied after
    them, each a list of parts) set it. `folder`: the scenario file's, which the file names in
    it are relative to (else the working folder)."""
    data = dict(raw)
    for table, default in DEFAULT_KINDS.items():
        if isinstance(data.get(table), dict) and "kind" not in data[table]:
            data[table] = {"kind": default, **data[table]}
    try:
        scenario = Scenario.model_validate(data, context={"scenario_dir": folder})
    except ValidationError as exc:
        error = exc.errors()[0]
        key, problem = _describe(error)
        loc = _model_at(tuple(error["loc"]))[1]
        if not any(tuple(k) == loc[:len(k)] for k in set_keys):
            label = next((own for table, own in reversed(layers) if loc and _sets(table, loc)),
                         label)
        raise UserError(f"{label}: {key}: {problem}" if key else f"{label}: {problem}") from None
    Setup.of(scenario, label).check_memory()  # every component's own checks run here
    return scenario


def load(source: str, overrides: list[str] | None = None,
         overlays: list[str | Path] | tuple = ()) -> tuple[Scenario, str]:
    """Load a built-in name or a TOML file, merge the --overlay files into it in order
    (`merged`), apply the --set overrides, validate everything."""
    raw, label = read_source(source)
    layers = []
    for path in overlays:
        table = read_overlay(path)
        raw = merged(raw, table)
        layers.append((table, f"--overlay {path}"))
    raw = apply_overrides(raw, overrides or [])
    folder = Path(label).resolve().parent if Path(label).is_file() else None
    set_keys = [parse_override(a)[0] for a in overrides or []]
    return validate(raw, label, layers, set_keys, folder), label
