"""A path received by the controller node (nav_msgs/Path on interface.PATH), as the reference
it follows from then on (docs/ros2.md, "Following a path").

`received_reference` turns the path's poses (their x, y in the odometry frame; orientations
and stamps are not read) into a PathReference planned with the scenario's path settings (its
[trajectory] of kind "path": corners, tolerance, limits, robot), open (loop = false):

- from the robot's position: a path that starts within corner_tolerance_m of the robot starts
  at the robot instead (its first point moved there); one that starts farther, but within
  path_max_start_gap_m, gets the robot's position prepended (a first leg to the path); one
  that starts farther still is refused;
- from rest: the planner's profiles start at rest, so a robot moving when the path arrives
  sees its reference speed drop to 0 and ramp up again along the new path;
- its time restarts at 0 at the next control period: `PathFollowing.row_of(k)` is row
  k - start_k of the path's table (deploy/reference_table.table_of: to its end, at rest
  there), held at its last row after the end, whatever the scenario's duration_s.

A path that cannot be planned (fewer than two distinct points, two identical points in a row,
a corner sharper than the smooth corners allow, a scenario whose reference is not a path) is a
one-line UserError: the node logs it and keeps the reference it had.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from syntrack.deploy.reference_table import table_of
from syntrack.errors import UserError
from syntrack.paths.reference import PathReference


def received_reference(template, points_m, robot_xy_m, max_start_gap_m: float) -> PathReference:
    """The PathReference of a received path: points_m (n, 2) [m], the robot's position (x, y)
    [m] or None (no odometry yet: the path as it is), planned like the template (the
    scenario's reference: a PathReference) but open."""
    if not isinstance(template, PathReference):
        raise UserError(f"the scenario's [trajectory] is kind = {template.kind!r}, not "
                        "\"path\": its corners and limits would plan a received path")
    points = np.asarray(points_m, dtype=float).reshape(-1, 2)
    if not len(points):
        raise UserError("the path has no poses")
    if robot_xy_m is not None:
        robot = np.asarray(robot_xy_m, dtype=float)
        gap = float(np.hypot(*(points[0] - robot)))
        if not gap <= max_start_gap_m:
            raise UserError(f"the path starts {gap:.3g} m from the robot, more than "
                            f"path_max_start_gap_m = {max_start_gap_m:g} m")
        if gap <= template.corner_tolerance_m:
            points = np.vstack([robot, points[1:]])
        else:
            points = np.vstack([robot, points])
    return dataclasses.replace(template, waypoints_m=tuple(map(tuple, points.tolist())),
                               file="", loop=False)


@dataclasses.dataclass
class PathFollowing:
    """A received path's reference, its rows at the control period (shape (n, N_REF), at rest
    from the last) and the step its time 0 falls on (None until the next control period)."""

    reference: PathReference
    rows: np.ndarray
    start_k: int | None = None

    @classmethod
    def of(cls, reference: PathReference, dt_s: float) -> PathFollowing:
        return cls(reference, table_of(reference, dt_s, 0).samples)

    @property
    def duration_s(self) -> float:
        """The path's time to its end [s]."""
        return float(self.reference.plan.law.end_s)

    def row_of(self, k: int) -> int:
        """The row of step k (k >= start_k; start_k set)."""
        return min(k - self.start_k, len(self.rows) - 1)


def path_points(poses) -> np.ndarray:
    """(n, 2) [m]: the x, y of a nav_msgs/Path's poses (geometry_msgs/PoseStamped)."""
    return np.array([[p.pose.position.x, p.pose.position.y] for p in poses],
                    dtype=float).reshape(-1, 2)

