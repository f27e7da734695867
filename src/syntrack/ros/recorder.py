"""The bag recorder of `syntrack ros run`: a node that subscribes to topics (by default every topic
of interface.TOPIC_TYPES) and writes each message as it arrives, its CDR bytes untouched (raw
subscriptions: nothing is deserialised), into a bag (bag.BagWriter: rosbag2, MCAP), stamped
with the time it was received [ns since the epoch, wall clock], as `ros2 bag record` does.

Its subscriptions are reliable and volatile, as the lockstep's publishers, but keep all (not
the last QOS_DEPTH): the recorder is no part of the lockstep, and a pause of this process
(the machine busy) longer than QOS_DEPTH periods would otherwise drop the oldest messages from
its history, which DDS has already acknowledged to the publisher (measured: 124 steps of every
topic lost mid-run at 1 700 periods/s on two busy cores). It must have matched every publisher
before the first message (`matched`); `count` says afterwards what it got.
rclpy is imported by the functions that need it, never at module level; call
sandbox.require_sandbox() (or be on a robot) before rclpy.init.
"""

from __future__ import annotations

import importlib
import time
from functools import partial

from syntrack.ros import interface as itf
from syntrack.ros.bag import BagWriter, fully_qualified


def message_class(type_name: str):
    """The rclpy message class of a type name `pkg/msg/Name` (nav_msgs/msg/Odometry)."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def lockstep_qos(keep_all: bool = False):
    """The lockstep's QoS profile: reliable, volatile, keep the last QOS_DEPTH (or, keep_all,
    every message until it is taken: the recorder's)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=itf.QOS_DEPTH,
                      history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class Recorder:
    """Records `topic_types` ({topic: type name}, interface.TOPIC_TYPES by default) on `node`
    into `bag`, a BagWriter opened on the same topics. first_ns, last_ns: {topic: the receive
    time [ns] of its first and its latest message} (a topic without one is absent);
    last_monotonic_s: when the latest message of any topic arrived (time.monotonic)."""

    def __init__(self, node, bag: BagWriter, topic_types: dict[str, str] | None = None):
        self.bag = bag
        self.topic_types = dict(itf.TOPIC_TYPES if topic_types is None else topic_types)
        self.first_ns: dict[str, int] = {}
        self.last_ns: dict[str, int] = {}
        self.last_monotonic_s = time.monotonic()
        qos = lockstep_qos(keep_all=True)
        self.subscriptions = {
            topic: node.create_subscription(message_class(type_name), topic,
                                            partial(self._received, topic), qos, raw=True)
            for topic, type_name in self.topic_types.items()}

    def _received(self, topic: str, cdr: bytes) -> None:
        now = time.time_ns()
        self.bag.write(topic, now, cdr)
        self.first_ns.setdefault(topic, now)
        self.last_ns[topic] = now
        self.last_monotonic_s = time.monotonic()

    def matched(self, topics) -> bool:
        """Whether each of `topics` has at least one publisher matched to its subscription."""
        return all(self.subscriptions[t].get_publisher_count() > 0 for t in topics)

    def count(self, topic: str) -> int:
        """How many messages of `topic` were written."""
        return self.bag.counts[fully_qualified(topic)]

    def quiet_for_s(self) -> float:
        """Seconds since the latest message (or since the recorder started)."""
        return time.monotonic() - self.last_monotonic_s


def spin_until(executor, done, timeout_s: float, what: str, step_s: float = 0.02) -> float:
    """Spin `executor` until done() is true; the seconds it took. TimeoutError (naming `what`)
    after timeout_s."""
    start = time.monotonic()
    while not done():
        if time.monotonic() - start > timeout_s:
            raise TimeoutError(f"timed out after {timeout_s:g} s waiting for {what}")
        executor.spin_once(timeout_sec=step_s)
    return time.monotonic() - start
