"""The controller node (`python -m syntrack.cli.ros_controller`) against a fake robot
(fake_robot.py) in the test's sandbox: its efforts are the compiled controller's on the same
inputs, bit for bit (and the C library's, double build, are the same), and its safety: the
watchdog, time jumping back, bad odometry, ~/enable, bad parameters."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from contextlib import contextmanager

import numpy as np
import pytest
from fake_robot import FakeRobot

from syntrack import scenario as sc
from syntrack.closed_loop import controlled
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.ros import interface
from syntrack.trajectories import reference_table

SCENARIO = "paper-eight"
N_STEPS = 200  # 1 s of paper-eight
STATUS = interface.CONTROL_FIELDS.index("status")


def recorded_states(overrides=()) -> np.ndarray:
    """(N_STEPS + 1, 5): the true states of the first second of a simulated paper-eight run."""
    scenario, label = sc.load(SCENARIO, ["duration_s=1.0", "metrics.steady_from_s=0.0",
                                         *overrides])
    run = sc.Setup.of(scenario, label).simulate()
    return np.column_stack([run[name] for name in ("x_m", "y_m", "theta_rad", "v_m_s",
                                                   "omega_rad_s")])


def expected(states, overrides=(), first_k: int = 0) -> list[tuple]:
    """closed_loop.controlled's Command on each state, at steps first_k, first_k + 1, ...,
    from a fresh memory, on the heading the node reads back from the quaternion."""
    scenario, label = sc.load(SCENARIO, list(overrides))
    setup = sc.Setup.of(scenario, label)
    ref = reference_table(setup.reference, scenario.dt_s, setup.n_steps)
    cp, cs, theta = setup.controller.pack(), np.zeros(N_CTRL_STATE), None
    out = []
    for k, (x, y, heading, v, omega) in enumerate(states, start=first_k):
        _, _, qz, qw = interface.quaternion_of(float(heading))
        theta = interface.unwrapped(interface.yaw_of(qz, qw), theta)
        ok, command = controlled(int(setup.controller.kind), cp, cs, scenario.dt_s, ref, k,
                                 (float(x), float(y), theta, float(v), float(omega)))
        assert ok
        out.append(tuple(command))
    return out


def efforts_of(commands) -> list[list[float]]:
    """The effort rows (WHEEL_ORDER, left then right) of Commands."""
    return [[c[-1], c[-2]] for c in commands]


class Node:
    """The node's process, and what it printed once it has exited."""

    def __init__(self, proc):
        self.proc, self.stdout, self.stderr = proc, "", ""

    def counts(self) -> dict:
        return json.loads(self.stdout.strip().splitlines()[-1])["counts"]


def node_argv(sets=(), params=()) -> list[str]:
    argv = [sys.executable, "-m", "syntrack.cli.ros_controller", SCENARIO]
    for assignment in sets:
        argv += ["--set", assignment]
    return [*argv, "--ros-args", "-p", "use_sim_time:=true", *params]


@contextmanager
def running(context, sets=(), params=("-p", "watchdog_wall_s:=0.0"), torque=True):
    """The node started with --set `sets` and ROS `params`, and a FakeRobot matched with it;
    the node is stopped (SIGINT) after, its output in the yielded Node."""
    proc = subprocess.Popen(node_argv(sets, params), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    node, robot = Node(proc), FakeRobot(context)
    try:
        robot.spin_until(lambda: proc.poll() is not None or robot.matched(torque), 60.0,
                         "the controller node")
        assert proc.poll() is None, proc.communicate()[1]
        yield robot, node
    finally:
        robot.close()
        proc.send_signal(signal.SIGINT)
        node.stdout, node.stderr = proc.communicate(timeout=30)
    assert proc.returncode == 0, node.stderr


def play(robot, states, first_k: int = 0, t0_s: float = 0.0) -> list[list[float]]:
    """Lockstep over states at steps first_k, ... (stamps t0_s + k dt_s); the control rows."""
    dt_s = sc.load(SCENARIO)[0].dt_s
    return [robot.step(t0_s + k * dt_s, state)
            for k, state in enumerate(states, start=first_k)]


@pytest.mark.parametrize("impl", ["numba", "c-double"])
def test_the_efforts_are_the_compiled_controllers_bit_for_bit(ros_context, impl):
    states = recorded_states()
    want = expected(states)
    with running(ros_context, sets=[f'controller_impl="{impl}"']) as (robot, node):
        control = play(robot, states)
        robot.spin_until(lambda: len(robot.reference) == N_STEPS + 1, 10.0, "the references")
    assert robot.effort == efforts_of(want)  # numba's, for the C library's double build too
    assert [row[1:STATUS] for row in control] == [list(c) for c in want]
    assert {row[STATUS] for row in control} == {interface.CONTROL_OK}
    ref = reference_table(sc.Setup.of(*sc.load(SCENARIO)).reference, 0.005, 20000)
    assert [list(r[:2]) for r in robot.reference] == ref[:N_STEPS + 1, :2].tolist()
    assert node.counts()["steps"] == N_STEPS + 1
    assert node.counts()["bad_input"] == node.counts()["stale"] == 0


def test_the_watchdog_zeroes_the_effort_within_3_periods_and_control_resumes(ros_context):
    states, dt_s = recorded_states(), 0.005
    with running(ros_context) as (robot, node):
        play(robot, states[:20])
        for k in range(20, 30):  # the odometry stops; the clock goes on
            robot.publish_clock(k * dt_s)
            robot.spin_for(0.05)
        stale = [row for row in robot.control if row[STATUS] == interface.CONTROL_STALE]
        assert stale, "no zero effort from the watchdog"
        assert stale[0][0] <= 19 * dt_s + 4 * dt_s + 1e-9  # within 3 periods of t_20
        n_before = len(robot.effort)
        resumed = robot.step(30 * dt_s, states[30])
    assert all(row == [0.0, 0.0] for row in robot.effort[20:n_before])
    assert resumed[STATUS] == interface.CONTROL_OK
    assert robot.effort[-1] != [0.0, 0.0]
    assert node.counts()["stale"] == 1


def test_the_wall_clock_watchdog_stops_when_the_clock_stops_too(ros_context):
    states = recorded_states()
    with running(ros_context, params=("-p", "watchdog_wall_s:=0.2")) as (robot, node):
        play(robot, states[:10])
        robot.spin_until(lambda: robot.control[-1][STATUS] == interface.CONTROL_STALE
                         and len(robot.effort) > 10, 5.0, "the wall-clock watchdog")
        assert robot.effort[10] == [0.0, 0.0]
        assert play(robot, states[10:12], first_k=10)[-1][STATUS] == interface.CONTROL_OK
    assert node.counts()["stale"] >= 1


def test_time_jumping_back_resets_the_controller(ros_context):
    sets = ['controller.kind="cascade-pi"']  # integrators: a memory the efforts show
    states = recorded_states(sets)
    with running(ros_context, sets=sets) as (robot, node):
        play(robot, states[:50])
        play(robot, states[:5])  # a simulator reset: back to t = 0
    assert robot.effort[50:] == efforts_of(expected(states[:5], sets))
    assert robot.effort[50:] != efforts_of(expected(states[:55], sets)[50:])
    assert node.counts()["resets"] == 1


def test_bad_odometry_gives_zero_effort_and_a_count(ros_context):
    states = recorded_states()
    bad = states[:12].copy()
    bad[5, 0] = np.nan
    bad[8, 3] = 1e5  # 100 km/s: where a run counts as diverged
    with running(ros_context) as (robot, node):
        control = play(robot, bad)
    assert [row[STATUS] for row in control].count(interface.CONTROL_BAD_INPUT) == 2
    assert control[5][STATUS] == control[8][STATUS] == interface.CONTROL_BAD_INPUT
    assert robot.effort[5] == robot.effort[8] == [0.0, 0.0]
    assert np.isfinite(robot.effort).all()
    assert control[11][STATUS] == interface.CONTROL_OK
    assert node.counts()["bad_input"] == 2


def test_enable_disarms_and_arms_the_controller(ros_context):
    states = recorded_states()
    with running(ros_context) as (robot, node):
        play(robot, states[:5])
        assert "disarmed" in robot.enable(False)
        disarmed = play(robot, states[5:8], first_k=5)
        robot.enable(True)
        armed = play(robot, states[8:10], first_k=8)
    assert {row[STATUS] for row in disarmed} == {interface.CONTROL_DISARMED}
    assert robot.effort[5:8] == [[0.0, 0.0]] * 3
    assert {row[STATUS] for row in armed} == {interface.CONTROL_OK}
    assert robot.effort[8:] == efforts_of(expected(states[8:10], first_k=8))  # memory reset
    assert node.counts()["disarmed"] == 3


def test_a_params_file_sets_scenario_keys_and_the_wheel_order(ros_context, tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("syntrack_controller:\n  ros__parameters:\n    controller:\n"
                      "      k_x: 2.5\n    wheel_order: [right, left]\n"
                      "    watchdog_wall_s: 0.0\n")
    states = recorded_states()[:5]
    with running(ros_context, params=("--params-file", str(params))) as (robot, _):
        play(robot, states)
    want = expected(states, ["controller.k_x=2.5"])
    assert robot.effort == [[c[-2], c[-1]] for c in want]  # right, then left


def test_a_robots_clock_starts_the_reference_at_its_first_odometry(ros_context):
    states = recorded_states()[:5]
    params = ("-p", "watchdog_wall_s:=0.0", "-p", "reference_origin:=first_odometry")
    with running(ros_context, params=params) as (robot, node):
        play(robot, states, t0_s=1.7e9)  # a wall clock's stamps, seconds since 1970
    assert robot.effort == efforts_of(expected(states))
    assert node.counts()["bad_input"] == 0


def test_the_node_exits_when_the_clock_stops_for_idle_timeout_s(ros_context):
    params = ("-p", "watchdog_wall_s:=0.0", "-p", "idle_timeout_s:=0.5")
    with running(ros_context, params=params) as (robot, node):
        play(robot, recorded_states()[:5])
        robot.spin_until(lambda: node.proc.poll() is not None, 10.0, "the node to exit")
    assert node.counts()["steps"] == 5


def test_the_kinematic_law_commands_cmd_vel(ros_context):
    sets = ['plant="kinematic"', 'controller.kind="kinematic"',
            "disturbance.torque_noise.enabled=false"]
    states = recorded_states(sets)[:5]
    with running(ros_context, sets=sets, torque=False) as (robot, _):
        play(robot, states)
    assert robot.cmd_vel == [(c[3], c[4]) for c in expected(states, sets)]
    assert robot.effort == []


@pytest.mark.parametrize(("params", "named"), [
    (["-p", "controller.k_q:=2.0"], "controller.k_q"),
    (["-p", "controller.k_x:=fast"], "controller.k_x"),
    (["-p", "watchdog_periods:=0"], "watchdog_periods"),
    (["-p", "wheel_order:=[left,left]"], "wheel_order"),
    (["-p", "reference_origin:=now"], "reference_origin"),
])
def test_a_bad_parameter_exits_2_with_one_line(params, named):
    done = subprocess.run(node_argv(params=params), capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], done.stderr
