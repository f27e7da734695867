"""A recorded bag's messages as per-step series on the scenario's time grid t_k = k dt, what
`syntrack score` (score.py) replays through the simulator's stage after the controller.

The steps: t_k = stamp - start_s, k = round(t_k / dt) (interface.step_of); start_s is the
first odometry stamp unless given (a syntrack bag's: 0). Per step, from each topic (topic
names as given; bag.read_topics):

- odom (nav_msgs/Odometry, by header.stamp): x, y, the heading 2 atan2(z, w) unwrapped
  (interface.yaw_of, unwrapped), v = twist.linear.x, omega = twist.angular.z: the state as
  the controller saw it; the last message of a step counts; a step with none holds the
  previous state (counted in `held_odom`);
- joint_states (sensor_msgs/JointState, by header.stamp): the wheel speeds by joint name;
  without it, the speeds of v and omega (v +- l omega) / R with the plant's robot;
- syntrack/control (std_msgs/Float64MultiArray, by its t_s): the controller's Command
  (interface.CONTROL_FIELDS) and status; a step with none holds the previous one;
- without syntrack/control: the errors recomputed from the reference (controllers'
  pose_error), the commanded torques from the effort topic (in `wheel_order`, each message
  the step of the last odometry received before it, by the bag's receive times), the velocity
  command from cmd_vel (geometry_msgs/TwistStamped, by header.stamp), else NaN, and V NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from syntrack.errors import UserError
from syntrack.ros import interface as itf

# the columns of StepSeries.command: closed_loop.Command's fields, in its order
COMMAND_FIELDS = itf.CONTROL_FIELDS[1:-1]
CONTROL_STATUS = itf.CONTROL_FIELDS.index("status")


@dataclass
class StepSeries:
    """Steps k = 0 .. n - 1 of a bag: state (n, 5) x, y, theta, v, omega [m, m, rad, m/s,
    rad/s]; wheel_speeds (n, 2) right, left [rad/s]; command (n, 8) COMMAND_FIELDS; status (n,)
    the controller's status codes (interface.CONTROL_*; CONTROL_OK without syntrack/control);
    notes: what the bag lacked and how it was filled, one sentence each."""

    state: np.ndarray
    wheel_speeds: np.ndarray
    command: np.ndarray
    status: np.ndarray
    notes: list[str] = field(default_factory=list)


def _seconds(stamp) -> float:
    return itf.seconds_of(stamp.sec, stamp.nanosec)


def _steps_of(times_s, start_s: float, dt_s: float) -> np.ndarray:
    return np.array([itf.step_of(t - start_s, dt_s) for t in times_s], dtype=np.int64)


def _held(n: int, steps: np.ndarray, rows: np.ndarray, before: np.ndarray):
    """(n, width) rows by step, the last of a step winning, a step without one holding the
    previous (`before` ahead of the first); and how many steps were held."""
    out = np.empty((n, rows.shape[1]))
    have = np.zeros(n, dtype=bool)
    inside = (steps >= 0) & (steps < n)
    out[steps[inside]] = rows[inside]  # numpy assigns in order: the last of a step stays
    have[steps[inside]] = True
    previous = before
    for k in range(n):
        if have[k]:
            previous = out[k]
        else:
            out[k] = previous
    return out, int(n - have.sum())


def step_series(messages: dict, topics: dict[str, str], dt_s: float, n_steps: int,
                reference: np.ndarray, wheel_geometry: tuple[float, float],
                wheel_joints: tuple[str, str], wheel_order: tuple[str, str],
                start_s: float | None = None) -> StepSeries:
    """The StepSeries of a bag's `messages` (bag.read_topics' of the names in `topics`, keyed
    odom, joint_states, control, effort, cmd_vel) on t_k = k dt_s, k = 0 .. at most n_steps.
    reference: the scenario's reference table (n_steps + 1, N_REF); wheel_geometry: the
    robot's (R, l) [m]. No odometry, or none on the scenario's grid: UserError."""
    from syntrack.controllers.kinematic import pose_error

    odom = messages[topics["odom"]]
    if not odom:
        raise UserError(f"the bag holds no {topics['odom']} messages (nav_msgs/msg/Odometry): "
                        "nothing to score (give its name with --odom-topic)")
    odom_t = [_seconds(m.header.stamp) for _, m in odom]
    start_s = odom_t[0] if start_s is None else start_s
    steps = _steps_of(odom_t, start_s, dt_s)
    if steps.max() < 0:
        raise UserError(f"every odometry stamp is before --start-s {start_s:g} s")
    n = min(int(steps.max()), n_steps) + 1
    notes = []
    if steps.max() > n_steps:
        notes.append(f"the bag goes on past the scenario's {n_steps} steps: the steps after "
                     "them are left out")
    rows, previous = [], None
    for _, m in odom:
        q, twist = m.pose.pose.orientation, m.twist.twist
        previous = itf.unwrapped(itf.yaw_of(q.z, q.w), previous)
        rows.append((m.pose.pose.position.x, m.pose.pose.position.y, previous, twist.linear.x,
                     twist.angular.z))
    state, held = _held(n, steps, np.array(rows), np.array(rows[0], dtype=float))
    if held:
        notes.append(f"{held} step(s) had no odometry: the previous state was held")

    radius_m, half_track_m = wheel_geometry
    joints = messages[topics["joint_states"]]
    if joints:
        wheel_rows = []
        for _, m in joints:
            names = list(m.name)
            try:
                left, right = (m.velocity[names.index(j)] for j in wheel_joints)
            except (ValueError, IndexError):
                raise UserError(f"{topics['joint_states']}: no velocities of the joints "
                                f"{', '.join(wheel_joints)} (it names {', '.join(names)}; give "
                                "them with --wheel-joints LEFT,RIGHT)") from None
            wheel_rows.append((right, left))
        wheel_speeds, _ = _held(n, _steps_of([_seconds(m.header.stamp) for _, m in joints],
                                             start_s, dt_s), np.array(wheel_rows), np.zeros(2))
    else:
        v, omega = state[:, 3], state[:, 4]
        wheel_speeds = np.column_stack([(v + half_track_m * omega) / radius_m,
                                        (v - half_track_m * omega) / radius_m])
        notes.append(f"no {topics['joint_states']}: the wheel speeds are those of v and omega")

    control = messages[topics["control"]]
    if control:
        data = np.array([list(m.data) for _, m in control])
        if data.shape[1] != len(itf.CONTROL_FIELDS):
            raise UserError(f"{topics['control']}: {data.shape[1]} values a message, not the "
                            f"{len(itf.CONTROL_FIELDS)} of syntrack's CONTROL_FIELDS")
        table, held = _held(n, _steps_of(data[:, 0], start_s, dt_s), data[:, 1:],
                            np.zeros(data.shape[1] - 1))
        command, status = table[:, :len(COMMAND_FIELDS)], table[:, -1].copy()
        if held:
            notes.append(f"{held} step(s) had no {topics['control']}: the previous command "
                         "was held")
        return StepSeries(state, wheel_speeds, command, status, notes)

    notes.append(f"no {topics['control']}: the errors are recomputed from the reference and "
                 f"the odometry, the torques are {topics['effort']}'s, V is NaN")
    command = np.full((n, len(COMMAND_FIELDS)), math.nan)
    for k in range(n):
        x, y, theta = state[k, :3]
        command[k, :3] = pose_error(x, y, theta, reference[k, 0], reference[k, 1],
                                    reference[k, 2])
    efforts = messages[topics["effort"]]
    if efforts:
        odom_received = np.array([r for r, _ in odom])
        latest = np.searchsorted(odom_received, [r for r, _ in efforts], side="right") - 1
        torque_steps = np.where(latest >= 0, steps[np.maximum(latest, 0)], -1)
        by_name = [list(m.data) for _, m in efforts]
        if any(len(d) != 2 for d in by_name):
            raise UserError(f"{topics['effort']}: a message does not hold two efforts")
        right, left = wheel_order.index("right"), wheel_order.index("left")
        torques = np.array([(d[right], d[left]) for d in by_name])
        command[:, 6:8], _ = _held(n, torque_steps, torques, np.zeros(2))
    else:
        command[:, 6:8] = 0.0
        notes.append(f"no {topics['effort']} either: the torques are taken as zero")
    velocity = messages[topics["cmd_vel"]]
    if velocity:
        rows = np.array([(m.twist.linear.x, m.twist.angular.z) for _, m in velocity])
        command[:, 3:5], _ = _held(n, _steps_of([_seconds(m.header.stamp) for _, m in velocity],
                                                start_s, dt_s), rows, np.full(2, math.nan))
    return StepSeries(state, wheel_speeds, command, np.full(n, itf.CONTROL_OK), notes)
