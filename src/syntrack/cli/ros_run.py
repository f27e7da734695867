"""`syntrack ros run`: the controller node and the simulated robot as two processes in one network
sandbox, the bag recorder (recorder.py) in this process, and the run's outputs staged.

Outside a sandbox the command re-executes itself inside a fresh one (sandbox.sandboxed), after
its arguments and --out are checked, so that the recorder, the sim and the controller share it.
In it, in order: the recorder's node subscribes to every topic of interface.TOPIC_TYPES into
STAGE/bag; the controller starts (`python -m syntrack.cli.ros_controller SCENARIO --set ...
--ros-args CONTROLLER_ROS_ARGS`) and the recorder waits until it has matched the controller's
publishers; the sim starts (`python -m syntrack.cli.ros_sim ... --out STAGE/sim`), the
recorder waits until it has matched the sim's publishers, and the sim then runs the scenario
(it waits for its own peers before its first message). When the sim exits 0 (or 3, the plant
diverged: its outputs up to then, exit 3), the recorder waits for the controller's answer to
the last state, the controller is stopped (SIGINT), the recorder takes what is still in flight
(until QUIET_S without a message), the sim's run files
are moved to the top of the staging folder beside bag/, and the folder is published
(outputs.StagedFolder: never partial). A child that fails or exits early: one line naming it
and its last line on stderr, exit 1, nothing written.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from syntrack.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_OK,
    checked_out,
    load_scenario,
    overlay_arguments,
    staged,
)
from syntrack.outputs import MANIFEST
from syntrack.ros import interface as itf
from syntrack.ros.sandbox import in_sandbox, require_sandbox, sandboxed

MATCH_TIMEOUT_S = 60.0  # a node's start (imports, numba's cache) plus discovery
QUIET_S = 0.5  # after the sim's exit: no message for this long ends the recording
QUIET_LIMIT_S = 20.0
STOP_TIMEOUT_S = 10.0  # the controller's exit after SIGINT, then SIGKILL
# the topics each node surely publishes (a velocity-level controller has no effort topic);
# its other publishers match in the same discovery exchange, MATCH_GRACE_S at most later
SIM_TOPICS = (itf.ODOM, itf.CLOCK)
CONTROLLER_TOPICS = (itf.CONTROL,)
MATCH_GRACE_S = 0.2
NODE_MODULES = {"controller": "syntrack.cli.ros_controller", "sim": "syntrack.cli.ros_sim"}
# the controller's parameters under a simulated robot: its clock is the sim's /clock (without
# it the sim's stamps from zero look decades old to the watchdog); in lockstep, no wall-clock
# watchdog (the sim may pause longer than it between steps, and its zero efforts would then
# arrive between them: docs/ros2.md)
CONTROLLER_ROS_ARGS = {False: ["--ros-args", "-p", "use_sim_time:=true", "-p",
                               "watchdog_wall_s:=0.0"],
                       True: ["--ros-args", "-p", "use_sim_time:=true"]}


class ChildFailed(Exception):
    """A node process failed (its one-line message)."""


@dataclass
class Child:
    """A node process: its name (controller, sim), the Popen, its stderr's file."""

    name: str
    process: subprocess.Popen
    stderr_path: Path

    def last_line(self) -> str:
        lines = [ln for ln in self.stderr_path.read_text(errors="replace").splitlines()
                 if ln.strip()]
        return lines[-1].strip() if lines else "(nothing on stderr)"

    def failed(self, what: str) -> ChildFailed:
        return ChildFailed(f"the {self.name} node {what} (exit {self.process.returncode}): "
                           f"{self.last_line()}")


def node_argv(name: str, words: list[str]) -> list[str]:
    """The command that starts node `name` (NODE_MODULES) with its words."""
    return [sys.executable, "-m", NODE_MODULES[name], *words]


def scenario_sets(args) -> list[str]:
    """The --set words the nodes take for the scenario of `ros run`'s arguments (--seed and
    --no-disturbance as the --set they stand for, cli.common.load_scenario's)."""
    sets = list(args.overrides)
    if args.seed is not None:
        sets.append(f"seed={args.seed}")
    if args.no_disturbance:
        sets += ["disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false"]
    return [w for s in sets for w in ("--set", s)]


def reexec_words(args, out: Path) -> list[str]:
    """`syntrack ros run`'s own words, for its re-execution in a sandbox."""
    from syntrack.cli.common import scenario_arguments

    words = ["ros", "run", *scenario_arguments(args), "--out", str(out)]
    return words + [f"--{f}" for f in ("realtime", "force", "quiet") if getattr(args, f)]


def ros_run(args, node_commands=node_argv) -> int:
    """Run `syntrack ros run` (module docstring); node_commands(name, words) gives each node's
    argv (tests put stand-ins there)."""
    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)
    setup = Setup.of(scenario, label)
    out = checked_out(args, scenario, "-ros")
    if not in_sandbox():
        for tool in ("unshare", "ip"):
            if shutil.which(tool) is None:
                print(f"syntrack ros run: the network sandbox needs `{tool}`, which is not on "
                      "PATH", file=sys.stderr)
                return EXIT_FAILED
        argv = sandboxed([sys.executable, "-m", "syntrack", *reexec_words(args, out)])
        sys.stdout.flush()
        sys.stderr.flush()
        os.execvp(argv[0], argv)
    words = [args.scenario if not Path(args.scenario).is_file()
             else str(Path(args.scenario).resolve()), *overlay_arguments(args, resolved=True),
             *scenario_sets(args)]
    with staged(args, out) as stage, tempfile.TemporaryDirectory(prefix="syntrack-ros-") as logs:
        try:
            rate, sim_code = record_run(stage.path, words, args.realtime, setup.n_steps,
                                        Path(logs), node_commands, args.quiet)
            gather_run_files(stage.path / "sim", stage.path)
        except ChildFailed as exc:
            print(f"syntrack ros run: {exc}", file=sys.stderr)
            return EXIT_FAILED
        stage.publish()
    if sim_code == EXIT_DIVERGED:
        print(f"syntrack ros run: {scenario.name} diverged (the sim's metrics.json says when "
              f"and why); outputs up to then in {out}", file=sys.stderr)
        return EXIT_DIVERGED
    if not args.quiet:
        mode = "in real time" if args.realtime else "lockstep"
        print(f"{scenario.name}: {setup.n_steps} periods {mode} at {rate:.0f} periods/s -> "
              f"{out} (bag/: every topic)")
    return EXIT_OK


def _start(name: str, argv: list[str], logs: Path) -> Child:
    stderr_path = logs / f"{name}.stderr"
    with open(stderr_path, "wb") as err, open(logs / f"{name}.stdout", "wb") as stdout:
        process = subprocess.Popen(argv, stdout=stdout, stderr=err, stdin=subprocess.DEVNULL)
    return Child(name, process, stderr_path)


def _stop(child: Child) -> None:
    if child.process.poll() is None:
        child.process.send_signal(signal.SIGINT)
        try:
            child.process.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.process.kill()
            child.process.wait()


def _wait_matched(executor, recorder, topics, children: list[Child]) -> None:
    start = time.monotonic()
    while not recorder.matched(topics):
        for child in children:
            if child.process.poll() is not None:
                raise child.failed("exited before the run started")
        if time.monotonic() - start > MATCH_TIMEOUT_S:
            raise ChildFailed(f"the {children[-1].name} node's topics ({', '.join(topics)}) "
                              f"did not reach the recorder within {MATCH_TIMEOUT_S:g} s")
        executor.spin_once(timeout_sec=0.02)
    grace_end = time.monotonic() + MATCH_GRACE_S
    while time.monotonic() < grace_end:
        executor.spin_once(timeout_sec=0.02)


def record_run(stage: Path, words: list[str], realtime: bool, n_steps: int, logs: Path,
               node_commands=node_argv, quiet: bool = False) -> tuple[float, int]:
    """Run the two nodes and record stage/bag (module docstring); the sim writes stage/sim.
    Returns the periods per second between the first and the last odometry recorded and the
    sim's exit code (EXIT_OK, or EXIT_DIVERGED: the plant diverged, its outputs up to then).
    A child that fails: ChildFailed."""
    require_sandbox()
    import rclpy
    from rclpy.experimental import EventsExecutor

    from syntrack.ros.bag import BagWriter
    from syntrack.ros.recorder import Recorder

    context = rclpy.Context()
    rclpy.init(context=context)
    children: list[Child] = []
    try:
        node = rclpy.create_node("syntrack_recorder", context=context)
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        with BagWriter(stage / "bag", itf.TOPIC_TYPES) as bag:
            recorder = Recorder(node, bag)
            children.append(_start("controller", node_commands(
                "controller", [*words, *CONTROLLER_ROS_ARGS[realtime]]), logs))
            _wait_matched(executor, recorder, CONTROLLER_TOPICS, children)
            sim_words = [*words, *(["--realtime"] if realtime else []), "--out",
                         str(stage / "sim"), "--ros-args", "-p", "odom_subscribers:=2"]
            children.append(_start("sim", node_commands("sim", sim_words), logs))
            controller, sim = children
            _wait_matched(executor, recorder, SIM_TOPICS, children)
            while sim.process.poll() is None:
                executor.spin_once(timeout_sec=0.05)
                if controller.process.poll() is not None:
                    raise controller.failed("exited while the sim ran")
            if sim.process.returncode not in (EXIT_OK, EXIT_DIVERGED):
                raise sim.failed("failed")
            # the controller's answer to the last state, then the controller stopped (in real
            # time its watchdog would go on publishing zero efforts), then what is in flight
            limit = time.monotonic() + QUIET_LIMIT_S
            while (recorder.count(itf.CONTROL) < recorder.count(itf.ODOM)
                   and time.monotonic() < limit):
                executor.spin_once(timeout_sec=0.05)
            _stop(controller)
            while recorder.quiet_for_s() < QUIET_S and time.monotonic() < limit:
                executor.spin_once(timeout_sec=0.05)
            got = recorder.count(itf.ODOM)
            if got < n_steps + 1 and not quiet:
                print(f"syntrack ros run: the bag holds {got} {itf.ODOM} messages of the run's "
                      f"{n_steps + 1} steps (the recorder missed some)", file=sys.stderr)
            span_s = (recorder.last_ns.get(itf.ODOM, 0) - recorder.first_ns.get(itf.ODOM, 0)) * 1e-9
        executor.shutdown()
        node.destroy_node()
        return n_steps / span_s if span_s > 0 else float("nan"), sim.process.returncode
    finally:
        for child in children:
            _stop(child)
        context.try_shutdown()


def gather_run_files(sim_out: Path, stage: Path) -> None:
    """Move the sim's run files (scenario.toml, metrics.json, timeseries.csv, figures) from its
    --out folder to the top of the staging folder (its manifest left behind: the staging
    folder's own lists every file). No sim output: ChildFailed."""
    if not sim_out.is_dir():
        raise ChildFailed(f"the sim node exited 0 but wrote no outputs into {sim_out}")
    for entry in sorted(sim_out.iterdir()):
        if entry.name != MANIFEST:
            entry.rename(stage / entry.name)
    shutil.rmtree(sim_out)
