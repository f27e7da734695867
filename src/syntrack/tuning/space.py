"""The search space: tuned gains <-> CMA-ES coordinates.

Each tuned gain is mapped to [0, 1] in its registered scale (`registry.gain(..., scale)`):
log gains by log(g), linear gains by g, between the bounds of its search range. The range is
`--range NAME=LOW,HIGH` where given (inside the registry's range), else the registry's range;
an unbounded side of a log gain becomes start x/÷ DEFAULT_SPAN (a linear gain's unbounded side,
start -/+ DEFAULT_SPAN * max(|start|, 1)), clipped to the registry's range. CMA-ES searches the
unit box with pycma's bound handling, so every candidate it asks for lies in the range.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.fdlibm_exp import exp, log
from syntrack.name_lists import parse_names

DEFAULT_SPAN = 30.0  # an unbounded side of a search range: start x/÷ 30 (log) or -/+ 30 x |start|
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


@dataclass(frozen=True)
class TunedGain:
    """One tuned gain: its name, unit and scale, the search range [low, high] and the start
    value (the scenario's)."""

    name: str
    unit: str
    scale: str
    low: float
    high: float
    start: float

    def to_unit(self, value: float) -> float:
        """The gain's value as a coordinate in [0, 1] of its range."""
        if self.scale == "log":  # fdlibm's log and exp: the same bits on every CPU
            return (log(value) - log(self.low)) / (log(self.high) - log(self.low))
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        """The gain's value at coordinate u (clipped to [0, 1], so always in the range)."""
        u = min(1.0, max(0.0, float(u)))
        if self.scale == "log":
            value = exp(log(self.low) + u * (log(self.high) - log(self.low)))
        else:
            value = self.low + u * (self.high - self.low)
        return float(min(self.high, max(self.low, value)))  # rounding stays inside


@dataclass(frozen=True)
class SearchSpace:
    """The tuned gains of one controller kind, in order."""

    kind: str
    gains: tuple[TunedGain, ...]

    @property
    def names(self) -> list[str]:
        return [g.name for g in self.gains]

    def start_unit(self) -> np.ndarray:
        """The start gains as coordinates, shape (n_gains,)."""
        return np.array([g.to_unit(g.start) for g in self.gains])

    def values(self, x) -> dict[str, float]:
        """Coordinates (n_gains,) -> {gain name: value}."""
        return {g.name: g.from_unit(u) for g, u in zip(self.gains, x, strict=True)}

    def start_values(self) -> dict[str, float]:
        return {g.name: g.start for g in self.gains}


def parse_gain_names(text: str | None, kind: registry.ControllerKind) -> list[str]:
    """`--gains a,b,...` -> names, each a gain of the kind; None -> all of its gains."""
    known = [g.name for g in kind.gains]
    if text is None:
        return known

    def refusal(n: str) -> str | None:
        if n in known:
            return None
        close = difflib.get_close_matches(n, known, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        return f"is not a gain of {kind.name}{hint}; its gains are {', '.join(known)}"

    return parse_names(text, "--gains", "gains, e.g. k_x,T_v_s", "gain", refusal)


def parse_ranges(assignments: list[str], names: list[str]) -> dict[str, tuple[float, float]]:
    """`--range NAME=LOW,HIGH` (repeatable) -> {name: (low, high)}, each a tuned gain."""
    out = {}
    for text in assignments:
        name, sep, spec = text.partition("=")
        name = name.strip()
        m = re.fullmatch(rf"\s*({_NUMBER})\s*,\s*({_NUMBER})\s*", spec)
        if not sep or not m:
            raise UserError(f"--range {text}: expected NAME=LOW,HIGH, e.g. k_x=0.5,10")
        if name not in names:
            raise UserError(f"--range {text}: {name!r} is not a tuned gain (--gains: "
                            f"{', '.join(names)})")
        if name in out:
            raise UserError(f"--range {name}: given more than once")
        low, high = float(m.group(1)), float(m.group(2))
        if not (math.isfinite(low) and math.isfinite(high)):
            raise UserError(f"--range {text}: the bounds must be finite")
        if not low < high:
            raise UserError(f"--range {text}: the low bound {low:g} is not below the high "
                            f"bound {high:g}")
        out[name] = (low, high)
    return out


def _in_rule(gain: registry.Gain, value: float) -> bool:
    return gain.valid(value)


def search_space(kind: registry.ControllerKind, names: list[str],
                 ranges: dict[str, tuple[float, float]], start: dict[str, float]) -> SearchSpace:
    """The search space of `names` (gains of `kind`), `ranges` overriding the registry's,
    starting from `start` (the scenario's gains). Refuses a range outside the registry's and
    a start outside its range."""
    by_name = {g.name: g for g in kind.gains}
    out = []
    for name in names:
        g = by_name[name]
        s = float(start[name])
        if name in ranges:
            low, high = ranges[name]
            for bound in (low, high):
                if not _in_rule(g, bound):
                    raise UserError(f"--range {name}={low:g},{high:g}: {bound:g} is outside "
                                    f"{name}'s range in the registry ({g.rule.problem(bound)})")
        else:
            low, high = g.low, g.high
            if g.scale == "log":
                low = low if math.isfinite(low) and low > 0 else s / DEFAULT_SPAN
                high = high if math.isfinite(high) else s * DEFAULT_SPAN
            else:
                width = DEFAULT_SPAN * max(abs(s), 1.0)
                low = low if math.isfinite(low) and _in_rule(g, low) else s - width
                high = high if math.isfinite(high) and _in_rule(g, high) else s + width
            low, high = max(low, g.low), min(high, g.high)
        if g.scale == "log" and not low > 0:
            raise UserError(f"--range {name}: a log-scale gain needs a positive low bound")
        if not low <= s <= high:
            raise UserError(f"--range {name}={low:g},{high:g}: the scenario's {name} = {s:g} "
                            "(the start of the search) is outside it")
        out.append(TunedGain(name, g.unit, g.scale, float(low), float(high), s))
    return SearchSpace(kind.name, tuple(out))
