"""The wheels of a bag's joint_states (sensor_msgs/msg/JointState) on a time grid: what
`syntrack identify` (bag_log.py) and `syntrack score` (score.py) read from them.

Each message gives the wheels' positions [rad] and velocities [rad/s] by joint name (the
wheel joints LEFT, RIGHT), timed by header.stamp; several messages of one stamp: the last
counts. They are interpolated linearly onto the grid (exact where the stamps coincide, as in
syntrack's bags; before the first stamp or after the last, the first or last value); the
angles are unwrapped first (a robot that wraps them to (-pi, pi]). A message without
velocities (or positions) for every joint it names leaves those signals out. Both wheels
count positive forward, as syntrack's simulated robot publishes them.
"""

from __future__ import annotations

import numpy as np

from syntrack.errors import UserError

ANGLES = ("phi_right_rad", "phi_left_rad")
SPEEDS = ("omega_wheel_right_rad_s", "omega_wheel_left_rad_s")


def stamp_ns(message) -> int:
    """A stamped message's header.stamp [ns]."""
    return int(message.header.stamp.sec) * 1_000_000_000 + int(message.header.stamp.nanosec)


def wheel_signals(joints: list, topic: str, wheel_joints: tuple[str, str],
                  grid_ns: np.ndarray) -> dict[str, np.ndarray]:
    """{ANGLES and SPEEDS names: (n,)} (right, left) at the stamps grid_ns (n,) [ns], of the
    joint_states messages `joints` [(received_ns, message)] of the topic `topic`, the wheel
    joints named `wheel_joints` (left, right); the angles or the speeds left out where a
    message lacks them. A message without the wheel joints, or stamps that go back: one
    UserError line."""
    rows_phi, rows_omega, stamps = [], [], []
    for _, m in joints:
        names = list(m.name)
        try:
            at = [names.index(j) for j in (wheel_joints[1], wheel_joints[0])]
        except ValueError:
            raise UserError(f"{topic} names no joints {', '.join(wheel_joints)} (it names "
                            f"{', '.join(names)}; give them with --wheel-joints LEFT,RIGHT)"
                            ) from None
        stamps.append(stamp_ns(m))
        position, velocity = list(m.position), list(m.velocity)
        rows_phi.append([position[i] for i in at] if len(position) == len(names) else None)
        rows_omega.append([velocity[i] for i in at] if len(velocity) == len(names) else None)
    stamps = np.array(stamps, dtype=np.int64)
    keep = np.concatenate([np.diff(stamps) > 0, [True]])  # a repeated stamp: the last counts
    if np.any(np.diff(stamps[keep]) <= 0):
        raise UserError(f"the {topic} stamps do not increase")
    out = {}
    grid = (grid_ns - grid_ns[0]).astype(float)
    t = (stamps[keep] - grid_ns[0]).astype(float)
    for rows, names in ((rows_phi, ANGLES), (rows_omega, SPEEDS)):
        kept = [row for row, k in zip(rows, keep, strict=True) if k]
        if any(row is None for row in kept):
            continue
        table = np.array(kept, dtype=float)
        if names is ANGLES:
            table = np.unwrap(table, axis=0)
        for j, name in enumerate(names):
            out[name] = np.interp(grid, t, table[:, j])
    return out
