"""The controller node follows a nav_msgs/Path received on interface.PATH (`plan`): re-planned
under the scenario's path settings from the robot's position (ros/path_follow.py), from the
next control period on; a new path replaces it; a path that cannot be planned is logged and
ignored, the node going on with the path it had."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
from fake_robot import FakeRobot

from syntrack import scenario as sc
from syntrack.ros import interface
from syntrack.ros.path_follow import PathFollowing, received_reference

SCENARIO = str(Path(__file__).resolve().parents[2] / "examples" / "path-square.toml")
AT_START = (0.0, 10.0, -math.pi / 4, 0.0, 0.0)  # path-square's [initial], at rest
FIRST = [(0.0, 10.0), (2.0, 10.0), (4.0, 11.0), (6.0, 10.0)]
SECOND = [(0.3, 10.0), (0.3, 8.0), (1.5, 6.0)]  # 0.3 m away: the robot's position prepended
IDENTICAL = [(0.0, 10.0), (3.0, 10.0), (3.0, 10.0), (5.0, 10.0)]
FAR = [(50.0, 50.0), (51.0, 50.0)]
STATUS = interface.CONTROL_FIELDS.index("status")
E_X, E_Y = (interface.CONTROL_FIELDS.index(name) for name in ("e_x_m", "e_y_m"))


def publish_path(robot, publisher, points) -> None:
    """A nav_msgs/Path of the points in the odometry frame, then time for the node to plan."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMessage

    message = PathMessage()
    message.header.frame_id = interface.ODOM_FRAME
    for x, y in points:
        pose = PoseStamped()
        pose.header.frame_id = interface.ODOM_FRAME
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
        message.poses.append(pose)
    publisher.publish(message)
    robot.spin_for(2.0)


def planned_rows(points) -> np.ndarray:
    template = sc.Setup.of(*sc.load(SCENARIO)).reference
    reference = received_reference(template, points, AT_START[:2], 1.0)
    return PathFollowing.of(reference, sc.load(SCENARIO)[0].dt_s).rows


def test_the_node_follows_a_received_path_and_a_new_one_replaces_it(ros_context):
    from nav_msgs.msg import Path as PathMessage
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    dt_s = sc.load(SCENARIO)[0].dt_s
    argv = [sys.executable, "-m", "syntrack.cli.ros_controller", SCENARIO, "--ros-args",
            "-p", "use_sim_time:=true", "-p", "watchdog_wall_s:=0.0"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    robot = FakeRobot(ros_context)
    qos = QoSProfile(depth=interface.QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    path_pub = robot.node.create_publisher(PathMessage, interface.PATH, qos)
    try:
        robot.spin_until(lambda: proc.poll() is not None or (
            robot.matched() and path_pub.get_subscription_count() > 0), 60.0, "the node")
        assert proc.poll() is None, proc.communicate()[1]
        steps = iter(range(10**6))

        def play(n):
            return [robot.step(next(steps) * dt_s, AT_START) for _ in range(n)]
        control = play(5)  # the scenario's reference
        publish_path(robot, path_pub, FIRST)
        control += play(40)  # steps 5 .. 44: FIRST from step 5
        publish_path(robot, path_pub, SECOND)
        control += play(30)  # steps 45 .. 74: SECOND from step 45
        publish_path(robot, path_pub, IDENTICAL)
        publish_path(robot, path_pub, FAR)
        control += play(30)  # steps 75 .. 104: SECOND still
        robot.spin_until(lambda: len(robot.reference) == 105, 10.0, "the references")
    finally:
        robot.close()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 0, stderr
    first, second = planned_rows(FIRST), planned_rows(SECOND)
    scenario_ref = sc.Setup.of(*sc.load(SCENARIO)).reference.evaluate(np.arange(5) * dt_s)
    want = np.vstack([scenario_ref.table()[:, :3], first[:40, :3], second[:60, :3]])
    got = np.array([(x, y, 2.0 * math.atan2(qz, qw)) for x, y, qz, qw in robot.reference])
    assert np.array_equal(got[:, :2], want[:, :2])  # the re-planned reference, bit for bit
    assert np.allclose(np.angle(np.exp(1j * (got[:, 2] - want[:, 2]))), 0.0, atol=1e-12)
    assert not np.array_equal(first[:40, :2], second[:40, :2])
    assert {row[STATUS] for row in control} == {interface.CONTROL_OK}
    # the errors the controller acted on are those of the re-planned reference (eq. 12)
    x, y, theta = AT_START[:3]
    e_x = math.cos(theta) * (want[:, 0] - x) + math.sin(theta) * (want[:, 1] - y)
    e_y = -math.sin(theta) * (want[:, 0] - x) + math.cos(theta) * (want[:, 1] - y)
    assert np.allclose([row[E_X] for row in control], e_x, rtol=0, atol=1e-12)
    assert np.allclose([row[E_Y] for row in control], e_y, rtol=0, atol=1e-12)
    counts = json.loads(stdout.strip().splitlines()[-1])["counts"]
    assert (counts["paths"], counts["bad_paths"]) == (2, 2)
    assert "ignored" in stderr and "the same point" in stderr
    assert "path_max_start_gap_m" in stderr
