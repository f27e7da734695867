"""Benchmark of a path's time parameterisation: the 200-point corridor loop of
examples/corridor-loop.csv, at 10 N m per wheel, 1.5 m/s and 1 m/s^2 lateral.

    .venv/bin/python bench/paths.py [--check]

Times `PathReference(...)`, which plans the path (its cache cleared first): the checks, the
quintic B-spline, toppra's time-optimal profile over three laps and its relief passes, the
smoothing and the slow-down checked every 1 ms over the first lap and one steady lap. Best
of several repeats, after a first one that loads scipy and toppra. The issue's bound: 1 s
(--check: exit 1 above it).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

BOUND_S = 1.0
CSV = Path(__file__).resolve().parents[1] / "examples" / "corridor-loop.csv"


def plan_seconds(repeats: int = 5) -> tuple[float, int, float]:
    """(best wall time [s], waypoints, lap time [s])."""
    from syntrack.paths.reference import PathReference, planned_path, read_waypoints
    from syntrack.robot import RobotParams

    points, _ = read_waypoints(CSV)
    waypoints = tuple(map(tuple, points.tolist()))

    def plan():
        planned_path.cache_clear()  # plan it, not find it planned
        return PathReference(waypoints_m=waypoints, loop=True, corner_tolerance_m=0.05,
                             max_speed_m_s=1.5, max_lateral_accel_m_s2=1.0,
                             robot=RobotParams(max_wheel_torque_Nm=10.0))

    ref = plan()  # loads scipy and toppra
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        plan()
        best = min(best, time.perf_counter() - t)
    return best, len(waypoints), ref.plan.law.lap_s


def main(argv: list[str]) -> int:
    seconds, n, lap = plan_seconds()
    print(f"parameterising a {n}-point loop: {seconds * 1e3:.0f} ms (bound {BOUND_S:g} s); "
          f"lap {lap:.2f} s")
    return 1 if "--check" in argv and seconds > BOUND_S else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
