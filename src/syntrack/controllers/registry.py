"""The controller registry: one record per controller kind, declared in the controller's module.

A record names the kind (and its aliases), its integer code in the compiled dispatch, its class
and what a kind fixes on that class (`cascade-synergetic-fd` is `CascadeSynergetic` with
`derivative = "finite-difference"`). Its gains are read from the class: every field declared
with `gain(default, unit, scale)` (a `constraints.ruled` field that adds a unit and a scale),
so the default and the valid range stay declared once, next to the field. Its packed
inner-loop gains are the class's `inner_gains` (an `InnerGains`): the slot names in packing
order and, where the C library implements the kind, its syn_kind_t name and the syn_config_t
members the slots fill. `pack()` places each gain by its slot name
(`cascade.pack_controller`), the kernels' dispatch reads it through a column constant derived
from the same declaration (`InnerGains.column`), and deploy/config.py derives the C names.

The scenario schema and its list of kinds, `compare`'s set, the CLI help, the docs' controller
tables, the C configuration and the test suite read the registry. Adding a controller (numba
only) touches three files: its module (class with `gain(...)` fields and `inner_gains`, its
kernel and kind code, `register(...)`), one branch in dispatch.py (which imports the module,
and so registers it) and its tests; tests/test_registry.py's worked example shows what works
before the branch exists. The registry imports no controller: the package's __init__.py
imports dispatch.py and every controller module, and Python runs it before any module of the
package, so every kind is registered before a caller can reach this module.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from syntrack.constraints import POSITIVE, RULE, Number, Rule, ruled_fields
from syntrack.controllers.layout import C_G0, N_INNER_GAINS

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
    default: float  # an int where the rule is an integer one
    low: float
    high: float
    scale: str
    rule: Number

    def valid(self, value) -> bool:
        return self.rule.problem(value) is None


@dataclass(frozen=True)
class PackedOptions:
    """One inner-gain slot that packs several integer C members into one number.

    slot: its name among InnerGains.slots (the last); members: the members of the kind's
    c_struct it stands for, in the order `unpack` gives their values; unpack: packed value ->
    one value per member (the decoder the kind's kernel calls too)."""

    slot: str
    members: tuple[str, ...]
    unpack: Callable[[float], tuple]


@dataclass(frozen=True)
class InnerGains:
    """A kind's packed inner-loop gains: the slots C_G0, C_G0 + 1, ... (layout.py) in order,
    and where each lives in the C library's syn_config_t.

    slots: the slot names in packing order, at most N_INNER_GAINS (pack_controller's keywords;
    each slot's C member is c_struct.slot). c_kind: the kind's syn_kind_t enumerator
    ("SYN_KIND_PI"); None for a kind the C library does not implement. c_struct: the
    syn_config_t member struct holding the slots ("pi": slot kp_v is pi.kp_v); None for a kind
    with no slots or no C port. integers: the slots holding an integer (a flag: an int member
    in C). options: the last slot, where it packs several integer members (PackedOptions).
    """

    slots: tuple[str, ...] = ()
    c_kind: str | None = None
    c_struct: str | None = None
    integers: tuple[str, ...] = ()
    options: PackedOptions | None = None

    def __post_init__(self):
        problems = []
        if len(set(self.slots)) != len(self.slots) or len(self.slots) > N_INNER_GAINS:
            problems.append(f"slots {self.slots} must be distinct, at most {N_INNER_GAINS}")
        if not set(self.integers) <= set(self.slots):
            problems.append(f"integers {self.integers} must be slots")
        if self.options is not None and (self.slots[-1:] != (self.options.slot,)
                                         or self.options.slot in self.integers):
            problems.append(f"the options slot {self.options.slot!r} must be the last slot, "
                            "not an integer one (its members are)")
        if (self.c_struct is not None) != (self.c_kind is not None and bool(self.slots)):
            problems.append("c_struct names the struct of a C port's slots: set it exactly "
                            "where c_kind is set and there are slots")
        if problems:
            raise ValueError("InnerGains: " + "; ".join(problems))

    def column(self, slot: str) -> int:
        """The packed column (layout.py) of a slot, C_G0 + its index."""
        if slot not in self.slots:
            raise ValueError(f"{slot!r} is not one of the slots {self.slots}")
        return C_G0 + self.slots.index(slot)

    def place(self, values: Mapping[str, float]) -> tuple[float, ...]:
        """The slots' values in packing order from a value per slot name; refuses a missing
        or an extra name."""
        missing = [n for n in self.slots if n not in values]
        extra = [n for n in values if n not in self.slots]
        if missing or extra:
            raise ValueError(f"inner gains {self.slots}: missing {missing}, not slots {extra}")
        return tuple(float(values[n]) for n in self.slots)

    @property
    def c_members(self) -> tuple[str, ...]:
        """syn_config_t's members of the plain slots, in slot order (the options slot, last,
        is unpacked into `options.members`); () for a kind without a C port."""
        if self.c_struct is None:
            return ()
        plain = self.slots[:-1] if self.options is not None else self.slots
        return tuple(f"{self.c_struct}.{n}" for n in plain)

    @property
    def c_integers(self) -> tuple[str, ...]:
        """syn_config_t's int members among this kind's: the integer slots' and the options'."""
        if self.c_struct is None:
            return ()
        packed = self.options.members if self.options is not None else ()
        return tuple(f"{self.c_struct}.{n}" for n in (*self.integers, *packed))

    def c_fields(self, row) -> dict[str, float]:
        """syn_config_t's members of the slots and their values, from a packed controller
        row, shape (N_CTRL_PARAMS,)."""
        out = {m: float(row[C_G0 + j]) for j, m in enumerate(self.c_members)}
        if self.options is not None:
            values = self.options.unpack(float(row[self.column(self.options.slot)]))
            out |= {f"{self.c_struct}.{m}": float(v)
                    for m, v in zip(self.options.members, values, strict=True)}
        return out


@dataclass(frozen=True, eq=False)  # compared and hashed by identity
class ControllerKind:
    """A registered controller kind.

    name: the scenario's `controller.kind`; aliases: other names for the same kind (their
    schema table is the same). code: the dispatch's integer code (the class's `kind`). cls: the
    controller class, built by field name. fixed: field values the kind fixes (not keys of its
    table). compare_name: the name `compare` lists it under (None: not in compare's default
    set); compare_rank orders that set. doc: one line for the schema and the help.
    python_period: None for a kind the compiled dispatch runs (controllers/dispatch.py, the
    numba loop, its SIMD lanes); for a kind whose controller runs in Python each control
    period (cascade-nmpc: a CasADi solve), "module:function", the factory of its controller
    side, imported only when such a run starts (syntrack.nmpc.loop). Such a kind has no
    dispatch branch (its code gives NaN torques there) and no C port (`in_c_library`).
    """

    name: str
    code: int
    cls: type
    doc: str
    aliases: tuple[str, ...] = ()
    fixed: dict = field(default_factory=dict)
    compare_name: str | None = None
    compare_rank: int = 100
    python_period: str | None = None

    @property
    def in_fast_loop(self) -> bool:
        """Whether the compiled loop (numba, and where lanes.covers says so its SIMD lanes)
        runs the kind; False for a kind stepped from Python (`python_period`)."""
        return self.python_period is None

    @property
    def in_c_library(self) -> bool:
        """Whether the C library implements the kind (its InnerGains names a syn_kind_t)."""
        return self.inner_gains.c_kind is not None

    @property
    def names(self) -> tuple[str, ...]:
        return (self.name, *self.aliases)

    @property
    def produces_torque(self) -> bool:
        return bool(self.cls.produces_torque)

    @property
    def inner_gains(self) -> InnerGains:
        """The class's packed inner-gain declaration (kinds of one class share it)."""
        return self.cls.inner_gains

    @property
    def gains(self) -> tuple[Gain, ...]:
        """The class's gains, in declaration order, less those the kind fixes."""
        out = []
        for f in ruled_fields(self.cls):
            if UNIT not in f.metadata or f.name in self.fixed:
                continue
            rule = f.metadata[RULE]
            low = rule.gt if rule.gt is not None else rule.ge
            default = int(f.default) if rule.integer else float(f.default)  # nodes: an int
            out.append(Gain(f.name, f.metadata[UNIT], default,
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
    from the class's `kind`, a gain without a unit (each gain says its unit and scale), a
    class without its `inner_gains` declaration and a kind stepped from Python that claims a
    C port."""
    for name in kind.names:
        if name in _KINDS:
            raise ValueError(f"controller kind {name!r} is registered twice")
    if getattr(kind.cls, "kind", None) != kind.code:
        raise ValueError(f"{kind.name}: the class {kind.cls.__name__} has kind "
                         f"{getattr(kind.cls, 'kind', None)!r}, not the code {kind.code}")
    for other in _KINDS.values():
        if other.code == kind.code and other.cls is not kind.cls:
            raise ValueError(f"{kind.name}: code {kind.code} is {other.name}'s")
    for f in ruled_fields(kind.cls):
        if isinstance(f.metadata[RULE], Number) and UNIT not in f.metadata:
            raise ValueError(f"{kind.name}: {f.name} is a number without a unit: declare it "
                             "with registry.gain(default, unit, scale)")
    if not isinstance(getattr(kind.cls, "inner_gains", None), InnerGains):
        raise ValueError(f"{kind.name}: the class {kind.cls.__name__} declares no inner_gains: "
                         "give it inner_gains = registry.InnerGains(slots, ...)")
    if kind.python_period is not None and (kind.in_c_library or ":" not in kind.python_period):
        raise ValueError(f"{kind.name}: a kind stepped from Python names its period factory "
                         "'module:function' and has no C port (c_kind None)")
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


def stepped_from_python(code: int) -> bool:
    """Whether kind code `code` runs in Python each period (a kind's python_period), so that
    the compiled loop must not run it (batch_routes' "python-controller" route)."""
    return any(not k.in_fast_loop for k in kinds() if k.code == code)


def compared() -> list[str]:
    """compare's default set, in its order: each kind's compare_name."""
    chosen = [k for k in kinds() if k.compare_name is not None]
    return [k.compare_name for k in sorted(chosen, key=lambda k: k.compare_rank)]
