"""A rosbag2 bag (sqlite3 or MCAP storage) read as a RobotLog, with `rosbags` (the ros extra,
imported when a bag is read; no rclpy).

Topics (ros.score.BagTopics, `syntrack score`'s: the defaults are those of syntrack's own
nodes, ros/interface.py; its cmd_vel is not read here):

- `odom` (nav_msgs/msg/Odometry): v = twist.linear.x, omega = twist.angular.z, timed by
  header.stamp (the robot's clock);
- the effort commands (std_msgs/msg/Float64MultiArray, two values in `wheel_order`): the wheel
  torques [N m]. They carry no stamp, so each is timed by the header.stamp of the latest
  odometry received before it (the bag's receive times): the state it answered, t_k. The
  grid is those times; several commands after one odometry message: the last counts (the one
  held until the next state); commands before the first odometry are left out. The torques
  are held zero-order over [t_k, t_k+1), as RobotLog says, so v and omega are the odometry at
  t_k exactly (a lockstep bag of `syntrack ros run` pairs step k's state with step k's
  command, as the simulator did);
- `syntrack/control` (std_msgs/msg/Float64MultiArray, interface.CONTROL_FIELDS), where the bag
  has it (syntrack's controller node publishes it with every effort): in place of the
  efforts, its torques (tau_right_cmd_Nm, tau_left_cmd_Nm: the effort's values) at its t_s,
  the stamp of the odometry it answered, so the grid does not hang on the order in which a
  recorder received two topics (under load it can take the effort of step k after the state
  of step k + 1). Its stale-odometry messages (CONTROL_STALE, stamped by the node's own clock,
  with no state of their own) are left out, and so is a message whose t_s is no odometry
  stamp of the bag (within STAMP_TOLERANCE_S);
- `joint_states` (sensor_msgs/msg/JointState), if the bag has it: the wheels' positions [rad]
  and velocities [rad/s] by joint name (`wheel_joints`, left then right), interpolated onto
  the grid as ros/joint_states.py says (the angles unwrapped, so the rolling constraint can
  be applied to them). A message without velocities (or positions) leaves those out of the
  log. Both wheels count positive forward (a robot whose left joint turns the other way
  needs its sign flipped before identification).

The time t_s counts from the first grid time: (stamp - first stamp) [ns] / 1e9. Commands are
what the controller asked for: on a robot whose drives limit the torque, clip them first.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from syntrack.errors import UserError
from syntrack.robot_log import RobotLog
from syntrack.ros import interface as itf
from syntrack.ros.bag import fully_qualified, read_topics
from syntrack.ros.joint_states import stamp_ns, wheel_signals
from syntrack.ros.score import BagTopics  # the topics and wheels of a bag, as score reads them

ROS_EXTRA = "reading bags needs the ros extra: pip install 'syntrack[ros]'"
# syntrack/control's t_s is the stamp as a float: within float64's rounding of epoch seconds
STAMP_TOLERANCE_S = 1e-6
TAU_RIGHT, TAU_LEFT, STATUS = (itf.CONTROL_FIELDS.index(name) for name in
                               ("tau_right_cmd_Nm", "tau_left_cmd_Nm", "status"))


def _check_wheels(topics: BagTopics) -> None:
    if sorted(topics.wheel_order) != ["left", "right"]:
        raise UserError(f"--wheel-order {','.join(topics.wheel_order)}: expected left,right or "
                        "right,left")
    if len(topics.wheel_joints) != 2 or topics.wheel_joints[0] == topics.wheel_joints[1]:
        raise UserError(f"--wheel-joints {','.join(topics.wheel_joints)}: expected two "
                        "different names, LEFT,RIGHT")


def _bag_topic_types(path: Path) -> dict[str, str]:
    """{fully qualified topic: message type} of every connection of the bag."""
    from rosbags.rosbag2 import Reader

    with Reader(Path(path)) as reader:
        return {fully_qualified(c.topic): c.msgtype for c in reader.connections}


def _check_topics(path: Path, topics: BagTopics, found: dict) -> None:
    """One UserError line for a required topic the bag lacks (naming the topics it has and
    the option that names it), or one of the wrong type (naming its option). The options are
    `syntrack identify`'s."""
    held = _bag_topic_types(path)
    wanted = ((topics.odom, itf.TOPIC_TYPES[itf.ODOM], "--odom-topic", True),
              (topics.effort, itf.TOPIC_TYPES[itf.EFFORT], "--effort-topic", True),
              (topics.joint_states, itf.TOPIC_TYPES[itf.JOINT_STATES], "--joint-states-topic",
               False),
              (topics.control, itf.TOPIC_TYPES[itf.CONTROL], "--control-topic", False))
    has = ", ".join(f"{t} ({m})" for t, m in sorted(held.items())) or "none"
    for topic, msgtype, option, required in wanted:
        name = fully_qualified(topic)
        if name in held and held[name] != msgtype:
            raise UserError(f"{path}: {name} holds {held[name]}, not {msgtype} (give the "
                            f"topic's name with {option})")
        if topic == topics.effort and found[topics.control]:
            continue  # the torques come from syntrack/control
        if required and not found[topic]:
            what = "no such topic" if name not in held else "no messages"
            alternative = (f", or syntrack's {fully_qualified(topics.control)} with "
                           "--control-topic" if topic == topics.effort else "")
            raise UserError(f"{path}: {what} {name} ({msgtype}; give its name with {option}"
                            f"{alternative}); the bag has: {has}")


def _grid(path: Path, odom: list, efforts: list, wheel_order: tuple[str, str]):
    """(grid stamps [ns] (n,), odometry index per grid point (n,), torques (n, 2) right,
    left [N m]): each command timed by the latest odometry received before it."""
    received = np.array([r for r, _ in odom], dtype=np.int64)
    order = np.argsort(received, kind="stable")
    stamps = np.array([stamp_ns(m) for _, m in odom], dtype=np.int64)
    right, left = wheel_order.index("right"), wheel_order.index("left")
    latest = {}  # odometry index -> (right, left) of the last command after it
    for r, m in efforts:
        data = list(m.data)
        if len(data) != 2:
            raise UserError(f"{path}: an effort command holds {len(data)} values, not two "
                            f"({','.join(wheel_order)})")
        at = int(np.searchsorted(received[order], r, side="right")) - 1
        if at >= 0:
            latest[int(order[at])] = (float(data[right]), float(data[left]))
    if not latest:
        raise UserError(f"{path}: no effort command follows an odometry message")
    index = np.array(sorted(latest, key=lambda i: (received[i], i)), dtype=np.int64)
    grid_ns = stamps[index]
    if np.any(np.diff(grid_ns) <= 0):
        at = int(np.argmin(np.diff(grid_ns) > 0)) + 1
        raise UserError(f"{path}: the odometry stamps do not increase (command {at} answers "
                        f"a state stamped {grid_ns[at] * 1e-9:.9f} s, the one before it "
                        f"{grid_ns[at - 1] * 1e-9:.9f} s)")
    return grid_ns, index, np.array([latest[i] for i in index])


def _control_grid(path: Path, odom: list, control: list):
    """_grid's (grid stamps, odometry index, torques) from syntrack/control messages: each at
    the odometry whose stamp is its t_s; the last of a stamp counts."""
    stamps = np.array([stamp_ns(m) for _, m in odom], dtype=np.int64)
    order = np.argsort(stamps, kind="stable")
    sorted_s = stamps[order] * 1e-9
    latest = {}
    for _, m in control:
        data = list(m.data)
        if len(data) != len(itf.CONTROL_FIELDS):
            raise UserError(f"{path}: a control message holds {len(data)} values, not the "
                            f"{len(itf.CONTROL_FIELDS)} of syntrack's CONTROL_FIELDS")
        if data[STATUS] == itf.CONTROL_STALE:
            continue
        after = int(np.searchsorted(sorted_s, data[0]))
        at = min({max(after - 1, 0), min(after, len(sorted_s) - 1)},
                 key=lambda i: abs(sorted_s[i] - data[0]))  # the nearest stamp
        if abs(sorted_s[at] - data[0]) <= STAMP_TOLERANCE_S:
            latest[int(order[at])] = (float(data[TAU_RIGHT]), float(data[TAU_LEFT]))
    if not latest:
        raise UserError(f"{path}: no control message answers an odometry message of the bag")
    index = np.array(sorted(latest, key=lambda i: (stamps[i], i)), dtype=np.int64)
    return stamps[index], index, np.array([latest[i] for i in index])


def read_bag(path: Path, topics: BagTopics | None = None) -> RobotLog:
    """The RobotLog of the bag at `path` (a rosbag2 folder, sqlite3 or MCAP; the module
    docstring says how its messages become signals). Without rosbags, a bag that is not
    readable or lacks odometry or the torques (effort commands or syntrack/control): one-line
    UserError."""
    topics = BagTopics() if topics is None else topics
    _check_wheels(topics)
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise UserError(ROS_EXTRA) from None
    path = Path(path)
    names = (topics.odom, topics.effort, topics.joint_states, topics.control)
    found = read_topics(path, names)
    _check_topics(path, topics, found)
    odom = found[topics.odom]
    if found[topics.control]:
        grid_ns, index, torques = _control_grid(path, odom, found[topics.control])
    else:
        grid_ns, index, torques = _grid(path, odom, found[topics.effort], topics.wheel_order)
    twists = [odom[i][1].twist.twist for i in index]
    wheels = {}
    if found[topics.joint_states]:
        try:
            wheels = wheel_signals(found[topics.joint_states],
                                   fully_qualified(topics.joint_states), topics.wheel_joints,
                                   grid_ns)
        except UserError as exc:
            raise UserError(f"{path}: {exc}") from None
    return RobotLog(
        source=str(path), t_s=(grid_ns - grid_ns[0]) / 1e9,
        tau_right_Nm=torques[:, 0], tau_left_Nm=torques[:, 1],
        v_m_s=np.array([tw.linear.x for tw in twists], dtype=float),
        omega_rad_s=np.array([tw.angular.z for tw in twists], dtype=float), **wheels)
