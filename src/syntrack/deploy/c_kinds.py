"""The C library's per-kind tables, derived from the simulator's declaration: which kinds have a
C port and their codes (deploy/config.py's kind_names()), each kind's `syn_config_t` gain members
(`packed_fields` of the kind's default `build().pack()`: inner_gains() and what it unpacks), their
types (integer_fields()), rules and defaults, and the combinations a kind refuses.

The rule of a member comes from the kind's class field of the same name (registry.gain's rule
POSITIVE, with its plausible range where one is declared, constraints.FLAG, or a OneOf choice,
which becomes a C enum coded by the choice's position); a member with no such field (a gain the
kind's pack derives, PI's kp_v, the integral kinds' lambda_v_rad_s) is positive and finite, as
its derivation from positive gains makes it.
A flag the kind's class refuses to be off with `derivative = "finite-difference"` (PI's
feedforward) is a combination rule: syn_init refuses it too.

The shared members' rules (`ranges()`, c_ranges.py): dt_s, k_x .. k_theta, the model terms,
the shaping bounds, the torque limit and syn_model_from_robot's physical parameters, each
positive within the plausible range the simulator declares for it.

c_tables.py writes these into c/include/syntrack_kinds.h; binding.py builds its ctypes structs
from them and header.py its enum names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from syntrack.constraints import FLAG, POSITIVE, RULE, OneOf, ruled_fields
from syntrack.controllers import registry
from syntrack.controllers.registry import UNIT
from syntrack.deploy.c_ranges import positive_range
from syntrack.deploy.config import (
    DERIVATIVE_NAMES,
    c_number,
    integer_fields,
    kind_names,
    packed_fields,
)
from syntrack.errors import UserError

COMMON_GROUPS = ("model", "shaping")  # syn_config_t's structs every kind shares (hand-written)
KIND_PREFIX = "SYN_KIND_"
FINITE_DIFFERENCE = "finite-difference"  # cascade.DERIVATIVE's choice the combination rules test


@dataclass(frozen=True)
class CEnum:
    """A C enum for a OneOf member: `names[code]` is the enumerator of `options[code]`."""

    type_name: str  # "syn_attractor_t"
    names: tuple[str, ...]  # "SYN_ATTRACTOR_TANH", ...
    options: tuple[str, ...]  # the Python choices, "tanh", ...

    @property
    def valid_macro(self) -> str:
        """The name of the header's macro that tests a code: SYN_ATTRACTOR_VALID(x)."""
        return self.type_name[:-2].upper() + "_VALID"


@dataclass(frozen=True)
class CGain:
    """One gain member of syn_config_t: `group.name` ("pi.kp_v"), the C type, the check syn_init
    applies ("positive", "flag" or "choice": an enum's code), its unit ("" when derived), the
    default (each kind's default build, packed), its enum (OneOf members) and the bounds of the
    check: a positive gain's plausible range (0, inf where none is declared), a flag's 0 .. 1, an
    enum's codes."""

    group: str
    name: str
    is_int: bool
    check: str
    unit: str
    default: float
    enum: CEnum | None = None
    low: float = 0.0
    high: float = math.inf

    @property
    def path(self) -> str:
        return f"{self.group}.{self.name}"

    @property
    def status(self) -> str:
        """Its syn_status_t: SYN_BAD_<GROUP>_<NAME>."""
        return f"SYN_BAD_{self.group}_{self.name}".upper()

    @property
    def default_c(self) -> str:
        """The default as a C expression at the library's precision."""
        if self.enum is not None:
            return self.enum.names[int(self.default)]
        if self.is_int:
            return str(int(self.default))
        return f"SYN_LITERAL({c_number(self.default)})"


@dataclass(frozen=True)
class FiniteDifferenceRule:
    """A flag a kind needs set with finite differences (the class refuses it off)."""

    kind_enum: str
    gain: CGain

    @property
    def status(self) -> str:
        return f"SYN_BAD_{self.gain.group}_FINITE_DIFFERENCE_WITHOUT_{self.gain.name}".upper()

    @property
    def message(self) -> str:
        return f"derivative: finite differences with {self.gain.path} = 0"


@dataclass(frozen=True)
class CKind:
    """A kind with a C port: its code, enumerator, registry name and doc, and its gains in the
    order syn_init checks them."""

    code: int
    enum_name: str
    name: str
    doc: str
    gains: tuple[CGain, ...]
    rules: tuple[FiniteDifferenceRule, ...]

    @property
    def short_name(self) -> str:
        """The enumerator without SYN_KIND_, lower case: "pi", "synergetic_integral"."""
        return self.enum_name.removeprefix(KIND_PREFIX).lower()


@dataclass(frozen=True)
class CTables:
    kinds: tuple[CKind, ...]  # by code
    groups: dict[str, tuple[CGain, ...]]  # gain structs in syn_config_t's order, their members
    enums: tuple[CEnum, ...]

    def kinds_of(self, group: str) -> list[CKind]:
        return [k for k in self.kinds if any(g.group == group for g in k.gains)]

    def kinds_with(self, gain: CGain) -> list[CKind]:
        return [k for k in self.kinds if gain in k.gains]


def _record(code: int) -> registry.ControllerKind:
    """The registered kind of a code that fixes nothing (cascade-synergetic, not -fd)."""
    found = [k for k in registry.kinds() if k.code == code]
    plain = [k for k in found if not k.fixed]
    if not plain:
        raise ValueError(f"c_kinds: code {code} has no registered kind "
                         "that fixes no field")
    return plain[0]


def _enum(name: str, rule: OneOf) -> CEnum:
    tokens = [option.upper().replace("-", "_") for option in rule.options]
    return CEnum(f"syn_{name}_t", tuple(f"SYN_{name.upper()}_{t}" for t in tokens),
                 tuple(rule.options))


def _gain(kind: registry.ControllerKind, path: str, default: float,
          integers: set[str]) -> CGain:
    group, name = path.split(".")
    field = {f.name: f for f in ruled_fields(kind.cls)}.get(name)
    rule = field.metadata[RULE] if field is not None else None
    unit = field.metadata.get(UNIT, "") if field is not None else ""
    where = f"c_kinds: {kind.name}'s C member {path}"
    if path in integers:
        if rule == FLAG:
            return CGain(group, name, True, "flag", "", default, None, 0, 1)
        if isinstance(rule, OneOf):
            enum = _enum(name, rule)
            return CGain(group, name, True, "choice", "", default, enum, 0, len(enum.names) - 1)
        raise ValueError(f"{where} is an integer with no FLAG or OneOf field {name!r} to say "
                         "which values are valid")
    low, high, inf_ok = positive_range(rule if rule is not None else POSITIVE, where)
    if inf_ok:
        raise ValueError(f"{where}: a gain of inf has no C check (syn_config.c's positive "
                         "refuses inf)")
    if not (math.isfinite(default) and low <= default <= high and default > 0):
        raise ValueError(f"{where}: the default {default!r} is not positive and finite")
    return CGain(group, name, False, "positive", unit, default, None, low, high)


def _refuses(kind: registry.ControllerKind, **values) -> bool:
    try:
        kind.build(**values)
    except UserError:
        return True
    return False


def _finite_difference_rules(kind, enum_name: str, gains) -> tuple[FiniteDifferenceRule, ...]:
    """The flags the kind's class refuses off with finite differences (and accepts off
    otherwise)."""
    if "derivative" not in {f.name for f in fields(kind.cls)} or _refuses(
            kind, derivative=FINITE_DIFFERENCE):
        return ()
    return tuple(FiniteDifferenceRule(enum_name, g) for g in gains
                 if g.check == "flag" and _refuses(kind, derivative=FINITE_DIFFERENCE,
                                                   **{g.name: False})
                 and not _refuses(kind, **{g.name: False}))


def _kind(code: int, enum_name: str) -> CKind:
    kind = _record(code)
    packed = packed_fields(code, kind.build().pack(), 1.0, math.inf)
    integers = integer_fields()
    gains = tuple(_gain(kind, path, value, integers) for path, value in packed.items()
                  if "." in path and path.split(".")[0] not in COMMON_GROUPS)
    return CKind(code, enum_name, kind.name, kind.doc, gains,
                 _finite_difference_rules(kind, enum_name, gains))


def tables() -> CTables:
    """The tables of every kind with a C port (kind_names()), from the registry as it is now."""
    kinds = tuple(_kind(code, name) for code, name in sorted(kind_names().items()))
    members: dict[str, dict[str, CGain]] = {}
    for kind in kinds:
        for gain in kind.gains:
            seen = members.setdefault(gain.group, {}).setdefault(gain.name, gain)
            if seen != gain:
                raise ValueError(f"c_kinds: {gain.path} is shared by kinds that declare it "
                                 f"differently ({seen} and {gain} in {kind.name})")
    groups = {group: tuple(m.values()) for group, m in members.items()}
    order = [g for gains in groups.values() for g in gains]
    for kind in kinds:  # syn_init checks the gains in this order, each for the kinds it has
        if [g for g in order if g in kind.gains] != list(kind.gains):
            raise ValueError(f"c_kinds: {kind.name}'s gains are not in the order of the gain "
                             "structs' members (syn_init checks them in that order)")
    enums = tuple(dict.fromkeys(g.enum for k in kinds for g in k.gains if g.enum is not None))
    return CTables(kinds, groups, enums)


def enum_names(t: CTables) -> dict[str, dict[int, str]]:
    """For each integer member of syn_config_t that holds an enum's code, the enumerator of each
    code ("kind", "derivative", and each OneOf gain such as "synergetic_integral.attractor")."""
    out = {"kind": {k.code: k.enum_name for k in t.kinds},
           "derivative": dict(enumerate(DERIVATIVE_NAMES))}
    for gains in t.groups.values():
        for g in gains:
            if g.enum is not None:
                out[g.path] = dict(enumerate(g.enum.names))
    return out
