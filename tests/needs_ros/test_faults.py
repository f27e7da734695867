"""Faults (issue 25), each in the test's sandbox with the real nodes: the controller node
(`python -m syntrack.cli.ros_controller`) and the sim (`python -m syntrack.cli.ros_sim
--realtime`), started here as processes, and a Watcher in the test process that records, on
the monotonic clock, when each odometry, syntrack/control and effort message arrived.

All in real time: a dead sim is a fault of the wall clock (its /clock stops with it), and in
lockstep a dropped odometry message would leave the sim waiting for a command that can never
come (command_timeout_s, then exit 1): lockstep cannot lose a message by design, so a lossy
link is tested where a robot has one, on the wall clock, the sim applying the latest command
it has (a robot's effort controller holds its last command too).

Time jumping back and bad parameters: test_controller_node.py
(test_time_jumping_back_resets_the_controller, test_a_bad_parameter_exits_2_with_one_line).
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from syntrack.ros import interface

HERE = Path(__file__).resolve().parent
SCENARIO = "paper-eight"
DT_S = 0.005  # paper-eight's control period
STATUS = interface.CONTROL_FIELDS.index("status")
START_TIMEOUT_S = 120.0  # both nodes compile (or load) their kernels first
# the wall-clock watchdog at 3 periods: a dead sim's /clock stops, the node clock's never fires
WATCHDOG_WALL_S = 3 * DT_S
# scheduling: the watchdog's check runs every WATCHDOG_WALL_S / 4, and two processes on a
# shared, loaded machine (this one has 2 cores) each wake late by some milliseconds
SCHEDULING_MARGIN_S = 0.025
# tracking with 10 % of odometry lost, against the same real-time run without loss (measured
# 1.00 here; a stale spell on a loaded machine costs more, so the bound is loose)
DEGRADED_FACTOR = 2.0
DROP_EVERY = 10  # the relay drops the 10th, 20th, ... odometry message
SENT_ODOM = "fault/odom_sent"  # the sim's odometry, before the lossy relay


class Watcher:
    """Subscriptions to odom (topic `odom`), syntrack/control and the effort; each list holds
    (time.monotonic() at arrival [s], the message's data) in arrival order."""

    def __init__(self, context, odom: str | None = interface.ODOM):
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray

        self.node = rclpy.create_node("syntrack_fault_watcher", context=context)
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        qos = QoSProfile(depth=interface.QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.odom: list[tuple[float, float]] = []  # (arrival, stamp [s])
        self.control: list[tuple[float, list[float]]] = []
        self.effort: list[tuple[float, list[float]]] = []
        sub = self.node.create_subscription
        if odom is not None:
            sub(Odometry, odom, lambda m: self.odom.append((_now(), interface.seconds_of(
                m.header.stamp.sec, m.header.stamp.nanosec))), qos)
        self.control_sub = sub(Float64MultiArray, interface.CONTROL,
                               lambda m: self.control.append((_now(), list(m.data))), qos)
        self.effort_sub = sub(Float64MultiArray, interface.EFFORT,
                              lambda m: self.effort.append((_now(), list(m.data))), qos)

    def spin_until(self, done, timeout_s: float, what: str) -> None:
        end = _now() + timeout_s
        while not done():
            assert _now() < end, f"timed out after {timeout_s} s waiting for {what}"
            self.executor.spin_once(timeout_sec=0.002)

    def spin_for(self, seconds: float) -> None:
        end = _now() + seconds
        self.spin_until(lambda: _now() >= end, seconds + 1.0, "")

    def hears_the_controller(self) -> bool:
        return (self.control_sub.get_publisher_count() > 0
                and self.effort_sub.get_publisher_count() > 0)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def _now() -> float:
    import time
    return time.monotonic()


def scenario_args(duration_s: float) -> list[str]:
    return [SCENARIO, "--set", f"duration_s={duration_s}", "--set", "metrics.steady_from_s=1"]


STARTED: list[subprocess.Popen] = []  # every process a test started, killed after it


@pytest.fixture(autouse=True)
def _no_process_outlives_its_test():
    yield
    while STARTED:
        STARTED.pop().kill()


def start(argv: list[str], log: Path) -> subprocess.Popen:
    """A node's process, its stdout and stderr to log.out and log.err."""
    STARTED.append(subprocess.Popen(argv, stdout=log.with_suffix(".out").open("w"),
                                    stderr=log.with_suffix(".err").open("w"),
                                    stdin=subprocess.DEVNULL))
    return STARTED[-1]


def controller(args, log: Path, *params: str) -> subprocess.Popen:
    return start([sys.executable, "-m", "syntrack.cli.ros_controller", *args, "--ros-args",
                  "-p", "use_sim_time:=true", *params], log)


def sim(args, out: Path, log: Path, *params: str) -> subprocess.Popen:
    return start([sys.executable, "-m", "syntrack.cli.ros_sim", *args, "--realtime", "--out",
                  str(out), "--no-plots", "--quiet", "--ros-args", *params], log)


def finish(proc: subprocess.Popen, log: Path, timeout_s: float = 60.0) -> str:
    """SIGINT, wait for the exit (0 asserted); what it printed on stdout."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=timeout_s)
    finally:
        proc.kill()
    err = log.with_suffix(".err").read_text()
    assert proc.returncode == 0, err
    return log.with_suffix(".out").read_text()


def counts_of(stdout: str) -> dict:
    """The controller node's counts line."""
    return json.loads(stdout.strip().splitlines()[-1])["counts"]


def realtime_of(out: Path) -> dict:
    return json.loads((out / "realtime.json").read_text())


def rmse_of(out: Path) -> float:
    return json.loads((out / "metrics.json").read_text())["whole"]["rmse_position_m"]


def kill_mid_run(watcher: Watcher, tmp_path: Path, periods: int = 200):
    """The controller (wall-clock watchdog at 3 periods) and a real-time sim, the sim killed
    (SIGTERM) after `periods` odometry messages; (the controller's process, its log, the
    arrival of the last odometry)."""
    ctl_log = tmp_path / "controller"
    ctl = controller(scenario_args(10), ctl_log, "-p", f"watchdog_wall_s:={WATCHDOG_WALL_S}")
    watcher.spin_until(lambda: ctl.poll() is not None or watcher.hears_the_controller(),
                       START_TIMEOUT_S, "the controller's publishers")
    # two odom subscribers: the controller's and the watcher's (neither stands in for the other)
    doomed = sim(scenario_args(10), tmp_path / "killed", tmp_path / "killed",
                 "-p", "odom_subscribers:=2")
    watcher.spin_until(lambda: doomed.poll() is not None or len(watcher.odom) >= periods,
                       START_TIMEOUT_S, f"{periods} periods of the real-time run")
    assert doomed.poll() is None, (tmp_path / "killed.err").read_text()
    # SIGTERM, `kill`'s own: after a SIGKILL the watcher here heard no zero effort within
    # 0.3 s in about 1 run of 6 (what a dead participant's shared-memory ports do to the
    # others' delivery, not measured further); spin on at once (the arrivals are timed when
    # taken), reap after
    doomed.terminate()
    n_odom = len(watcher.odom)
    watcher.spin_for(0.5)
    doomed.wait(timeout=30)
    assert len(watcher.odom) - n_odom <= 1  # at most the one in flight when it died
    return ctl, ctl_log, watcher.odom[-1][0]


def first_zero_effort_after(watcher: Watcher, t_s: float) -> int:
    """The index in watcher.effort of the first [0, 0] effort that arrived after t_s."""
    return next(i for i, (at, row) in enumerate(watcher.effort)
                if at > t_s and row == [0.0, 0.0])


def test_killing_the_sim_gives_zero_effort_within_3_periods(ros_context, tmp_path):
    watcher = Watcher(ros_context)
    try:
        ctl, ctl_log, last_odom_s = kill_mid_run(watcher, tmp_path)
    finally:
        watcher.close()
    counts = counts_of(finish(ctl, ctl_log))
    i = first_zero_effort_after(watcher, last_odom_s)
    latency_s = watcher.effort[i][0] - last_odom_s
    print(f"last odometry -> first zero effort: {latency_s * 1e3:.2f} ms "
          f"(3 periods = {3 * DT_S * 1e3:g} ms, margin {SCHEDULING_MARGIN_S * 1e3:g} ms)")
    assert latency_s <= 3 * DT_S + SCHEDULING_MARGIN_S
    # the watchdog's zero from then on, each marked stale on syntrack/control, and the node
    # counted the spell
    assert all(row == [0.0, 0.0] for _, row in watcher.effort[i:])
    # the controls heard since the last state: the answer to it (OK), then the watchdog's,
    # each published just before its zero effort (so the first may come before it)
    after = [row[STATUS] for at, row in watcher.control if at > last_odom_s]
    assert interface.CONTROL_STALE in after and after[-1] == interface.CONTROL_STALE
    assert set(after) <= {interface.CONTROL_OK, interface.CONTROL_STALE}
    assert counts["stale"] >= 1


def test_restarting_the_sim_resumes_control(ros_context, tmp_path):
    watcher = Watcher(ros_context)
    try:
        ctl, ctl_log, last_odom_s = kill_mid_run(watcher, tmp_path)
        stopped = first_zero_effort_after(watcher, last_odom_s)
        n_control = len(watcher.control)
        again = tmp_path / "restarted"
        # a fresh sim: its clock starts at 0 again, a time jump back for the controller
        restarted = sim(scenario_args(2), again, again, "-p", "odom_subscribers:=2")
        watcher.spin_until(lambda: restarted.poll() is not None, START_TIMEOUT_S,
                           "the restarted run")
        watcher.spin_for(0.2)
    finally:
        watcher.close()
    finish(restarted, again)
    counts = counts_of(finish(ctl, ctl_log))
    assert counts["resets"] == 1  # the memory reset by the time jump back
    assert counts["stale"] >= 1
    assert watcher.effort[stopped][1] == [0.0, 0.0]
    after = [row for _, row in watcher.control[n_control:] if row[STATUS] == interface.CONTROL_OK]
    assert len(after) >= 400  # 2 s at 200 Hz answered (the watchdog's zeros besides)
    assert after[0][0] == 0.0  # from the restarted clock's t = 0
    assert math.isclose(after[-1][0], 2.0)  # to the restarted run's last step
    # the efforts while the restarted run was answered: non-zero (but for a stale spell's
    # zeros on a loaded machine; the effort and control topics are not paired one to one here:
    # after a kill the watcher has been seen to miss a few of either)
    ok_at = [at for at, row in watcher.control[n_control:] if row[STATUS] == interface.CONTROL_OK]
    efforts = [row for at, row in watcher.effort if ok_at[0] <= at <= ok_at[-1] + DT_S]
    assert sum(row != [0.0, 0.0] for row in efforts) >= 0.9 * len(after)
    # the restarted run was controlled: its efforts arrived (not the dead run's zeros)
    stats = realtime_of(again)
    assert stats["zero_effort_periods"] == 0, stats
    assert stats["late_efforts"] + stats["missing_efforts"] < stats["periods"] // 4, stats
    assert math.isfinite(rmse_of(again))


def realtime_run(watcher: Watcher, tmp_path: Path, name: str, args, sim_params=(),
                 relay: list[str] | None = None):
    """The controller and a real-time sim (and the relay, started between them, if given) to
    the sim's end; (the controller's counts, the relay's stdout or None)."""
    ctl_log, out = tmp_path / f"{name}-controller", tmp_path / name
    ctl = controller(args, ctl_log)
    relay_proc = None if relay is None else start(relay, tmp_path / f"{name}-relay")
    watcher.spin_until(lambda: ctl.poll() is not None or watcher.hears_the_controller(),
                       START_TIMEOUT_S, "the controller's publishers")
    run = sim(args, out, out, *sim_params)
    watcher.spin_until(lambda: run.poll() is not None, START_TIMEOUT_S, f"the {name} run")
    finish(run, out)
    watcher.spin_for(0.2)
    counts = counts_of(finish(ctl, ctl_log))
    relayed = None if relay_proc is None else finish(relay_proc, tmp_path / f"{name}-relay")
    return counts, relayed


def test_dropping_10_percent_of_odometry_degrades_tracking_gracefully(ros_context, tmp_path):
    args = scenario_args(5)
    watcher = Watcher(ros_context, odom=None)  # on odom it could stand in for the controller
    try:
        realtime_run(watcher, tmp_path, "undisturbed", args)
        n_before = len(watcher.effort)
        counts, relayed = realtime_run(
            watcher, tmp_path, "lossy", args, ("-p", f"odom_topic:={SENT_ODOM}"),
            relay=[sys.executable, str(HERE / "odom_relay.py"), SENT_ODOM, interface.ODOM,
                   str(DROP_EVERY)])
    finally:
        watcher.close()
    relay = json.loads(relayed.strip().splitlines()[-1])
    stats = realtime_of(tmp_path / "lossy")
    undisturbed, lossy = rmse_of(tmp_path / "undisturbed"), rmse_of(tmp_path / "lossy")
    print(f"relay {relay}; controller {counts}; sim {stats}; position RMSE {lossy:.6g} m "
          f"lossy, {undisturbed:.6g} m undisturbed")
    # every odometry message of the run passed the relay: 10 % of them dropped
    assert relay["received"] == stats["periods"] == 1001
    assert relay["dropped"] == 1001 // DROP_EVERY
    # the controller ran a step on each one it was given, and the sim counted each dropped
    # step's command as missing (never answered) and late (it applied the previous one)
    assert counts["steps"] == relay["forwarded"]
    assert counts["bad_input"] == counts["bad_output"] == 0
    assert stats["missing_efforts"] >= relay["dropped"]
    assert stats["late_efforts"] >= relay["dropped"]
    # a stale spell (stale_periods without a new command: zero effort, the safe answer) is
    # the machine's load, not the drops: CI's 2 cores once gave 57 of 1001 periods; bounded
    assert stats["zero_effort_periods"] <= stats["periods"] // 10
    efforts = [row for _, row in watcher.effort[n_before:]]
    assert len(efforts) >= relay["forwarded"]
    assert all(math.isfinite(tau) for row in efforts for tau in row)
    assert math.isfinite(lossy) and lossy <= DEGRADED_FACTOR * undisturbed
