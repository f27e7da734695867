"""Waypoint paths as references: the [trajectory] kind "path" (docs/paths.md).

`reference` (PathReference: fields, file reading), `geometry` (waypoint checks, the smooth
quintic B-spline, the stop-and-turn legs), `limits` (the bounds and eq. 9's feedforward
torque), `topp` (toppra's time-optimal profile of a smooth path), `timing` (the raw profile,
its moving-average smoothing and the periodic law of a loop) and `plan` (all of it put
together, and the exact evaluation). Only `reference` is imported with syntrack's scenarios;
scipy and toppra load when a path is planned.
"""
