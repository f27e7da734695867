"""`syntrack ros sim SCENARIO`: the scenario's plant as a ROS 2 robot node, its controller
another node (cli/ros_controller.py, or a robot's own).

    python -m syntrack.cli.ros_sim SCENARIO [--set KEY=VALUE]... [--seed N]
        [--no-disturbance] [--realtime] [--out DIR] [--force] [--no-plots] [--quiet]
        [--ros-args ...]

The plant, its disturbances, sensors and actuators run as `syntrack run` runs them
(sim_plant.py, on the episode driver); the controller's commands come over ROS (sim_link.py).
Before step 0 the sim waits for the controller to be matched (parameter match_timeout_s, then
one line and exit 1). The run ends after the scenario's last step (k = n_steps): exit 0, or
3 when the plant diverged (as `syntrack run`). With --out the run's folder is written as
`syntrack run` writes it (cli/run.py write_run), staged (never partial; --force replaces).

Modes:
- lockstep (default): the state of step k (odom, joint_states, then /clock) is published and
  the plant waits for step k's command before it steps; no command within command_timeout_s
  (the controller is lost): one line, exit 1, nothing written.
- --realtime: step 0 waits for its command as in lockstep (the first messages after discovery
  can take 0.15 s), then a period of dt_s on the wall clock; the latest command at the
  period's end is applied (a step whose own command had not come is counted late; a period
  that starts a whole period late restarts the clock, an overrun); after stale_periods
  periods without any new command the plant runs on zero effort until one comes, and the run
  goes on to its end. The loop period's and the effort round trip's p50, p99 and max, and the
  counts, go to stderr as one JSON line and, with --out, into DIR/realtime.json.

ROS parameters (`--ros-args -p NAME:=VALUE` or --params-file): match_timeout_s (30.0),
command_timeout_s (10.0), stale_periods (10), odom_subscribers (1; `syntrack ros run` passes 2,
its recorder listening too), the topic names odom_topic, joint_states_topic,
clock_topic, effort_topic, control_topic (interface.py's), wheel_order (["left", "right"]).
"""

from __future__ import annotations

import json
import sys
import time

from syntrack.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_OK,
    EXIT_USAGE,
    INTERRUPTS,
    Parser,
    add_output_options,
    add_scenario_options,
    check_out,
    exit_code,
    load_scenario,
    sigterm_raises,
    staged,
    writing,
)
from syntrack.errors import UserError
from syntrack.ros.interface import TOPICS, WHEEL_ORDER
from syntrack.ros.sandbox import NotSandboxedError, require_network
from syntrack.ros.sim_plant import PlantRun, compiled_controller, period_of

PROG = "syntrack ros sim"
NODE_NAME = "syntrack_sim"
ROS_ARGS = "--ros-args"
# odom_subscribers: the subscriptions on odom to wait for before step 0 (the controller's,
# and `syntrack ros run`'s recorder's: 2 there, so that the recorder cannot stand in for it)
DEFAULTS = {"match_timeout_s": 30.0, "command_timeout_s": 10.0, "stale_periods": 10,
            "odom_subscribers": 1,
            "wheel_order": list(WHEEL_ORDER),
            **{f"{name}_topic": TOPICS[name]
               for name in ("odom", "joint_states", "clock", "effort", "control")}}
REALTIME_FILE = "realtime.json"


def parser() -> Parser:
    p = Parser(prog=PROG, description="The scenario's plant as a ROS 2 robot node.")
    add_scenario_options(p)
    add_output_options(p)
    p.add_argument("--realtime", action="store_true",
                   help="step on the wall clock at 1/dt_s (default: lockstep)")
    return p


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """(our arguments, the ROS arguments from --ros-args on, that flag included)."""
    if ROS_ARGS in argv:
        i = argv.index(ROS_ARGS)
        return argv[:i], argv[i:]
    return list(argv), []


def warm_up(setup) -> None:
    """Compile (or load) the stages (closed_loop.before_control, after_control) and the plant's
    step on a throwaway run, before the controller waits on the first step."""
    scratch = PlantRun(setup)
    with scratch.episode() as episode:
        _, tau_r, tau_l, d1, d2, *_ = period_of(scratch, compiled_controller(scratch))(
            0, episode.state)
        episode.apply(tau_r, tau_l, d1, d2)
        episode.step()


def parameters(node) -> dict:
    """The node's parameters (DEFAULTS' names), declared; a wrong type is a UserError."""
    from rclpy.exceptions import InvalidParameterTypeException, ParameterException

    values = {}
    try:
        for name, default in DEFAULTS.items():
            values[name] = node.declare_parameter(name, default).value
    except (InvalidParameterTypeException, ParameterException) as exc:
        raise UserError(f"{PROG}: parameter {name}: {exc}") from None
    order = list(values["wheel_order"])
    if sorted(order) != ["left", "right"]:
        raise UserError(f"{PROG}: parameter wheel_order: expected left and right, got {order}")
    for name in ("stale_periods", "odom_subscribers"):
        if not values[name] >= 1:
            raise UserError(f"{PROG}: parameter {name}: expected an integer >= 1")
    return values


def main(argv: list[str]) -> int:
    ours, ros_args = split_ros_args(argv)
    try:
        args = parser().parse_args(ours)
        from syntrack.controllers import registry
        from syntrack.scenario import Setup

        scenario, label = load_scenario(args)
        setup = Setup.of(scenario, label)
        run = PlantRun(setup)
        out = None if args.out is None else check_out(args.out, args.force)
        require_network()
    except (UserError, NotSandboxedError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    warm_up(setup)
    torque_law = registry.get(scenario.controller.kind).produces_torque
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    # SIGINT and SIGTERM end the run, the staging folder removed (nothing partial written)
    with sigterm_raises():
        rclpy.init(args=[NODE_NAME, *ros_args], signal_handler_options=SignalHandlerOptions.NO)
        try:
            return _serve(args, run, out, torque_law)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except INTERRUPTS as exc:
            return exit_code(exc)
        finally:
            rclpy.try_shutdown()


def _serve(args, run: PlantRun, out, torque_law: bool) -> int:
    import rclpy
    from rclpy.experimental import EventsExecutor

    from syntrack.ros.sim_link import (
        ControllerLost,
        RealtimeStats,
        SimLink,
        lockstep_controller,
        realtime_controller,
    )

    node = rclpy.create_node(NODE_NAME)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        p = parameters(node)
        topics = {name: p[f"{name}_topic"] for name in
                  ("odom", "joint_states", "clock", "effort", "control")}
        link = SimLink(node, executor, topics, p["wheel_order"], run.dt_s, torque_law,
                       int(p["odom_subscribers"]))
        stats = RealtimeStats() if args.realtime else None
        timeout_s = float(p["command_timeout_s"])
        command_of = (realtime_controller(link, stats, int(p["stale_periods"]), timeout_s)
                      if stats else lockstep_controller(link, timeout_s))
        try:
            link.wait_matched(float(p["match_timeout_s"]))
            return _run_and_write(args, run, out, command_of, stats, link)
        except ControllerLost as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return EXIT_FAILED
    finally:
        executor.shutdown()
        node.destroy_node()


def _run_and_write(args, run: PlantRun, out, command_of, stats, link) -> int:
    scenario = run.setup.scenario
    if out is None:
        result = _timed(args, run, command_of)
        summary = stats and stats.summary(link, run.n_steps + 1)
    else:
        from syntrack.cli.run import write_run

        with staged(args, out) as stage:
            result = _timed(args, run, command_of)
            summary = stats and stats.summary(link, run.n_steps + 1)
            with writing(out):
                write_run(result, scenario, stage.path, plots=not args.no_plots)
                if summary:
                    (stage.path / REALTIME_FILE).write_text(json.dumps(summary, indent=2) + "\n")
            stage.publish()
    if summary:
        print(json.dumps({"realtime": summary}), file=sys.stderr)
    m = result.metrics
    if m.diverged:
        print(f"{PROG}: {scenario.name} diverged at t = {m.diverged_at_s:g} s: "
              f"{m.divergence_cause}", file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK


def _timed(args, run: PlantRun, command_of):
    """The run (a RunResult), its periods per second on stderr unless --quiet."""
    from syntrack.ros.sim_plant import run_with

    started = time.perf_counter()
    result = run_with(run, command_of).run(0)
    elapsed = time.perf_counter() - started
    if not args.quiet:
        n = int(result.metrics.diverged_at_s / run.dt_s) if result.metrics.diverged else \
            run.n_steps + 1
        mode = "real time" if args.realtime else "lockstep"
        print(f"{PROG}: {n} periods in {elapsed:.3f} s ({n / elapsed:.0f} periods/s, {mode})",
              file=sys.stderr)
    return result


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
