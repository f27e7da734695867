"""What syntrack's ROS 2 nodes say to each other and to a robot: topic names, message layouts,
quality of service and the lockstep protocol, declared once for the controller node
(cli/ros_controller.py), the simulated robot (cli/ros_sim.py), `syntrack ros run`'s recorder and
`syntrack score` (which reads a recorded bag back).

Topics (defaults; each node takes the names as parameters, so a robot's own names work):

- `odom` (nav_msgs/msg/Odometry), from the robot (the sim): what the controller sees at t_k,
  header.stamp = t_k, pose x, y and the yaw as a quaternion (0, 0, sin(theta/2),
  cos(theta/2)), twist linear.x = v, angular.z = omega;
- `joint_states` (sensor_msgs/msg/JointState), from the robot: the wheels at t_k, names
  WHEEL_JOINTS, positions [rad], velocities [rad/s];
- `/clock` (rosgraph_msgs/msg/Clock), from the sim: t_k, after the state of step k;
- `effort_controller/commands` (std_msgs/msg/Float64MultiArray), from the controller: the
  wheel torques it commands for [t_k, t_k+1) [N m] in WHEEL_ORDER (ros2_control's
  JointGroupEffortController);
- `cmd_vel` (geometry_msgs/msg/TwistStamped), from the controller: its velocity command at t_k,
  for velocity-level robots (the kinematic law);
- `syntrack/control` (std_msgs/msg/Float64MultiArray), from the controller: CONTROL_FIELDS,
  its Command at t_k (closed_loop.Command) and a status;
- `syntrack/reference` (geometry_msgs/msg/PoseStamped), from the controller: the reference
  pose at t_k;
- `plan` (nav_msgs/msg/Path), to the controller: a path to follow (Nav2's planner_server
  publishes its plans on `plan`), its poses' x, y in the odometry frame, re-planned under the
  scenario's limits when it arrives (ros/path_follow.py; not recorded: not in TOPIC_TYPES).

Lockstep (a simulated robot): the sim publishes odom and joint_states of step k, then /clock;
the controller, on odom stamped t_k, computes step k and publishes syntrack/control, then the
effort (and cmd_vel); the sim waits for both (the control message stamped t_k and the next
effort) before it applies the effort, steps the plant and publishes step k + 1. So the
controller never acts on a stale state, and every message of a period carries t_k.

Heading: odometry carries yaw as a quaternion, so the controller's theta is 2 atan2(z, w),
unwrapped against the previous sample (`yaw_of`, `unwrapped`): within a few ulp of the sim's,
not its bits, which is why a lockstep run matches `syntrack run` to about 1e-12 rather than
bit for bit (docs/ros2.md).

Nothing here imports rclpy at module level: the message types and QoS are imported where they
are used, inside a sandbox (sandbox.require_sandbox) or on a robot.
"""

from __future__ import annotations

import math

ODOM = "odom"
JOINT_STATES = "joint_states"
CLOCK = "/clock"
EFFORT = "effort_controller/commands"
CMD_VEL = "cmd_vel"
CONTROL = "syntrack/control"
REFERENCE = "syntrack/reference"
PATH = "plan"
PATH_TYPE = "nav_msgs/msg/Path"
TOPICS = {"odom": ODOM, "joint_states": JOINT_STATES, "clock": CLOCK, "effort": EFFORT,
          "cmd_vel": CMD_VEL, "control": CONTROL, "reference": REFERENCE}
# the message type of each topic, as rosbags and `ros2 topic` name them
TOPIC_TYPES = {
    ODOM: "nav_msgs/msg/Odometry",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    EFFORT: "std_msgs/msg/Float64MultiArray",
    CMD_VEL: "geometry_msgs/msg/TwistStamped",
    CONTROL: "std_msgs/msg/Float64MultiArray",
    REFERENCE: "geometry_msgs/msg/PoseStamped",
}

ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")
WHEEL_ORDER = ("left", "right")  # the effort array's order (a parameter of both nodes)

# syntrack/control's data: the time of the step, closed_loop.Command's fields in its order,
# and the controller's status (CONTROL_OK, or why it commanded zero effort)
CONTROL_FIELDS = ("t_s", "e_x_m", "e_y_m", "e_theta_rad", "v_cmd_m_s", "omega_cmd_rad_s",
                  "lyapunov", "tau_right_cmd_Nm", "tau_left_cmd_Nm", "status")
CONTROL_OK = 0.0
CONTROL_DISARMED = 1.0  # ~/enable set false
CONTROL_STALE = 2.0  # the watchdog: odometry older than its limit
CONTROL_BAD_INPUT = 3.0  # a non-finite or absurd input
CONTROL_BAD_OUTPUT = 4.0  # the law gave a non-finite command

QOS_DEPTH = 100  # lockstep: reliable, volatile, keep the last QOS_DEPTH (none may be lost)


def stamp_of(t_s: float) -> tuple[int, int]:
    """(sec, nanosec) of a time t_s >= 0 [s], rounded to the nanosecond."""
    ns = round(t_s * 1e9)
    return ns // 1_000_000_000, ns % 1_000_000_000


def seconds_of(sec: int, nanosec: int) -> float:
    """The time [s] of a (sec, nanosec) stamp."""
    return sec + nanosec * 1e-9


def step_of(t_s: float, dt_s: float) -> int:
    """The control step k whose time k dt_s a stamp t_s [s] carries (rounded, so that a
    nanosecond stamp maps back to its step)."""
    return round(t_s / dt_s)


def quaternion_of(theta_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a heading theta [rad] about z."""
    return 0.0, 0.0, math.sin(0.5 * theta_rad), math.cos(0.5 * theta_rad)


def yaw_of(z: float, w: float) -> float:
    """The heading [rad] in (-pi, pi] of a quaternion about z: 2 atan2(z, w), wrapped."""
    yaw = 2.0 * math.atan2(z, w)
    if yaw > math.pi:
        yaw -= 2.0 * math.pi
    elif yaw <= -math.pi:
        yaw += 2.0 * math.pi
    return yaw


def unwrapped(yaw_rad: float, previous_rad: float | None) -> float:
    """The heading [rad] continuous with the previous one (None: the first sample, yaw as it
    is): yaw plus the multiple of 2 pi nearest to previous - yaw."""
    if previous_rad is None:
        return yaw_rad
    return yaw_rad + 2.0 * math.pi * round((previous_rad - yaw_rad) / (2.0 * math.pi))
