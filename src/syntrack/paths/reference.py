"""`PathReference`: the [trajectory] kind "path", a waypoint path time-parameterised under the
limits of the robot it was planned for.

Its fields carry those limits: `robot` (the parameters of eq. 9 and `max_wheel_torque_Nm`)
and `max_wheel_speed_rad_s`. A scenario fills them from [robot], [controller.model] and
[actuator] where the [trajectory] table leaves them out (scenario.schema), so a resolved
scenario file says which limits the path respects; a Python caller passes them.

The path is planned when the reference is built (paths.plan: about 0.1 s for 200 waypoints),
so a path that cannot be followed is refused before anything runs.
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from syntrack.constraints import FLAG, FRACTION, POSITIVE, POSITIVE_OR_INF, OneOf, ruled
from syntrack.errors import UserError
from syntrack.jet import Jet
from syntrack.robot import RobotParams
from syntrack.trajectories import Reference, UnicycleReference

CORNERS = OneOf(("smooth", "stop"))
FILE_COLUMNS = ("x_m", "y_m")  # required; t_s optional
TIME_COLUMN = "t_s"


def read_waypoints(path: Path) -> tuple[np.ndarray, float]:
    """Waypoints (shape (n, 2)) from a CSV file with a header naming x_m and y_m (and t_s,
    optionally), and the duration t_s spans (0 without t_s)."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"trajectory.file: cannot read {path}: "
                        f"{getattr(exc, 'strerror', None) or exc}") from None
    if not rows:
        raise UserError(f"trajectory.file: {path} is empty")
    header = [name.strip() for name in rows[0]]
    missing = [name for name in FILE_COLUMNS if name not in header]
    if missing:
        raise UserError(f"trajectory.file: {path} has no column {', '.join(missing)} "
                        f"(its header: {','.join(header)}; expected x_m,y_m and optionally t_s)")
    names = [*FILE_COLUMNS, *([TIME_COLUMN] if TIME_COLUMN in header else [])]
    index = [header.index(name) for name in names]
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        try:
            values.append([float(row[i]) for i in index])
        except (ValueError, IndexError):
            raise UserError(f"trajectory.file: {path} line {line}: expected numbers in "
                            f"{', '.join(names)}, got {','.join(row)!r}") from None
    table = np.array(values, dtype=float).reshape(-1, len(names))
    duration = 0.0
    if len(names) == 3 and len(table):
        t = table[:, 2]
        if not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
            raise UserError(f"trajectory.file: {path}: t_s must increase from row to row")
        duration = float(t[-1] - t[0])
    return table[:, :2], duration


@functools.lru_cache(maxsize=16)
def planned_path(waypoints: tuple, loop: bool, corners: str, tolerance_m: float, limits,
             window_s: float, min_duration_s: float):
    """paths.plan.plan_path, once per path and limits: a scenario's reference is built when
    it is validated and again by the command that runs it."""
    from syntrack.paths import geometry, plan

    checked = geometry.check_waypoints(np.array(waypoints, dtype=float), loop)
    return plan.plan_path(checked, loop, corners, tolerance_m, limits, window_s,
                          min_duration_s)


@dataclass(frozen=True)
class PathReference(Reference):
    """A path through waypoints, time-parameterised under the robot's limits (docs/paths.md).

    `waypoints_m`: ((x, y), ...) [m], or `file`: a CSV with columns x_m, y_m (and t_s: the
    path, or a loop's lap, then takes at least the time it spans). `corners`: "smooth" (a C^4
    curve within `corner_tolerance_m` of every waypoint) or "stop" (straight legs, a stop and
    a turn on the spot at each waypoint). The limits: `max_speed_m_s`, `max_accel_m_s2`
    (tangential), `max_lateral_accel_m_s2`, `max_wheel_speed_rad_s`, and the feedforward
    torque of eq. 9 within `feedforward_torque_fraction` of `robot.max_wheel_torque_Nm`;
    `smoothing_s`: the moving-average window of the speed profile (its jerk bound).
    """

    waypoints_m: tuple = ()
    file: str = ""
    loop: bool = ruled(False, FLAG)
    corners: str = ruled("smooth", CORNERS)
    corner_tolerance_m: float = ruled(0.1, POSITIVE.within(1e-4, 1e3, "m"))
    max_speed_m_s: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-3, 1e3, "m/s"))
    max_accel_m_s2: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-3, 1e4, "m/s^2"))
    max_lateral_accel_m_s2: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-3, 1e4, "m/s^2"))
    max_wheel_speed_rad_s: float = ruled(math.inf, POSITIVE_OR_INF.within(1e-3, 1e5, "rad/s"))
    feedforward_torque_fraction: float = ruled(0.8, FRACTION.within(0.05, 1, ""))
    smoothing_s: float = ruled(0.1, POSITIVE.within(1e-3, 10, "s"))
    robot: RobotParams = field(default_factory=RobotParams)
    kind: str = field(default="path", init=False, repr=False)

    def __post_init__(self):
        super().__post_init__()
        robot = self.robot
        if not isinstance(robot, RobotParams):  # a scenario table (pydantic) or a mapping
            robot = RobotParams(**(robot.model_dump() if hasattr(robot, "model_dump")
                                   else dict(robot)))
        object.__setattr__(self, "robot", robot)
        points, duration = self._points()
        waypoints = tuple(map(tuple, points.tolist()))
        object.__setattr__(self, "waypoints_m", waypoints)  # a file's too: its hash and ==
        from syntrack.paths.limits import PathLimits

        limits = PathLimits(robot, self.max_speed_m_s, self.max_accel_m_s2,
                            self.max_lateral_accel_m_s2, self.max_wheel_speed_rad_s,
                            self.feedforward_torque_fraction)
        object.__setattr__(self, "_plan", planned_path(
            waypoints, self.loop, self.corners, self.corner_tolerance_m, limits,
            self.smoothing_s, duration))

    def _points(self) -> tuple[np.ndarray, float]:
        if self.file:
            points, duration = read_waypoints(Path(self.file))
            if len(self.waypoints_m) and not np.array_equal(points, self.waypoints_m):
                raise UserError("trajectory: give waypoints_m or file, not both")
            return points, duration
        if not len(self.waypoints_m):
            raise UserError("trajectory: a path needs waypoints_m = [[x, y], ...] or "
                            "file = \"path.csv\"")
        try:
            points = np.array(self.waypoints_m, dtype=float)
        except (TypeError, ValueError):
            raise UserError("trajectory.waypoints_m: expected a list of [x, y] pairs") from None
        if points.ndim != 2 or points.shape[1] != 2:
            raise UserError("trajectory.waypoints_m: expected a list of [x, y] pairs")
        return points, 0.0

    @property
    def plan(self):
        """The planned path (paths.plan.PathPlan): its time law, limits and geometry."""
        return self._plan

    def position(self, t: Jet) -> tuple[Jet, Jet]:
        return self._plan.position(t)

    def evaluate(self, t_s, theta_start_rad: float = 0.0) -> UnicycleReference:
        return self._plan.evaluate(np.atleast_1d(np.asarray(t_s, dtype=float)),
                                   theta_start_rad)

    def to_dict(self) -> dict:
        out = {"kind": self.kind}
        for f in fields(self):
            if f.init:
                out[f.name] = getattr(self, f.name)
        out["waypoints_m"] = [] if self.file else [list(p) for p in self.waypoints_m]
        out["robot"] = self.robot.to_dict()
        return out
