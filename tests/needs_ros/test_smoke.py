"""ROS 2 works in the sandbox: a node in this process, and two processes of one sandbox that
find each other and pass messages in order (tests/needs_ros/ros_peers.py)."""

from __future__ import annotations

import json
import subprocess

MESSAGES = 50


def test_a_node_starts_in_its_context(ros_context):
    import rclpy
    node = rclpy.create_node("syntrack_smoke", context=ros_context)
    try:
        assert node.get_name() == "syntrack_smoke"
        assert ros_context.ok()
    finally:
        node.destroy_node()


def test_a_subscriber_in_another_process_receives_every_message_in_order(peers_cmd):
    publisher = subprocess.Popen([*peers_cmd, "pub", "smoke", str(MESSAGES)],
                                 stdout=subprocess.PIPE, text=True)
    try:
        received = subprocess.run([*peers_cmd, "sub", "smoke", str(MESSAGES)],
                                  capture_output=True, text=True, check=True, timeout=60)
        published, _ = publisher.communicate(timeout=60)
    finally:
        publisher.kill()
    assert publisher.returncode == 0
    assert json.loads(received.stdout)["received"] == [[float(i), 0.5 * i]
                                                       for i in range(MESSAGES)]
    assert 0 < json.loads(published)["discovery_s"] < 20
