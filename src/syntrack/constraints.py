"""Constraints on values, declared once, next to the field they constrain.

A component declares each field's rule in its dataclass metadata (`ruled(default, rule)`, or
`ruled_each(rule)` for a mapping of named values);
its `__post_init__` calls `check_fields`, and the scenario schema builds its pydantic fields
from the same rules (`syntrack.scenario`), so a Python caller and a scenario file get the same
message for the same bad value: `KEY: should be greater than 0, got -1.0`.

Rules: `Number` (bounds, finite or not, integer or not, and for a physical quantity its
plausible range with its unit: `POSITIVE.within(1e-3, 1e5, "kg")`), `OneOf` (a choice of
strings), `Flag` (a bool) and `PlainName` (a token safe as a file name). A rule's
`problem(value)` says what is wrong, or None; `check(key, value)` raises the one-line
`UserError` and returns the value normalised (float, int, str or bool). A value outside its
plausible range gets `robot.mass_kg: outside the plausible range 0.001 .. 1e5 kg, got 1e+308`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from syntrack.errors import UserError

RULE = "syntrack.rule"  # the dataclass-metadata key of a field's rule
EACH = "syntrack.rule_each"  # ... and of the rule on each value of a mapping field


def _fmt(bound: float) -> str:
    return f"{bound:g}"


def _fmt_range(bound: float) -> str:
    """A range's bound as a person writes it: 0.001, 250, 1e5, 1e-9."""
    if bound == 0 or 1e-3 <= abs(bound) < 1e4:
        return f"{bound:g}"
    mantissa, exponent = f"{bound:.5e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


class _Checked:
    """What every rule does with its `problem` and `normalise`."""

    def check(self, key: str, value: Any):
        """The value normalised; raises the one-line `UserError` naming `key` if it breaks
        the rule."""
        problem = self.problem(value)
        if problem is not None:
            raise UserError(f"{key}: {problem}")
        return self.normalise(value)


@dataclass(frozen=True)
class Number(_Checked):
    """A real number (or an integer) within bounds; NaN is always refused, inf unless allowed."""

    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    finite: bool = True
    integer: bool = False
    note: str = ""  # why the bounds are where they are, said with a bound's message
    # a physical quantity's plausible (low, high), inclusive, in `unit`: a finite value outside
    # it is a mistake (1e308 kg), refused with the range in the message; inf keeps `finite`
    plausible: tuple[float, float] | None = None
    unit: str = ""

    def within(self, low: float, high: float, unit: str) -> Number:
        """This rule with a plausible range [low, high] in `unit`."""
        return dataclasses.replace(self, plausible=(float(low), float(high)), unit=unit)

    def holds(self, values) -> np.ndarray:
        """Elementwise: whether each of an array of floats keeps the rule (types not checked)."""
        x = np.asarray(values, dtype=float)
        ok = ~np.isnan(x) & (np.isfinite(x) if self.finite else True)
        if self.gt is not None:
            ok &= x > self.gt
        if self.ge is not None:
            ok &= x >= self.ge
        if self.le is not None:
            ok &= x <= self.le
        if self.integer:
            ok &= x == np.round(x)
        if self.plausible is not None:
            low, high = self.plausible
            ok &= ~np.isfinite(x) | ((x >= low) & (x <= high))
        return ok

    def problem(self, value: Any) -> str | None:
        if self.integer:
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                return f"should be a valid integer, got {value!r}"
        elif isinstance(value, bool) or not isinstance(value, numbers.Real):
            return f"should be a valid number, got {value!r}"
        try:
            x = float(value)
        except OverflowError:
            x = math.copysign(math.inf, value)
        if self.finite and not math.isfinite(x):
            return f"should be a finite number, got {value!r}"
        note = f" ({self.note})" if self.note else ""
        if self.gt is not None and not x > self.gt:
            return f"should be greater than {_fmt(self.gt)}{note}, got {value!r}"
        if self.ge is not None and not x >= self.ge:
            return f"should be greater than or equal to {_fmt(self.ge)}{note}, got {value!r}"
        if self.le is not None and not x <= self.le:
            return f"should be less than or equal to {_fmt(self.le)}{note}, got {value!r}"
        if self.plausible is not None and math.isfinite(x):
            low, high = self.plausible
            if not low <= x <= high:
                unit = f" {self.unit}" if self.unit else ""
                return (f"outside the plausible range {_fmt_range(low)} .. {_fmt_range(high)}"
                        f"{unit}{note}, got {value!r}")
        return None

    def normalise(self, value: Any):
        return int(value) if self.integer else float(value)


@dataclass(frozen=True)
class OneOf(_Checked):
    """One of a few strings."""

    options: tuple[str, ...]

    def problem(self, value: Any) -> str | None:
        if not isinstance(value, str) or value not in self.options:
            return f"{value!r} is not one of {', '.join(self.options)}"
        return None

    def normalise(self, value: Any) -> str:
        return str(value)


@dataclass(frozen=True)
class Flag(_Checked):
    """A bool (true or false; not 0 or 1)."""

    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, bool) else f"should be a valid boolean, got {value!r}"

    def normalise(self, value: Any) -> bool:
        return bool(value)


@dataclass(frozen=True)
class PlainName(_Checked):
    """A plain token, safe as one file or folder name: 1 to `max_chars` ASCII letters, digits,
    '-', '_' and '.', not starting with '.' (so never '', '.', '..', hidden, or a path)."""

    max_chars: int
    used_for: str = ""  # what the name becomes, said with the message

    def problem(self, value: Any) -> str | None:
        if not isinstance(value, str):
            return f"should be a valid string, got {value!r}"
        why = f" ({self.used_for})" if self.used_for else ""
        if len(value) > self.max_chars:
            return (f"should be at most {self.max_chars} characters{why}, got {len(value)} "
                    f"characters")
        if re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9._-]*", value) is None:
            return (f"should be a plain name: letters, digits, '-', '_' and '.', not starting "
                    f"with '.'{why}, got {value!r}")
        return None

    def normalise(self, value: Any) -> str:
        return str(value)


Rule = Number | OneOf | Flag | PlainName

POSITIVE = Number(gt=0)  # > 0, finite
POSITIVE_OR_INF = Number(gt=0, finite=False)  # > 0; inf: no limit
NON_NEGATIVE = Number(ge=0)
FINITE = Number()
FRACTION = Number(gt=0, le=1)  # (0, 1]
FLAG = Flag()


def ruled(default: Any, rule: Rule) -> Any:
    """A dataclass field with a default and its rule (read by `check_fields` and the schema)."""
    return dataclasses.field(default=default, metadata={RULE: rule})


def ruled_each(rule: Rule) -> Any:
    """A dataclass field holding a mapping of names to values, each with `rule` (empty by
    default); the component checks the values itself, the schema reads the rule."""
    return dataclasses.field(default_factory=dict, metadata={EACH: rule})


def ruled_fields(component) -> list[dataclasses.Field]:
    """The fields of a component class that declare a rule, in declaration order."""
    return [f for f in dataclasses.fields(component) if RULE in f.metadata]


def check_fields(obj, table: str) -> None:
    """Check every ruled field of a (frozen) dataclass instance and store its normalised value;
    messages name `table.field`."""
    for f in ruled_fields(type(obj)):
        value = f.metadata[RULE].check(f"{table}.{f.name}", getattr(obj, f.name))
        object.__setattr__(obj, f.name, value)
