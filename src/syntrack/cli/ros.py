"""`syntrack ros controller|sim|run` (the ros extra: syntrack's controller and simulated robot as
ROS 2 nodes, and a recorded lockstep run) and `syntrack score` (a recorded bag scored like a
run; rosbags alone, no rclpy).

Nothing here imports rclpy or the nodes at module level: `syntrack --help` and the other
commands never load ROS 2. The nodes' programs (cli/ros_controller.py, cli/ros_sim.py,
cli/ros_run.py, on syntrack.ros's parts) are imported by their commands, which hand them their
arguments as words (`main(argv)`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from syntrack.cli.common import (
    EXIT_DIVERGED,
    EXIT_OK,
    OUT_RULE,
    add_command,
    add_output_options,
    add_overlay_option,
    add_scenario_options,
    checked_out,
    load_scenario,
    scenario_arguments,
    staged,
    writing,
)
from syntrack.errors import UserError
from syntrack.ros import interface as itf

ROS_EXTRA = "needs the ros extra: pip install 'syntrack[ros]'"


def _ros_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=None,
                   help="the rest of the line goes to ROS 2 as it is (--ros-args -p NAME:=VALUE, "
                   "--params-file FILE, -r FROM:=TO)")


def add_parsers(sub) -> None:
    ros = add_command(sub, "ros", None, "syntrack on ROS 2: the controller, the simulated "
                      "robot, a recorded run (the ros extra)",
                      """syntrack's controllers and its simulated robot as ROS 2 nodes (the ros
                      extra). `controller` and `sim` run one node each (on a robot, or in a
                      sandbox); `run` runs both in one network sandbox, lockstep, records
                      every topic into a bag and writes the run's outputs.""")
    nodes = ros.add_subparsers(dest="ros_command", required=True, metavar="SUBCOMMAND")
    controller = add_command(nodes, "controller", cmd_controller,
                             "the scenario's controller as a ROS 2 node",
                             """Run the scenario's controller as a ROS 2 node: odom (and
                             joint_states) in, wheel efforts (or cmd_vel), syntrack/control and
                             syntrack/reference out; parameters as ROS parameters.""")
    add_scenario_options(controller)
    _ros_args(controller)
    sim = add_command(nodes, "sim", cmd_sim, "the scenario's plant as a simulated robot node",
                      """Run the scenario's plant (with its disturbances, sensors and
                      actuators) as a ROS 2 robot: efforts in; odom, joint_states and /clock
                      out; lockstep (one control period per command) or --realtime. With
                      --out, it writes the run's outputs as `syntrack run` does.""")
    add_scenario_options(sim)
    sim.add_argument("--realtime", action="store_true",
                     help="step on a wall-clock timer at the control rate, not lockstep")
    sim.add_argument("--out", type=Path, default=None, help="write scenario.toml, "
                     "metrics.json, timeseries.csv and figures here when the run ends")
    sim.add_argument("--force", action="store_true",
                     help="replace an existing --out folder that syntrack wrote")
    sim.add_argument("--no-plots", action="store_true", help="write no figures")
    sim.add_argument("--quiet", action="store_true", help="print nothing on success")
    _ros_args(sim)
    run = add_command(nodes, "run", cmd_run, "controller and sim in one sandbox; a bag and "
                      "the run's outputs",
                      """Run the scenario's controller and simulated robot as two processes in
                      one network sandbox (loopback only), lockstep unless --realtime, record
                      every syntrack topic into --out/bag (a rosbag2 bag, MCAP) and write
                      --out as `syntrack run` does: scenario.toml, metrics.json,
                      timeseries.csv, figures, and bag/.""")
    add_scenario_options(run)
    run.add_argument("--out", type=Path, default=None, help="output folder (default "
                     + OUT_RULE.format(suffix="-ros").replace("%", "%%") + ")")
    run.add_argument("--force", action="store_true",
                     help="replace an existing --out folder as a whole (refused without it), "
                     "if it holds only files that its manifest.json says syntrack wrote")
    run.add_argument("--quiet", action="store_true", help="print nothing on success")
    run.add_argument("--realtime", action="store_true",
                     help="the sim steps on a wall-clock timer at the control rate")
    score = add_command(sub, "score", cmd_score, "score a recorded bag like a run: metrics, "
                        "time series, figures",
                        """Score a recorded rosbag2 bag (from `syntrack ros run`, or a real
                        robot with the same topics) against a scenario's reference: write
                        scenario.toml, metrics.json, timeseries.csv and figures into --out,
                        as `syntrack run` does. See docs/commands/score.md for what a bag
                        lacks and how it is filled.""")
    score.add_argument("bag", type=Path, help="the bag's folder (metadata.yaml and its .mcap "
                       "or .db3)")
    score.add_argument("--scenario", required=True, help="the scenario whose reference, "
                       "robot, actuators and metrics window score the bag (a built-in name or "
                       "a TOML file)")
    add_overlay_option(score)
    score.add_argument("--set", dest="overrides", action="append", default=[],
                       metavar="KEY=VALUE", help="override a scenario key, dotted, repeatable")
    score.set_defaults(seed=None, no_disturbance=False)
    add_output_options(score, suffix="-score")
    names = score.add_argument_group("the bag's topics (defaults: syntrack's)")
    for key, help_text in (("odom", "nav_msgs/Odometry: the state the controller saw"),
                           ("joint_states", "sensor_msgs/JointState: the wheel speeds"),
                           ("control", "syntrack's controller's command and errors"),
                           ("effort", "std_msgs/Float64MultiArray: the wheel efforts"),
                           ("cmd_vel", "geometry_msgs/TwistStamped: the velocity command")):
        names.add_argument(f"--{key.replace('_', '-')}-topic", dest=f"{key}_topic",
                           default=itf.TOPICS[key], metavar="NAME",
                           help=f"{help_text} (default {itf.TOPICS[key]})")
    names.add_argument("--wheel-joints", type=_pair, default=itf.WHEEL_JOINTS,
                       metavar="LEFT,RIGHT", help="joint_states' wheel joints (default "
                       f"{','.join(itf.WHEEL_JOINTS)})")
    names.add_argument("--wheel-order", type=_order, default=itf.WHEEL_ORDER,
                       metavar="FIRST,SECOND", help="the efforts' order (default "
                       f"{','.join(itf.WHEEL_ORDER)})")
    names.add_argument("--start-s", type=float, default=None, metavar="SECONDS",
                       help="the stamp of step 0 [s] (default: the first odometry stamp)")


def _pair(text: str) -> tuple[str, str]:
    parts = tuple(p.strip() for p in text.split(","))
    if len(parts) != 2 or not all(parts):
        raise argparse.ArgumentTypeError(f"expected two names, LEFT,RIGHT, got {text!r}")
    return parts


def _order(text: str) -> tuple[str, str]:
    parts = _pair(text)
    if sorted(parts) != ["left", "right"]:
        raise argparse.ArgumentTypeError(f"expected left,right or right,left, got {text!r}")
    return parts


def node_words(args, *flags: str) -> list[str]:
    """The node's command words of a `ros controller|sim` line: the scenario with its --set,
    --seed and --no-disturbance, the given flags where set (--realtime, --out DIR, ...) and
    --ros-args with the rest."""
    words = scenario_arguments(args)
    for flag in flags:
        value = getattr(args, flag.lstrip("-").replace("-", "_"))
        if value is True:
            words.append(flag)
        elif value not in (None, False):
            words += [flag, str(value)]
    if args.ros_args is not None:
        words += ["--ros-args", *args.ros_args]
    return words


def cmd_controller(args) -> int:
    require_module("rclpy", "ros controller")
    from syntrack.cli.ros_controller import main

    return main(node_words(args))


def cmd_sim(args) -> int:
    require_module("rclpy", "ros sim")
    from syntrack.cli.ros_sim import main

    return main(node_words(args, "--realtime", "--out", "--force", "--no-plots", "--quiet"))


def cmd_run(args) -> int:
    require_module("rclpy", "ros run")
    require_module("rosbags", "ros run")
    from syntrack.cli.ros_run import ros_run

    return ros_run(args)


def require_module(name: str, command: str) -> None:
    """A UserError (one line) unless `name` can be imported: the ros extra is missing."""
    import importlib.util

    if importlib.util.find_spec(name) is None:
        raise UserError(f"syntrack {command}: {ROS_EXTRA} (no {name})")


def cmd_score(args) -> int:
    require_module("rosbags", "score")
    from syntrack.cli.run import write_run
    from syntrack.ros.score import BagTopics, score_bag
    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)  # --scenario, --set (no --seed: set_defaults)
    setup = Setup.of(scenario, label)
    if not args.bag.is_dir():
        raise UserError(f"{args.bag}: no such bag folder")
    out = checked_out(args, scenario, "-score")
    topics = BagTopics(odom=args.odom_topic, joint_states=args.joint_states_topic,
                       control=args.control_topic, effort=args.effort_topic,
                       cmd_vel=args.cmd_vel_topic, wheel_joints=args.wheel_joints,
                       wheel_order=args.wheel_order)
    with staged(args, out) as stage:
        result, notes = score_bag(args.bag, setup, topics, args.start_s)
        with writing(out):
            write_run(result, scenario, stage.path, plots=not args.no_plots)
        stage.publish()
    m = result.metrics
    if not args.quiet:
        for note in notes:
            print(f"syntrack score: {note}", file=sys.stderr)
        print(f"{scenario.name}: {args.bag} scored over {result.t_s.size} steps -> {out}")
        print(f"  position RMSE   whole {m.whole['rmse_position_m']:.4g} m   steady "
              f"{m.steady['rmse_position_m']:.4g} m")
    if m.diverged:
        print(f"syntrack score: the run diverged at t = {m.diverged_at_s:g} s: "
              f"{m.divergence_cause}; scored up to then in {out}", file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK

