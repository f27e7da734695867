"""The plausible ranges syn_init and syn_model_from_robot check, from the simulator's declarations:
each real member of syn_config_t that every kind shares (dt_s, the kinematic gains, the model
terms, the shaping bounds, the output's torque limit) and each physical parameter of
syn_model_from_robot, with the rule of the Python field it stands for.

A rule here is `constraints.POSITIVE` or `POSITIVE_OR_INF`, with or without a plausible range
(`POSITIVE.within(1e-3, 1e5, "kg")`): in C, finite (or +inf where inf means no limit), > 0 and
within [low, high] (0 and inf where no range is declared); or `NON_NEGATIVE` (the wheel
friction, robot.FRICTION_FIELDS): 0, or as a positive one. The model terms the robot derives
(m_c = m - 2 m_w, M_v, M_w) get the image of the robot's box: the smallest and largest value over
its corners (each term is monotone in each parameter), with no floor where a corner gives 0 or
less (a lighter robot is still valid), so C refuses only what no robot in the simulator's ranges
can give.

c_tables.py writes them into c/include/syntrack_kinds.h (SYN_VALID_<MEMBER>(x), the robot's
SYN_ROBOT_CHECKS and SYN_ROBOT_STATUSES).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from syntrack.constraints import RULE, Number, ruled_fields
from syntrack.controllers.cascade import KinematicLaw
from syntrack.controllers.shaping import Shaping
from syntrack.deploy.config import MODEL_FIELDS, SHAPING_FIELDS
from syntrack.robot import FRICTION_FIELDS, PACKED_TERMS, RobotParams, pack_columns
from syntrack.run_options import DT_S


@dataclass(frozen=True)
class CRange:
    """A real value's rule in C: > 0, within [low, high], +inf allowed where `inf_ok`."""

    path: str  # the syn_config_t member ("dt_s", "model.chassis_mass_kg") or "robot.mass_kg"
    low: float
    high: float
    inf_ok: bool
    zero_ok: bool = False  # NON_NEGATIVE: 0 is valid too

    @property
    def name(self) -> str:
        """The last part of the path: the member's (or syn_model_from_robot parameter's) name."""
        return self.path.split(".")[-1]

    @property
    def upper(self) -> str:
        return self.path.upper().replace(".", "_")

    @property
    def check(self) -> str:
        """syn_config.c's test: within (finite), within_or_inf or within_or_zero."""
        if self.zero_ok:
            return "within_or_zero"
        return "within_or_inf" if self.inf_ok else "within"


def positive_range(rule, where: str) -> tuple[float, float, bool]:
    """(low, high, inf_ok) of a positive Number rule; ValueError for any other rule."""
    if not (isinstance(rule, Number) and rule.gt == 0 and rule.ge is None and rule.le is None
            and not rule.integer):
        raise ValueError(f"{where}: its rule {rule!r} has no C check (syn_config.c checks "
                         "positive values within a range); add one there and in c_ranges.py")
    low, high = rule.plausible if rule.plausible is not None else (0.0, math.inf)
    return float(low), float(high), not rule.finite


def non_negative_range(rule, where: str) -> CRange:
    """The CRange (path `where`) of a finite NON_NEGATIVE rule: 0, or > 0 within its
    plausible range."""
    if not (isinstance(rule, Number) and rule.ge == 0 and rule.gt is None and rule.le is None
            and rule.finite and not rule.integer):
        raise ValueError(f"{where}: its rule {rule!r} has no C check (syn_config.c's "
                         "within_or_zero takes finite values >= 0)")
    low, high = rule.plausible if rule.plausible is not None else (0.0, math.inf)
    return CRange(where, float(low), float(high), False, zero_ok=True)


def _of_fields(cls, prefix: str, names=None) -> list[CRange]:
    rules = {f.name: f.metadata[RULE] for f in ruled_fields(cls)}
    names = [n for n in rules if isinstance(rules[n], Number)] if names is None else names
    return [CRange(f"{prefix}{n}", *positive_range(rules[n], f"c_ranges: {prefix}{n}"))
            for n in names]


def robot_ranges() -> list[CRange]:
    """syn_model_from_robot's parameters ("robot.mass_kg", ...), RobotParams' field order:
    every field but the friction's (FRICTION_FIELDS, model members of their own, which it
    sets to 0)."""
    rules = {f.name: f.metadata[RULE] for f in ruled_fields(RobotParams)}
    return _of_fields(RobotParams, "robot.", [n for n in rules if n not in FRICTION_FIELDS])


def _model_ranges() -> list[CRange]:
    robot = {r.name: r for r in robot_ranges()}
    if tuple(MODEL_FIELDS) != tuple(PACKED_TERMS):
        raise ValueError("c_ranges: deploy/config.py's MODEL_FIELDS differ from robot.py's "
                         "PACKED_TERMS")
    corners = list(itertools.product(*[(r.low, r.high) for r in robot.values()]))
    columns = {name: np.array([c[i] for c in corners]) for i, name in enumerate(robot)}
    packed = pack_columns(RobotParams(), columns)
    rules = {f.name: f.metadata[RULE] for f in ruled_fields(RobotParams)}
    out = []
    for j, name in enumerate(MODEL_FIELDS):
        if name in FRICTION_FIELDS:
            out.append(non_negative_range(rules[name], f"model.{name}"))
            continue
        if name in robot:  # the parameter itself
            r = robot[name]
            out.append(CRange(f"model.{name}", r.low, r.high, r.inf_ok))
            continue
        low, high = float(packed[:, j].min()), float(packed[:, j].max())
        out.append(CRange(f"model.{name}", max(low, 0.0), high, False))
    return out


def ranges() -> list[CRange]:
    """The rule of each real syn_config_t member every kind shares, in syn_init's order."""
    dt = CRange("dt_s", *positive_range(DT_S, "c_ranges: dt_s"))
    limit = {r.name: r for r in robot_ranges()}["max_wheel_torque_Nm"]  # the plant robot's
    return [dt, *_of_fields(KinematicLaw, "", ["k_x", "k_y", "k_theta"]), *_model_ranges(),
            *_of_fields(Shaping, "shaping.", [n for n in SHAPING_FIELDS if n != "enabled"]),
            CRange("max_wheel_torque_Nm", limit.low, limit.high, limit.inf_ok)]
