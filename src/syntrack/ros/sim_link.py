"""The simulated robot's ROS 2 side: what `syntrack ros sim` publishes (odom, joint_states,
/clock) and hears (syntrack/control, the effort), and the controller stage it gives
sim_plant.period_of, in lockstep (`lockstep_controller`) or on the wall clock
(`realtime_controller`). Topics, layouts, stamps and the protocol: interface.py.

Matching a command to its step: a control message carries t_k (CONTROL_FIELDS' t_s), mapped
back to k by interface.step_of; the effort (Float64MultiArray) carries no stamp, so the effort
of step k's control message is the latest effort once one has arrived after that control
message, or once one has arrived since the state of step k was published and as many efforts
as control messages have arrived in all (the controller publishes syntrack/control, then the
effort, once per odom; the two topics are not ordered against each other, so the effort may
come first, which the counts cover; a lost message would leave the counts apart for good,
which the order covers; an effort the controller published on its own before the state, a
watchdog's zero, is not taken for step k's). A control law that
commands no torque (the kinematic law) publishes no effort to wait for: its velocity command
is the control message's v, omega (what a kinematic plant follows, through the delay line as in
the simulator). The Command applied: the control message's errors, velocity command and V, and
the effort's wheel torques; a non-OK status is applied as it comes (the controller commanded
zero effort), and counted.

Needs rclpy: import it inside a sandbox (sandbox.require_sandbox) or on a robot.
"""

from __future__ import annotations

import math
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from syntrack.closed_loop import Command
from syntrack.ros.interface import (
    BASE_FRAME,
    CONTROL_FIELDS,
    CONTROL_OK,
    ODOM_FRAME,
    QOS_DEPTH,
    WHEEL_JOINTS,
    quaternion_of,
    stamp_of,
    step_of,
)
from syntrack.ros.sim_plant import ZERO_COMMAND

STATUS = CONTROL_FIELDS.index("status")
SPIN_S = 0.01  # the longest one wait for a message blocks before the loop looks again


class ControllerLost(RuntimeError):
    """The controller did not answer in time (lockstep) or was never matched."""


def lockstep_qos() -> QoSProfile:
    """Reliable, volatile, the last QOS_DEPTH (interface.py: none may be lost)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=QOS_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class SimLink:
    """The sim node's publishers and subscriptions on `node`, spun by `executor`.

    topics: {"odom", "joint_states", "clock", "effort", "control"} -> name; wheel_order: the
    effort array's order ("left", "right"); dt_s [s], the control period (stamps -> steps);
    torque_law: whether the controller commands wheel torques (an effort to wait for);
    odom_subscribers: how many subscriptions on odom make the controller matched (the
    controller's, and a recorder's where one listens too).
    """

    def __init__(self, node, executor, topics: dict, wheel_order, dt_s: float,
                 torque_law: bool, odom_subscribers: int = 1) -> None:
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node, self.executor, self.dt_s, self.torque_law = node, executor, dt_s, torque_law
        self.odom_subscribers = odom_subscribers
        self.right_at = list(wheel_order).index("right")
        self.left_at = list(wheel_order).index("left")
        qos = lockstep_qos()
        self.odom_pub = node.create_publisher(Odometry, topics["odom"], qos)
        self.joints_pub = node.create_publisher(JointState, topics["joint_states"], qos)
        self.clock_pub = node.create_publisher(Clock, topics["clock"], qos)
        self.control_sub = node.create_subscription(Float64MultiArray, topics["control"],
                                                    self._on_control, qos)
        self.effort_sub = node.create_subscription(Float64MultiArray, topics["effort"],
                                                   self._on_effort, qos)
        self.odom, self.joints, self.clock = Odometry(), JointState(), Clock()
        self.odom.header.frame_id, self.odom.child_frame_id = ODOM_FRAME, BASE_FRAME
        self.joints.name = list(WHEEL_JOINTS)
        self.controls: dict[int, tuple] = {}  # step -> the control message's data
        self.n_controls = self.n_efforts = 0
        self.arrivals = 0  # control and effort messages heard, in the order they came
        self.control_arrival: dict[int, int] = {}  # step -> its control message's arrival
        self.effort_arrival = -1  # the latest effort's arrival
        self.efforts_since_state = 0  # efforts received since the last state was published
        self.effort = (0.0, 0.0)  # the latest effort: (tau_right, tau_left) [N m]
        self.effort_at: dict[int, float] = {}  # step -> when its command was complete [s]
        self.last_step = -1  # the step of the latest control message
        self.published_step = -1  # the step of the latest state published
        self.not_ok = 0  # control messages with a status other than CONTROL_OK

    def _on_control(self, message) -> None:
        data = tuple(message.data)
        k = step_of(data[0], self.dt_s)
        if k > self.published_step:
            # no answer to this run's states: a watchdog's zero stamped by the clock of an
            # earlier run (a restarted sim), which would stand for a step still to come
            return
        self.controls[k] = data
        self.control_arrival[k] = self.arrivals
        self.arrivals += 1
        self.n_controls += 1
        self.last_step = max(self.last_step, k)
        if self.complete(k):
            self.effort_at.setdefault(k, time.perf_counter())

    def _on_effort(self, message) -> None:
        data = message.data
        self.effort = (data[self.right_at], data[self.left_at])
        self.effort_arrival = self.arrivals
        self.arrivals += 1
        self.n_efforts += 1
        self.efforts_since_state += 1
        if self.complete(self.last_step):
            self.effort_at.setdefault(self.last_step, time.perf_counter())

    def matched(self) -> bool:
        """Whether the controller is there: odom_subscribers subscriptions on odom, a publisher
        on control and (a torque law) one on the effort."""
        return (self.odom_pub.get_subscription_count() >= self.odom_subscribers
                and self.control_sub.get_publisher_count() > 0
                and (not self.torque_law or self.effort_sub.get_publisher_count() > 0))

    def wait_matched(self, timeout_s: float) -> None:
        """Spin until matched(); ControllerLost (one line) after timeout_s."""
        end = time.perf_counter() + timeout_s
        while not self.matched():
            if time.perf_counter() > end:
                raise ControllerLost(
                    f"no controller matched within {timeout_s:g} s (a subscription on odom, "
                    "publishers on syntrack/control and the effort)")
            self.executor.spin_once(timeout_sec=SPIN_S)

    def publish_state(self, k: int, truth, seen) -> None:
        """odom (seen, stamped t_k), joint_states (the true wheels), then /clock (t_k)."""
        self.efforts_since_state = 0
        self.published_step = k
        sec, nanosec = stamp_of(k * self.dt_s)
        o = self.odom
        o.header.stamp.sec, o.header.stamp.nanosec = sec, nanosec
        o.pose.pose.position.x, o.pose.pose.position.y = seen[0], seen[1]
        _, _, o.pose.pose.orientation.z, o.pose.pose.orientation.w = quaternion_of(seen[2])
        o.twist.twist.linear.x, o.twist.twist.angular.z = seen[3], seen[4]
        self.odom_pub.publish(o)
        j = self.joints
        j.header.stamp.sec, j.header.stamp.nanosec = sec, nanosec
        j.position = [float(truth[6]), float(truth[5])]  # WHEEL_JOINTS: left, right
        j.velocity = [float(truth[8]), float(truth[7])]
        self.joints_pub.publish(j)
        self.clock.clock.sec, self.clock.clock.nanosec = sec, nanosec
        self.clock_pub.publish(self.clock)

    def complete(self, k: int) -> bool:
        """Whether step k's command has arrived: its control message and (a torque law) its
        effort (module docstring)."""
        return k in self.controls and (not self.torque_law or (
            self.efforts_since_state > 0 and (self.effort_arrival > self.control_arrival[k]
                                              or self.n_efforts >= self.n_controls)))

    def command(self, k: int) -> Command:
        """Step k's closed_loop.Command (complete(k) holds); older control messages dropped."""
        c = self.controls.pop(k)
        del self.control_arrival[k]
        for old in [j for j in self.controls if j < k]:
            del self.controls[old], self.control_arrival[old]
        if c[STATUS] != CONTROL_OK:
            self.not_ok += 1
        tau_r, tau_l = self.effort if self.torque_law else (c[7], c[8])
        return Command(c[1], c[2], c[3], c[4], c[5], c[6], tau_r, tau_l)


def lockstep_controller(link: SimLink, timeout_s: float):
    """sim_plant's command_of in lockstep: publish the state of step k, then wait for its
    command; ControllerLost after timeout_s without it."""
    spin = link.executor.spin_once

    def command_of(k, truth, seen):
        link.publish_state(k, truth, seen)
        if not link.complete(k):
            end = time.perf_counter() + timeout_s
            while not link.complete(k):
                if time.perf_counter() > end:
                    raise ControllerLost(f"no command for step {k} (t = {k * link.dt_s:g} s) "
                                         f"within {timeout_s:g} s: the controller is lost")
                spin(timeout_sec=SPIN_S)
        return link.command(k)

    return command_of


class RealtimeStats:
    """What a real-time run measured: each period's start from step 1 on [s, perf_counter]
    (step 0 runs in lockstep), each step's round trip (state published -> its command
    complete) [s], and the counts."""

    def __init__(self) -> None:
        self.starts: list[float] = []
        self.published: dict[int, float] = {}
        self.late = 0  # periods whose own command had not arrived at their end
        self.zero_periods = 0  # periods run with zero effort: no command for stale_periods
        self.overruns = 0  # periods started a whole period late (the clock restarted there)

    def summary(self, link: SimLink, n_periods: int) -> dict:
        periods = [b - a for a, b in zip(self.starts[:-1], self.starts[1:], strict=True)]
        trips = [link.effort_at[k] - t for k, t in self.published.items() if k in link.effort_at]
        return {"periods": n_periods, "late_efforts": self.late,
                "missing_efforts": n_periods - len(trips),
                "zero_effort_periods": self.zero_periods, "overruns": self.overruns,
                "not_ok_controls": link.not_ok,
                "loop_period_s": percentiles(periods), "effort_round_trip_s": percentiles(trips)}


def percentiles(values: list[float]) -> dict:
    """p50, p99 and max of values (nearest rank); None each for none."""
    if not values:
        return {"p50": None, "p99": None, "max": None}
    ordered = sorted(values)

    def rank(p: float) -> float:
        return ordered[min(len(ordered) - 1, max(0, math.ceil(p * len(ordered)) - 1))]

    return {"p50": rank(0.50), "p99": rank(0.99), "max": ordered[-1]}


def realtime_controller(link: SimLink, stats: RealtimeStats, stale_periods: int,
                        timeout_s: float):
    """sim_plant's command_of on the wall clock. Step 0 waits for its command, as in lockstep
    (ControllerLost after timeout_s: the first messages after discovery can take 0.15 s), and
    the clock starts when it has come: step k >= 1 starts at that time + (k - 1) dt_s; its
    state is published at once, messages are taken until the period's end, and the latest
    command that has arrived is applied then (step k's own, or an older one: step k's counted
    late). A period that starts a whole period late restarts the clock there (an overrun,
    counted) rather than running the missed ones back to back. After stale_periods periods
    with no new command at all, zero effort until one comes."""
    spin, dt_s = link.executor.spin_once, link.dt_s
    first = lockstep_controller(link, timeout_s)
    held = {"command": ZERO_COMMAND, "step": -1, "quiet": 0, "origin": 0.0}

    def command_of(k, truth, seen):
        if k == 0:
            stats.published[0] = time.perf_counter()
            held["command"], held["step"] = first(0, truth, seen), 0
            held["origin"] = time.perf_counter() - dt_s  # period k starts at origin + k dt
            return held["command"]
        now = time.perf_counter()
        if now > held["origin"] + (k + 1) * dt_s:  # a whole period behind: start k now
            held["origin"] = now - k * dt_s
            stats.overruns += 1
        _spin_until(spin, held["origin"] + k * dt_s)  # the start of period k
        stats.starts.append(time.perf_counter())
        stats.published[k] = time.perf_counter()
        link.publish_state(k, truth, seen)
        _spin_until(spin, held["origin"] + (k + 1) * dt_s, lambda: link.complete(k))
        newest = max((j for j in link.controls if link.complete(j)), default=-1)
        if newest != k:
            stats.late += 1
        if newest > held["step"]:
            held["command"], held["step"], held["quiet"] = link.command(newest), newest, 0
        else:
            held["quiet"] += 1
        if held["quiet"] >= stale_periods:
            stats.zero_periods += 1
            return ZERO_COMMAND
        return held["command"]

    return command_of


def _spin_until(spin, end_s: float, done=None) -> None:
    """Take messages until perf_counter() reaches end_s (or done() holds, if given)."""
    while True:
        left = end_s - time.perf_counter()
        if left <= 0 or (done is not None and done()):
            return
        spin(timeout_sec=min(left, SPIN_S))
