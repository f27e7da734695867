"""`tune --vary-from DIR/report.json`: the controller's model varied per run as the
identification (`syntrack identify`) left it uncertain.

report.json's "fields" (identify/report.py) maps `controller.model.NAME` to {"value", "std",
"identified", ...}. Each identified field becomes a variation of `controller.model.NAME`: its
value plus its std times N(0, 1), truncated to the field's valid range (RobotParams' rule:
the plausible range of a positive quantity), drawn by the inverse CDF (one uniform a draw,
so a run's values are reproducible from its seed like every --vary). The fields fixed at
their prior do not vary. The plant keeps the scenario's [robot]: with the identified robot
there (`--overlay DIR/identified.toml`), each run is the identified robot driven by a
controller whose model is off by what the identification could not rule out.

The fields are drawn independently: the bootstrap's correlations between them (m and d share
the omega channel's m_c d) are not in report.json, so the spread of a combination can be
wider or narrower than the identification's; a draw that makes an impossible robot (two
wheels heavier than the whole) stops the tune with the run's values named.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from syntrack.constraints import RULE
from syntrack.errors import UserError
from syntrack.montecarlo.sampling import Variation, variable_keys
from syntrack.robot import RobotParams
from syntrack.scenario import Scenario

MODEL_PREFIX = "controller.model."
KIND = "truncated-normal"


@dataclass(frozen=True)
class TruncatedNormal(Variation):
    """nominal + sigma N(0, 1) conditioned on [low, high] (the inverse CDF of one uniform)."""

    def sample(self, rng: np.random.Generator) -> float:
        from scipy.special import ndtr, ndtri

        a = ndtr((self.low - self.nominal) / self.sigma)
        b = ndtr((self.high - self.nominal) / self.sigma)
        x = self.nominal + self.sigma * float(ndtri(a + rng.random() * (b - a)))
        return min(max(x, self.low), self.high)  # an end of [0, 1) maps to +-inf


def valid_range(name: str) -> tuple[float, float]:
    """[low, high] of a RobotParams field: its rule's plausible range (and bounds)."""
    rule = {f.name: f.metadata[RULE] for f in fields(RobotParams)}[name]
    low, high = rule.plausible if rule.plausible is not None else (-math.inf, math.inf)
    for bound in (rule.gt, rule.ge):
        if bound is not None:
            low = max(low, bound)
    if rule.le is not None:
        high = min(high, rule.le)
    return low, high


def _number(entry: dict, what: str, where: str) -> float:
    value = entry.get(what)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value):
        raise UserError(f"{where}: \"{what}\" should be a finite number, got {value!r}")
    return float(value)


def read_fields(path: Path) -> dict:
    """report.json's "fields" table; a missing or malformed report: one-line UserError."""
    where = f"--vary-from {path}"
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"{where}: no such file (give the report.json that `syntrack "
                        "identify --out DIR` wrote)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{where}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise UserError(f"{where}: not JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(data, dict) or not isinstance(data.get("fields"), dict):
        raise UserError(f"{where}: no \"fields\" table: not a report.json of `syntrack "
                        "identify`")
    return data["fields"]


def variations_from_report(path: Path | str, scenario: Scenario
                           ) -> tuple[list[TruncatedNormal], list[str]]:
    """The variations of the report's identified controller.model fields (see the module
    docstring), and notes (one sentence each): fields this scenario cannot vary, and where
    its [robot] is not the identified robot."""
    where = f"--vary-from {path}"
    table = read_fields(Path(path))
    if not hasattr(scenario.controller, "model"):
        raise UserError(f"{where}: the {scenario.controller.kind} controller has no model to "
                        "vary")
    keys = set(variable_keys(scenario))
    out, notes = [], []
    for key, entry in table.items():
        at = f"{where}: fields.{key}"
        if not isinstance(entry, dict):
            raise UserError(f"{at}: expected a table with value, std and identified")
        if entry.get("identified") is not True:
            if entry.get("identified") is not False:
                raise UserError(f"{at}: \"identified\" should be true or false, got "
                                f"{entry.get('identified')!r}")
            continue
        name = key.removeprefix(MODEL_PREFIX)
        if not key.startswith(MODEL_PREFIX) or key not in keys:
            notes.append(f"{key} is not a controller.model field this scenario can vary: "
                         "left as it is")
            continue
        value, std = _number(entry, "value", at), _number(entry, "std", at)
        low, high = valid_range(name)
        if not std > 0:
            raise UserError(f"{at}: \"std\" should be positive for an identified field, got "
                            f"{std!r}")
        if not low <= value <= high:
            raise UserError(f"{at}: the value {value:g} is outside the field's valid range "
                            f"{low:g} .. {high:g}")
        text = (f"{key}={KIND}:{value:.6g}+-{std:.3g} in [{low:g}, {high:g}] "
                f"(--vary-from {path})")
        out.append(TruncatedNormal(key, KIND, low=low, high=high, sigma=std, nominal=value,
                                   text=text))
        plant = float(getattr(scenario.robot, name))
        if abs(plant - value) > 3.0 * std:
            notes.append(f"robot.{name} is {plant:.6g} in the scenario, {value:.6g} "
                         f"identified: give --overlay {Path(path).parent / 'identified.toml'}"
                         " to simulate the identified robot")
    if not out:
        raise UserError(f"{where}: no field is identified: nothing to vary")
    return out, notes
