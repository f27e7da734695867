"""The controller registry: one record per controller kind, declared in the controller's module.

A record names the kind (and its aliases), its integer code in the compiled dispatch, its class
and what a kind fixes on that class (`cascade-synergetic-fd` is `CascadeSynergetic` with
`derivative = "finite-difference"`). Its gains are read from the class: every field declared
with `gain(default, unit, scale)` (a `constraints.ruled` field that adds a unit and a scale),
so the default and the valid range stay declared once, next to the field.

The scenario schema and its list of kinds, `compare`'s set, the CLI help and the test suite
read the registry. Adding a controller: its module (class, kernel, `register(...)`), a branch in
dispatch.py (which imports the module, and so registers it) and its tests. The registry imports
no controller: the package's __init__.py imports dispatch.py and every controller module, and
Python runs it before any module of the package, so every kind is registered before a caller
can reach this module.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from syntrack.constraints import POSITIVE, RULE, Number, Rule, ruled_fields

UNIT = "syntrack.unit"  # dataclass-metadata keys of a gain's unit and scale
SCALE = "syntrack.scale"
SCALES = ("linear", "log")
GAIN = POSITIVE  # the usual gain rule: positive and finite


def gain(default: float, unit: str, scale: str = "log", rule: Rule = GAIN) -> Any:
    """A controller gain: a ruled dataclass field (default, rule) with its unit and its scale
    (how a tuner or a sweep should step it: "log" for positive gains, or "linear")."""
    if scale not in SCALES:
        raise ValueError(f"gain scale {scale!r} is not one of {', '.join(SCALES)}")
    return dataclasses.field(default=default, metadata={RULE: rule, UNIT: unit, SCALE: scale})


@dataclass(frozen=True)
class Gain:
    """One gain of a controller kind: its field name, unit, default, range and scale.

    `low`, `high` are the bounds of the field's rule (-inf, inf where none); `rule` says whether
    each is inclusive (`rule.problem(value)` is None for a valid value)."""

    name: str
    unit: str
    default: float
    low: float
    high: float
    scale: str
    rule: Number

    def valid(self, value) -> bool:
        return self.rule.problem(value) is None


@dataclass(frozen=True, eq=False)  # compared and hashed by identity
class ControllerKind:
    """A registered controller kind.

    name: the scenario's `controller.kind`; aliases: other names for the same kind (their
    schema table is the same). code: the dispatch's integer code (the class's `kind`). cls: the
    controller class, built by field name. fixed: field values the kind fixes (not keys of its
    table). compare_name: the name `compare` lists it under (None: not in compare's default
    set); compare_rank orders that set. doc: one line for the schema and the help.
    """

    name: str
    code: int
    cls: type
    doc: str
    aliases: tuple[str, ...] = ()
    fixed: dict = field(default_factory=dict)
    compare_name: str | None = None
    compare_rank: int = 100

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name, *self.aliases)

    @property
    def produces_torque(self) -> bool:
        return bool(self.cls.produces_torque)

    @property
    def gains(self) -> tuple[Gain, ...]:
        """The class's gains, in declaration order, less those the kind fixes."""
        out = []
        for f in ruled_fields(self.cls):
            if UNIT not in f.metadata or f.name in self.fixed:
                continue
            rule = f.metadata[RULE]
            low = rule.gt if rule.gt is not None else rule.ge
            out.append(Gain(f.name, f.metadata[UNIT], float(f.default),
                            -math.inf if low is None else float(low),
                            math.inf if rule.le is None else float(rule.le),
                            f.metadata[SCALE], rule))
        return tuple(out)

    @property
    def options(self) -> tuple[str, ...]:
        """The ruled fields of the kind's table: its gains and its other settings."""
        return tuple(f.name for f in ruled_fields(self.cls) if f.name not in self.fixed)

    def build(self, **values):
        """The controller, every field passed by name (the kind's fixed values added)."""
        return self.cls(**values, **self.fixed)


_KINDS: dict[str, ControllerKind] = {}  # by name and by alias, in registration order


def register(kind: ControllerKind) -> ControllerKind:
    """Add a kind; refuses a name already taken, a code another class has, a code that differs
    from the class's `kind`, and a gain without a unit (each gain says its unit and scale)."""
    for name in kind.names:
        if name in _KINDS:
            raise ValueError(f"controller kind {name!r} is registered twice")
    code_field = {f.name: f for f in dataclasses.fields(kind.cls)}.get("kind")
    if code_field is None or code_field.default != kind.code:
        raise ValueError(f"{kind.name}: the class {kind.cls.__name__} has kind "
                         f"{getattr(code_field, 'default', None)!r}, not the code {kind.code}")
    for other in _KINDS.values():
        if other.code == kind.code and other.cls is not kind.cls:
            raise ValueError(f"{kind.name}: code {kind.code} is {other.name}'s")
    for f in ruled_fields(kind.cls):
        if isinstance(f.metadata[RULE], Number) and UNIT not in f.metadata:
            raise ValueError(f"{kind.name}: {f.name} is a number without a unit: declare it "
                             "with registry.gain(default, unit, scale)")
    for name in kind.names:
        _KINDS[name] = kind
    return kind


def unregister(name: str) -> None:
    """Remove a kind and its aliases (for tests that register a kind of their own)."""
    kind = _KINDS[name]
    for n in kind.names:
        _KINDS.pop(n, None)


def kinds() -> list[ControllerKind]:
    """Every registered kind once: torque controllers by code, then the others."""
    seen = list(dict.fromkeys(_KINDS.values()))
    return sorted(seen, key=lambda k: (not k.produces_torque, k.code, seen.index(k)))


def names() -> list[str]:
    """Every accepted `controller.kind`, aliases after their kind."""
    return [n for k in kinds() for n in k.names]


def get(name: str) -> ControllerKind:
    return _KINDS[name]


def codes() -> dict[int, type]:
    """Each registered dispatch code and its class."""
    return {k.code: k.cls for k in kinds()}


def compared() -> list[str]:
    """compare's default set, in its order: each kind's compare_name."""
    chosen = [k for k in kinds() if k.compare_name is not None]
    return [k.compare_name for k in sorted(chosen, key=lambda k: k.compare_rank)]
