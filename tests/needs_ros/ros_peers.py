"""Small ROS 2 processes for the tests and measurements here, run as
`python tests/needs_ros/ros_peers.py ROLE ...` inside one sandbox (scripts/ros_sandbox):

- `pub TOPIC N`: waits until a subscription has matched, then publishes N
  std_msgs/Float64MultiArray messages [i, 0.5 i] (reliable, depth N), and waits for the
  subscriber to leave; prints `{"discovery_s": ...}`.
- `sub TOPIC N`: receives N messages and prints `{"received": [[...], ...]}`.
- `echo EXECUTOR`: answers every message on /ping with the same data on /pong, until /ping
  carries [-1].
- `ping EXECUTOR SECONDS`: lockstep ping-pong with `echo` for SECONDS; prints the discovery time
  and the round trips per second. EXECUTOR is `events` (rclpy.experimental.EventsExecutor) or
  `single` (SingleThreadedExecutor).

Each calls require_sandbox() before rclpy.init and prints one JSON line.
"""

from __future__ import annotations

import json
import sys
import time

from syntrack.ros.sandbox import require_sandbox

MATCH_TIMEOUT_S = 20.0


def _executor(name: str):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    return {"events": EventsExecutor, "single": SingleThreadedExecutor}[name]()


def _wait_until(executor, done, timeout_s: float, what: str) -> float:
    """Spin until done() is true; the seconds it took (RuntimeError after timeout_s)."""
    start = time.perf_counter()
    while not done():
        if time.perf_counter() - start > timeout_s:
            raise RuntimeError(f"timed out after {timeout_s} s waiting for {what}")
        executor.spin_once(timeout_sec=0.01)
    return time.perf_counter() - start


def pub(node, executor, topic: str, n: str) -> dict:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    count = int(n)
    publisher = node.create_publisher(
        Float64MultiArray, topic, QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE))
    discovery_s = _wait_until(executor, lambda: publisher.get_subscription_count() > 0,
                              MATCH_TIMEOUT_S, "a subscriber")
    for i in range(count):
        publisher.publish(Float64MultiArray(data=[float(i), 0.5 * i]))
    _wait_until(executor, lambda: publisher.get_subscription_count() == 0, MATCH_TIMEOUT_S,
                "the subscriber to leave")
    return {"discovery_s": discovery_s}


def sub(node, executor, topic: str, n: str) -> dict:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    count = int(n)
    received: list[list[float]] = []
    node.create_subscription(Float64MultiArray, topic, lambda m: received.append(list(m.data)),
                             QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE))
    _wait_until(executor, lambda: len(received) >= count, MATCH_TIMEOUT_S, f"{count} messages")
    return {"received": received}


def echo(node, executor, _name: str) -> dict:
    from std_msgs.msg import Float64MultiArray
    back = node.create_publisher(Float64MultiArray, "pong", 10)
    stop: list[bool] = []

    def answer(message):
        if list(message.data) == [-1.0]:
            stop.append(True)
        back.publish(message)
    node.create_subscription(Float64MultiArray, "ping", answer, 10)
    _wait_until(executor, lambda: bool(stop), 600.0, "the stop message")
    return {}


def ping(node, executor, _name: str, seconds: str) -> dict:
    from std_msgs.msg import Float64MultiArray
    out = node.create_publisher(Float64MultiArray, "ping", 10)
    answers: list[float] = []
    node.create_subscription(Float64MultiArray, "pong", lambda m: answers.append(m.data[0]), 10)
    discovery_s = _wait_until(executor, lambda: out.get_subscription_count() > 0 and
                              node.count_publishers("pong") > 0, MATCH_TIMEOUT_S, "the echo")
    # the echo's subscription may match a little after its publisher: prime until answered
    _wait_until(executor, lambda: bool(answers) or out.publish(Float64MultiArray(data=[0.0]))
                or False, MATCH_TIMEOUT_S, "a first answer")
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < float(seconds):
        steps += 1  # the answer to this step, not a late one to a primer, ends it
        out.publish(Float64MultiArray(data=[float(steps)]))
        _wait_until(executor, lambda step=steps: answers[-1] == step, 5.0, "an answer")
    rate = steps / (time.perf_counter() - start)
    out.publish(Float64MultiArray(data=[-1.0]))
    return {"discovery_s": discovery_s, "steps": steps, "steps_per_s": rate}


ROLES = {"pub": pub, "sub": sub, "echo": echo, "ping": ping}


def main(argv: list[str]) -> int:
    role, *args = argv
    require_sandbox()
    import rclpy
    rclpy.init()
    try:
        node = rclpy.create_node(f"syntrack_{role}")
        executor = _executor(args[0] if role in ("echo", "ping") else "single")
        executor.add_node(node)
        print(json.dumps(ROLES[role](node, executor, *args)), flush=True)
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
