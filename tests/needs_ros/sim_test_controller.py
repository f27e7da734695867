"""A small controller node for the sim node's tests (not the real controller node):
`python tests/needs_ros/sim_test_controller.py SCENARIO [--set KEY=VALUE]... [--answer N]
[--disarm-from K]`,
inside the sim's sandbox.

On each odom stamped t_k it recovers what the sim published (the heading from the quaternion,
interface.yaw_of, unwrapped against the previous one), runs the scenario's compiled controller
on it (closed_loop.controlled, the simulator's kernel, on the packed controller row and the
reference table, as sim_plant.compiled_controller), and publishes syntrack/control, then the
effort [left, right]; from step K on (--disarm-from K) the zero command with the status
CONTROL_DISARMED instead. It answers N steps at most (--answer: then it exits, a controller
that dies), and exits once the last step is answered or no odom came for IDLE_S. Prints one JSON
line: the steps answered.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from syntrack import scenario as sc
from syntrack.ros.interface import CONTROL_DISARMED, CONTROL_OK, step_of, unwrapped, yaw_of
from syntrack.ros.sandbox import require_sandbox
from syntrack.ros.sim_link import lockstep_qos
from syntrack.ros.sim_plant import ZERO_COMMAND, PlantRun, compiled_controller
from syntrack.scenario import Setup

IDLE_S = 20.0


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("scenario")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--answer", type=int, default=None)
    p.add_argument("--disarm-from", type=int, default=None)
    args = p.parse_args(argv)
    scenario, label = sc.load(args.scenario, args.overrides)
    run = PlantRun(Setup.of(scenario, label))
    warm = compiled_controller(run)
    warm(0, None, tuple(run.batch.s_init[0]))  # compiled before the first odom
    command_of = compiled_controller(run)  # a fresh memory
    require_sandbox()
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node("syntrack_test_controller")
    executor = EventsExecutor()
    executor.add_node(node)
    qos = lockstep_qos()
    control_pub = node.create_publisher(Float64MultiArray, "syntrack/control", qos)
    effort_pub = node.create_publisher(Float64MultiArray, "effort_controller/commands", qos)
    state = {"theta": None, "answered": 0, "last": time.perf_counter(), "done": False}
    limit = run.n_steps + 1 if args.answer is None else args.answer

    def on_odom(message) -> None:
        t = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        k = step_of(t, run.dt_s)
        q, pose = message.pose.pose.orientation, message.pose.pose.position
        state["theta"] = unwrapped(yaw_of(q.z, q.w), state["theta"])
        seen = (pose.x, pose.y, state["theta"], message.twist.twist.linear.x,
                message.twist.twist.angular.z)
        c = command_of(k, None, seen)
        status = CONTROL_OK
        if args.disarm_from is not None and k >= args.disarm_from:
            c, status = ZERO_COMMAND, CONTROL_DISARMED
        control_pub.publish(Float64MultiArray(data=[k * run.dt_s, *c, status]))
        effort_pub.publish(Float64MultiArray(data=[c.tau_left_cmd_Nm, c.tau_right_cmd_Nm]))
        state["answered"] += 1
        state["last"] = time.perf_counter()
        state["done"] = state["answered"] >= limit

    node.create_subscription(Odometry, "odom", on_odom, qos)
    try:
        while not state["done"] and time.perf_counter() - state["last"] < IDLE_S:
            executor.spin_once(timeout_sec=0.05)
        if args.answer is None:  # let the last messages go out before leaving
            end = time.perf_counter() + 1.0
            while time.perf_counter() < end:
                executor.spin_once(timeout_sec=0.05)
        print(json.dumps({"answered": state["answered"]}), flush=True)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
