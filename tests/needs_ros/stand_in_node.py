"""Stand-ins for the sim and controller nodes in the recorder's and `ros run`'s tests, run in the
test's own sandbox: `python tests/needs_ros/stand_in_node.py ROLE N [WORD...]`.

Each publishes N messages on its topics, with the lockstep's QoS, once every one of them has a
subscriber (the recorder), message i stamped t_i = 0.005 i (odom's x = i, joint_states' first
velocity = i, an array's data [i, 0.5 i]), and waits until every message is acknowledged:

- `all`: every topic of interface.TOPIC_TYPES; prints `{"published": N}` and exits 0;
- `controller`: the controller's topics (effort, control, reference, cmd_vel); then waits for
  SIGINT or SIGTERM and exits 0, as the controller node does;
- `sim`: the sim's topics (odom, joint_states, /clock); then writes metrics.json,
  timeseries.csv and scenario.toml into the folder after `--out` among the WORDs, and exits 0;
- `fail`: prints `stand-in failure` on stderr and exits 3.

Calls require_sandbox() before rclpy.init.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path

from syntrack.ros import interface as itf
from syntrack.ros.recorder import lockstep_qos, message_class, spin_until
from syntrack.ros.sandbox import require_sandbox

MATCH_TIMEOUT_S = 20.0
DT_S = 0.005
ROLE_TOPICS = {
    "all": tuple(itf.TOPIC_TYPES),
    "controller": (itf.EFFORT, itf.CONTROL, itf.REFERENCE, itf.CMD_VEL),
    "sim": (itf.ODOM, itf.JOINT_STATES, itf.CLOCK),
}


def message(type_name: str, i: int):
    from builtin_interfaces.msg import Time

    msg = message_class(type_name)()
    sec, nanosec = itf.stamp_of(i * DT_S)
    if hasattr(msg, "header"):
        msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    if type_name == itf.TOPIC_TYPES[itf.CLOCK]:
        msg.clock = Time(sec=sec, nanosec=nanosec)
    elif type_name == itf.TOPIC_TYPES[itf.ODOM]:
        msg.pose.pose.position.x = float(i)
    elif type_name == itf.TOPIC_TYPES[itf.JOINT_STATES]:
        msg.name = list(itf.WHEEL_JOINTS)
        msg.velocity = [float(i), 0.0]
    elif hasattr(msg, "data"):
        msg.data = [float(i), 0.5 * i]
    return msg


def publish(role: str, count: int) -> None:
    import rclpy
    from rclpy.experimental import EventsExecutor

    stop: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, f: stop.append(s))
    rclpy.init()
    try:
        node = rclpy.create_node(f"syntrack_stand_in_{role}")
        executor = EventsExecutor()
        executor.add_node(node)
        publishers = {topic: node.create_publisher(message_class(itf.TOPIC_TYPES[topic]),
                                                   topic, lockstep_qos())
                      for topic in ROLE_TOPICS[role]}
        spin_until(executor, lambda: all(p.get_subscription_count() > 0
                                         for p in publishers.values()),
                   MATCH_TIMEOUT_S, "the recorder")
        for i in range(count):
            for topic, publisher in publishers.items():
                publisher.publish(message(itf.TOPIC_TYPES[topic], i))
        for publisher in publishers.values():
            publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=MATCH_TIMEOUT_S))
        if role == "controller":
            spin_until(executor, lambda: bool(stop), 600.0, "SIGINT")
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def main(argv: list[str]) -> int:
    role, count, *words = argv
    if role == "fail":
        print("stand-in failure", file=sys.stderr)
        return 3
    require_sandbox()
    publish(role, int(count))
    if role == "sim":
        out = Path(words[words.index("--out") + 1])
        out.mkdir(parents=True)
        (out / "metrics.json").write_text(json.dumps({"scenario": words[0]}) + "\n")
        (out / "timeseries.csv").write_text("t_s\n0.0\n")
        (out / "scenario.toml").write_text('name = "stand-in"\n')
        (out / "manifest.json").write_text("{}\n")
    if role == "all":
        print(json.dumps({"published": int(count)}), flush=True)
    time.sleep(0.0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
