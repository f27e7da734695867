"""`syntrack ros controller SCENARIO`: the scenario's controller, any registered kind, as a ROS 2
node (`python -m syntrack.cli.ros_controller SCENARIO [--set KEY=VALUE]... [--ros-args ...]`).

On each odometry message (interface.ODOM, stamped t_k) it runs the controller of step
k = interface.step_of(t_k, dt_s) (control_law.ControlLaw: the simulator's numba kernel or the C
library, `controller_impl`) and publishes, in this order, syntrack/control (CONTROL_FIELDS),
the wheel efforts (a torque controller; WHEEL_ORDER, a parameter) or cmd_vel (the kinematic
law), and syntrack/reference, every message stamped t_k. It runs on message time: the stamps,
and the node's clock (/clock with use_sim_time) for its watchdog, never the wall clock, except
for the wall-clock watchdog and the idle timeout.

Safety (each outcome's status in syntrack/control; the counts printed as one JSON line on exit):
- watchdog: odometry older than watchdog_periods control periods by the node's clock, or none
  received for watchdog_wall_s on the wall clock: zero effort (repeated each period), a
  warning and one count per stale spell (CONTROL_STALE); fresh odometry resumes control;
- a stamp earlier than the last (a simulator reset): the controller's memory is reset;
- odometry that is not finite or not plausible (control_law.seen_of), or a stamp outside the
  scenario's reference: zero effort and a count (CONTROL_BAD_INPUT); a non-finite command: zero
  effort, a count and the memory reset (CONTROL_BAD_OUTPUT);
- `~/enable` (std_srvs/srv/SetBool) disarms (zero effort, CONTROL_DISARMED) and arms it again
  (the memory reset); it starts armed.

A nav_msgs/Path on interface.PATH (`plan`, Nav2's) replaces the reference: it is planned when
it arrives, from the robot's last odometry position, under the scenario's path settings
(ros/path_follow.py), and followed from the next control period, its time starting at 0 there;
a path that cannot be planned is logged (one line) and ignored, the reference kept. Time
jumping back returns to the scenario's reference.

Parameters: parameters.py (the node's own, and scenario keys one to one). It refuses to start
outside the network sandbox unless SYNTRACK_ROS_NETWORK=host (sandbox.require_network).
"""

from __future__ import annotations

import json
import sys
import time

from syntrack.cli.common import (
    Parser,
    Terminated,
    add_scenario_options,
    load_scenario,
    sigterm_raises,
)
from syntrack.errors import UserError
from syntrack.ros import interface
from syntrack.ros.control_law import ZERO_COMMAND, ControlLaw, seen_of
from syntrack.ros.parameters import settings_of, split
from syntrack.ros.sandbox import NotSandboxedError, require_network

NODE_NAME = "syntrack_controller"
PROG = "syntrack ros controller"
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
SPIN_S = 0.05  # the longest one spin of the executor waits [s] (shorter: the wall-clock check's)


class Counts:
    """What the node counted: control steps run, stale spells, bad inputs, bad outputs, resets
    (time jumping back), repeated stamps dropped, steps disarmed, paths followed and paths
    ignored."""

    def __init__(self):
        self.steps = self.stale = self.bad_input = self.bad_output = 0
        self.resets = self.repeated = self.disarmed = 0
        self.paths = self.bad_paths = 0

    def as_dict(self) -> dict:
        return dict(vars(self))


class ControllerNode:
    """The node's subscriptions, publishers, service and watchdogs around a ControlLaw."""

    def __init__(self, node, law: ControlLaw, settings):
        from builtin_interfaces.msg import Time
        from geometry_msgs.msg import PoseStamped, TwistStamped
        from nav_msgs.msg import Odometry, Path
        from rclpy.clock import Clock, ClockType
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray
        from std_srvs.srv import SetBool

        self.node, self.law, self.settings = node, law, settings
        self.log = node.get_logger()
        self.counts = Counts()
        self.armed = True
        self.stale = False
        self.done = False
        self.last_t_s: float | None = None  # the stamp of the last odometry
        self.origin_s: float | None = 0.0 if settings.reference_origin == "stamp_zero" else None
        self.last_wall_s: float | None = None  # when it arrived (monotonic)
        self.theta_rad: float | None = None  # the last heading seen, for the unwrap
        self.robot_xy_m: tuple[float, float] | None = None  # the last position seen
        self.bad_streak = False
        self.clock_seen_ns: int | None = None
        self.active_wall_s: float | None = None
        qos = QoSProfile(depth=interface.QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._array, self._pose, self._twist = Float64MultiArray, PoseStamped, TwistStamped
        self._time = Time
        self.control_pub = node.create_publisher(Float64MultiArray, settings.control_topic, qos)
        if law.produces_torque:
            self.effort_pub = node.create_publisher(Float64MultiArray, settings.effort_topic, qos)
        else:
            self.cmd_vel_pub = node.create_publisher(TwistStamped, settings.cmd_vel_topic, qos)
        self.reference_pub = node.create_publisher(PoseStamped, settings.reference_topic, qos)
        node.create_subscription(Odometry, settings.odom_topic, self.on_odom, qos)
        node.create_subscription(Path, settings.path_topic, self.on_path, qos)
        node.create_service(SetBool, "~/enable", self.on_enable)
        node.create_timer(law.dt_s, self.check_clock)  # the node's clock: /clock when simulated
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        checks = [s for s in (settings.watchdog_wall_s, settings.idle_timeout_s) if s > 0]
        self.spin_s = SPIN_S
        if checks:
            node.create_timer(min(checks) / 4, self.check_wall, clock=steady)
            # the events executor's spin_once runs a due timer only when it returns, so a wait
            # longer than the check's period would delay the watchdog by up to that wait
            self.spin_s = min(SPIN_S, min(checks) / 4)

    # --- inputs -----------------------------------------------------------------------------

    def on_odom(self, msg) -> None:
        stamp = msg.header.stamp
        t_s = interface.seconds_of(stamp.sec, stamp.nanosec)
        self.last_wall_s = self.active_wall_s = time.monotonic()
        if self.last_t_s is not None and t_s <= self.last_t_s:
            if t_s == self.last_t_s:
                self.counts.repeated += 1
                return
            self.counts.resets += 1
            self.log.warning(f"time jumped back from {self.last_t_s:.9f} s to {t_s:.9f} s: "
                             "the controller's memory is reset")
            self.law.reset()
            self.theta_rad = self.robot_xy_m = None
            if self.law.path is not None:
                self.law.unfollow()
                self.log.warning("the path is dropped: back to the scenario's reference")
            if self.settings.reference_origin != "stamp_zero":
                self.origin_s = None
        self.last_t_s = t_s
        if self.origin_s is None:
            self.origin_s = t_s
        if self.stale:
            self.stale = False
            self.log.info(f"fresh odometry at {t_s:.9f} s: control resumes")
        p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        seen = seen_of(p.x, p.y, q.z, q.w, tw.linear.x, tw.angular.z, self.theta_rad)
        k = self.law.step_of(t_s - self.origin_s)
        problem = seen.problem or (None if k is not None else
                                   f"stamp {t_s:.9f} s is outside the scenario's reference")
        if problem is not None:
            self.counts.bad_input += 1
            if not self.bad_streak:
                self.log.error(f"{problem}: zero effort")
            self.bad_streak = True
            self.publish(t_s, stamp, ZERO_COMMAND, interface.CONTROL_BAD_INPUT, k)
            return
        self.bad_streak = False
        self.theta_rad = seen.state[2]
        self.robot_xy_m = seen.state[:2]
        if not self.armed:
            self.counts.disarmed += 1
            self.publish(t_s, stamp, ZERO_COMMAND, interface.CONTROL_DISARMED, k)
            return
        ok, command = self.law.step(k, seen.state)
        self.counts.steps += 1
        if not ok:
            self.counts.bad_output += 1
            self.log.error(f"the controller's command at {t_s:.9f} s is not finite: zero "
                           "effort, its memory reset")
            self.publish(t_s, stamp, command, interface.CONTROL_BAD_OUTPUT, k)
            return
        self.publish(t_s, stamp, command, interface.CONTROL_OK, k)

    def on_path(self, msg) -> None:
        from syntrack.ros.path_follow import PathFollowing, path_points, received_reference

        try:
            reference = received_reference(self.law.scenario_reference, path_points(msg.poses),
                                           self.robot_xy_m, self.settings.path_max_start_gap_m)
            path = PathFollowing.of(reference, self.law.dt_s)
        except UserError as exc:
            self.counts.bad_paths += 1
            self.log.error(f"path of {len(msg.poses)} poses ignored: {exc}")
            return
        self.law.follow(path)
        self.counts.paths += 1
        self.log.info(f"path of {len(msg.poses)} poses planned: {path.duration_s:.6g} s to its "
                      "end, followed from the next control period")

    def on_enable(self, request, response):
        if request.data and not self.armed:
            self.law.reset()  # its memory is from before the pause
        self.armed = bool(request.data)
        response.success = True
        response.message = "armed" if self.armed else "disarmed: zero effort"
        self.log.info(response.message)
        return response

    # --- watchdogs --------------------------------------------------------------------------

    def stop(self, why: str) -> None:
        """Zero effort now (status CONTROL_STALE), stamped with the node's clock; the warning
        and the count once per stale spell."""
        now_ns = self.node.get_clock().now().nanoseconds
        sec, nanosec = divmod(now_ns, 1_000_000_000)
        stamp = self._time(sec=int(sec), nanosec=int(nanosec))
        # the zero first: rclpy's first log call from a line costs some 25 ms (it inspects
        # the caller's frame), and a stale spell is rare, so it is often that first call
        self.publish(now_ns * 1e-9, stamp, ZERO_COMMAND, interface.CONTROL_STALE, None)
        if not self.stale:
            self.stale = True
            self.counts.stale += 1
            self.log.warning(f"{why}: zero effort until fresh odometry")

    def check_clock(self) -> None:
        """Each control period of the node's clock: odometry older than watchdog_periods?"""
        now_ns = self.node.get_clock().now().nanoseconds
        if now_ns != self.clock_seen_ns:
            self.clock_seen_ns, self.active_wall_s = now_ns, time.monotonic()
        if self.last_t_s is None:
            return
        age_s = now_ns * 1e-9 - self.last_t_s
        # half a period of slack: a stamp's rounding to the nanosecond is not a late message
        if age_s > (self.settings.watchdog_periods + 0.5) * self.law.dt_s:
            self.stop(f"odometry {age_s:.6g} s old by the node's clock")

    def check_wall(self) -> None:
        """On the wall clock: no odometry for watchdog_wall_s, or nothing moving (neither
        odometry nor the clock) for idle_timeout_s since the first message (ends the node)."""
        now = time.monotonic()
        now_ns = self.node.get_clock().now().nanoseconds
        if self.active_wall_s is not None and now_ns != self.clock_seen_ns:
            self.clock_seen_ns, self.active_wall_s = now_ns, now
        wall, idle = self.settings.watchdog_wall_s, self.settings.idle_timeout_s
        if wall > 0 and self.last_wall_s is not None and now - self.last_wall_s > wall:
            self.stop(f"no odometry for {now - self.last_wall_s:.3g} s of wall-clock time")
        if idle > 0 and self.active_wall_s is not None and now - self.active_wall_s > idle:
            self.log.info(f"neither odometry nor the clock moved for {idle:g} s: exiting")
            self.done = True

    # --- outputs ----------------------------------------------------------------------------

    def publish(self, t_s: float, stamp, command, status: float, k: int | None) -> None:
        """syntrack/control, then the effort or cmd_vel, then (with a reference row k) the
        reference pose, stamped `stamp`."""
        self.control_pub.publish(self._array(data=[t_s, *map(float, command), status]))
        if self.law.produces_torque:
            wheel = {"left": command.tau_left_cmd_Nm, "right": command.tau_right_cmd_Nm}
            self.effort_pub.publish(self._array(
                data=[float(wheel[name]) for name in self.settings.wheel_order]))
        else:
            twist = self._twist()
            twist.header.stamp, twist.header.frame_id = stamp, interface.BASE_FRAME
            twist.twist.linear.x = float(command.v_cmd_m_s)
            twist.twist.angular.z = float(command.omega_cmd_rad_s)
            self.cmd_vel_pub.publish(twist)
        if k is not None:
            x_r, y_r, theta_r = self.law.reference_pose(k)
            pose = self._pose()
            pose.header.stamp, pose.header.frame_id = stamp, interface.ODOM_FRAME
            pose.pose.position.x, pose.pose.position.y = x_r, y_r
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = interface.quaternion_of(theta_r)
            self.reference_pub.publish(pose)


def parse(argv: list[str]):
    """(the parsed SCENARIO and --set options, the ROS arguments from --ros-args on)."""
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    parser = Parser(prog=PROG, description="the scenario's controller as a ROS 2 node")
    add_scenario_options(parser)
    return parser.parse_args(argv[:cut]), argv[cut:]


def _parameter_values(node) -> dict:
    return {name: p.value for name, p in node.get_parameters_by_prefix("").items()}


def _run(args, ros_args: list[str]) -> dict:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor

    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)  # a bad scenario or --set before ROS starts
    require_network()
    try:
        rclpy.init(args=[PROG, *ros_args])
    except Exception as exc:  # rcl's argument parser: a malformed --ros-args
        raise UserError(f"--ros-args: {str(exc).splitlines()[0]}") from None
    try:
        node = rclpy.create_node(NODE_NAME, allow_undeclared_parameters=True,
                                 automatically_declare_parameters_from_overrides=True)
        own, assignments = split(_parameter_values(node))
        settings = settings_of(own)
        if assignments:
            scenario, label = load_scenario(args, assignments)
        controller = ControllerNode(node, ControlLaw(Setup.of(scenario, label)), settings)
        executor = EventsExecutor()
        executor.add_node(node)
        try:
            while rclpy.ok() and not controller.done:
                executor.spin_once(timeout_sec=controller.spin_s)
        except (KeyboardInterrupt, Terminated, ExternalShutdownException):
            pass
        executor.shutdown()
        node.destroy_node()
        return controller.counts.as_dict()
    finally:
        rclpy.try_shutdown()


def main(argv: list[str]) -> int:
    """Run the node until idle_timeout_s, SIGINT or SIGTERM: 0; a user's mistake (scenario,
    --set, a parameter's name or type, outside the sandbox): 2 with one line; 1 a failure."""
    try:
        with sigterm_raises():  # until rclpy.init, which then handles SIGINT and SIGTERM
            args, ros_args = parse(argv)
            counts = _run(args, ros_args)
    except (UserError, NotSandboxedError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (KeyboardInterrupt, Terminated):
        return EXIT_OK
    print(json.dumps({"counts": counts}), flush=True)
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
