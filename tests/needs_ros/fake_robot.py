"""A fake robot for the controller node's tests (tests/needs_ros/test_controller_node.py): it
publishes odometry and /clock for states it is given, in lockstep with the node (odom of step k,
then /clock, then it waits for the node's syntrack/control stamped t_k), collects everything the
node publishes, and calls its `~/enable` service. No plant: the states are whatever the test
says (a recorded run, or a made-up sample), so the node's outputs can be compared with the
compiled controller's on the very same inputs.

In-process: `FakeRobot(context)` in a test (inside the sandbox). As a script,
`python tests/needs_ros/fake_robot.py STATES.json DT_S` plays the states ((n, 5) x, y, theta,
v, omega) at t_k = k DT_S in lockstep and prints `{"control": [...], "effort": [...]}` (the
node started beside it in the same sandbox with `--ros-args -p use_sim_time:=true`).
"""

from __future__ import annotations

import json
import sys
import time

from syntrack.ros import interface

MATCH_TIMEOUT_S = 30.0
ANSWER_TIMEOUT_S = 20.0
NODE = "syntrack_controller"


class FakeRobot:
    """Publishers of odom and /clock, subscribers to the controller's outputs (lists of what
    arrived: control (CONTROL_FIELDS rows), effort (rows in wheel order), cmd_vel ((v,
    omega)), reference ((x, y, qz, qw)))."""

    def __init__(self, context):
        import rclpy
        from geometry_msgs.msg import PoseStamped, TwistStamped
        from nav_msgs.msg import Odometry
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float64MultiArray
        from std_srvs.srv import SetBool

        self.node = rclpy.create_node("syntrack_fake_robot", context=context)
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        qos = QoSProfile(depth=interface.QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._odometry, self._clock, self._set_bool = Odometry, Clock, SetBool
        self.odom_pub = self.node.create_publisher(Odometry, interface.ODOM, qos)
        self.clock_pub = self.node.create_publisher(Clock, interface.CLOCK, qos)
        self.control: list[list[float]] = []
        self.effort: list[list[float]] = []
        self.cmd_vel: list[tuple[float, float]] = []
        self.reference: list[tuple[float, float, float, float]] = []
        sub = self.node.create_subscription
        sub(Float64MultiArray, interface.CONTROL, lambda m: self.control.append(list(m.data)),
            qos)
        sub(Float64MultiArray, interface.EFFORT, lambda m: self.effort.append(list(m.data)), qos)
        sub(TwistStamped, interface.CMD_VEL,
            lambda m: self.cmd_vel.append((m.twist.linear.x, m.twist.angular.z)), qos)
        sub(PoseStamped, interface.REFERENCE, lambda m: self.reference.append(
            (m.pose.position.x, m.pose.position.y, m.pose.orientation.z,
             m.pose.orientation.w)), qos)
        self.enable_client = self.node.create_client(SetBool, f"/{NODE}/enable")

    def spin_until(self, done, timeout_s: float, what: str) -> float:
        """Spin until done(); the seconds it took (RuntimeError after timeout_s)."""
        start = time.perf_counter()
        while not done():
            if time.perf_counter() - start > timeout_s:
                raise RuntimeError(f"timed out after {timeout_s} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)
        return time.perf_counter() - start

    def spin_for(self, seconds: float) -> None:
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def matched(self, torque: bool = True) -> bool:
        """Whether the node subscribes to odom and publishes control and its command topic
        (the effort, or cmd_vel without torque), and its ~/enable service is up."""
        command = interface.EFFORT if torque else interface.CMD_VEL
        return (self.odom_pub.get_subscription_count() > 0
                and self.node.count_publishers(interface.CONTROL) > 0
                and self.node.count_publishers(command) > 0
                and self.enable_client.service_is_ready())

    def publish_clock(self, t_s: float) -> None:
        message = self._clock()
        message.clock.sec, message.clock.nanosec = interface.stamp_of(t_s)
        self.clock_pub.publish(message)

    def publish_odom(self, t_s: float, state) -> None:
        """Odometry of (x, y, theta, v, omega) stamped t_s, as interface.py lays it out."""
        x, y, theta, v, omega = map(float, state)
        message = self._odometry()
        message.header.stamp.sec, message.header.stamp.nanosec = interface.stamp_of(t_s)
        message.header.frame_id, message.child_frame_id = (interface.ODOM_FRAME,
                                                           interface.BASE_FRAME)
        message.pose.pose.position.x, message.pose.pose.position.y = x, y
        q = message.pose.pose.orientation
        q.x, q.y, q.z, q.w = interface.quaternion_of(theta)
        message.twist.twist.linear.x, message.twist.twist.angular.z = v, omega
        self.odom_pub.publish(message)

    def step(self, t_s: float, state) -> list[float]:
        """Lockstep: odom stamped t_s, then /clock; returns the control row stamped t_s (after
        its effort or cmd_vel, published right after it, has arrived too)."""
        n_commands = len(self.effort) + len(self.cmd_vel)
        self.publish_odom(t_s, state)
        self.publish_clock(t_s)
        self.spin_until(lambda: self.answer(t_s) is not None
                        and len(self.effort) + len(self.cmd_vel) > n_commands,
                        ANSWER_TIMEOUT_S, f"the control of t = {t_s} s")
        return self.answer(t_s)

    def answer(self, t_s: float) -> list[float] | None:
        """The last control row stamped t_s (to the nanosecond), or None."""
        for row in reversed(self.control):
            if interface.stamp_of(row[0]) == interface.stamp_of(t_s):
                return row
        return None

    def enable(self, armed: bool) -> str:
        """Call ~/enable; the response's message."""
        request = self._set_bool.Request()
        request.data = armed
        future = self.enable_client.call_async(request)
        self.spin_until(future.done, ANSWER_TIMEOUT_S, "the ~/enable service")
        assert future.result().success
        return future.result().message

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def main(argv: list[str]) -> int:
    from syntrack.ros.sandbox import require_sandbox

    states_path, dt_s = argv[0], float(argv[1])
    require_sandbox()
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        robot = FakeRobot(context)
        robot.spin_until(robot.matched, MATCH_TIMEOUT_S, "the controller node")
        with open(states_path) as f:
            states = json.load(f)
        for k, state in enumerate(states):
            robot.step(k * dt_s, state)
        print(json.dumps({"control": robot.control, "effort": robot.effort}), flush=True)
        robot.close()
    finally:
        context.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
