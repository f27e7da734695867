"""A lossy link for the fault tests (test_faults.py): forwards nav_msgs/Odometry from one topic
to another, dropping every Nth message (the Nth, 2Nth, ...: never the first, which a real-time
sim's step 0 waits for in lockstep).

    python tests/needs_ros/odom_relay.py FROM_TOPIC TO_TOPIC EVERY

It subscribes to FROM_TOPIC only once a subscription on TO_TOPIC has matched its publisher, so
a sim waiting for its odom subscriber cannot start before the controller can hear the relay.
On SIGINT it prints `{"received": R, "forwarded": F, "dropped": D}` and exits 0. Run it in the
test's sandbox; it calls require_sandbox() before rclpy.init.
"""

from __future__ import annotations

import json
import sys
import time

from syntrack.ros import interface
from syntrack.ros.sandbox import require_sandbox

MATCH_TIMEOUT_S = 60.0


def main(argv: list[str]) -> int:
    from_topic, to_topic, every = argv[0], argv[1], int(argv[2])
    require_sandbox()
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    rclpy.init()
    counts = {"received": 0, "forwarded": 0, "dropped": 0}
    try:
        node = rclpy.create_node("syntrack_odom_relay")
        executor = EventsExecutor()
        executor.add_node(node)
        qos = QoSProfile(depth=interface.QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        out = node.create_publisher(Odometry, to_topic, qos)

        def forward(msg) -> None:
            counts["received"] += 1
            if counts["received"] % every == 0:
                counts["dropped"] += 1
                return
            counts["forwarded"] += 1
            out.publish(msg)

        try:
            end = time.monotonic() + MATCH_TIMEOUT_S
            while out.get_subscription_count() == 0:
                if time.monotonic() > end:
                    raise RuntimeError(f"no subscriber on {to_topic} in {MATCH_TIMEOUT_S} s")
                executor.spin_once(timeout_sec=0.01)
            node.create_subscription(Odometry, from_topic, forward, qos)
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    print(json.dumps(counts), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
