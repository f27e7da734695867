"""`syntrack score`: a bag written here with rosbags (no ROS: these tests run outside the
sandbox, marked ros_host) from a simulated run's own log scores to that run's metrics, bit for
bit; a bag without syntrack/control scores from the odometry and the efforts; bad bags and
options exit 2 with one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from syntrack.cli import main
from syntrack.ros import interface as itf

pytestmark = pytest.mark.ros_host
SCENARIO = "paper-eight"
SETS = ["duration_s=6", "metrics.steady_from_s=2", "transcendentals=libm"]  # the scalar loop


def _simulated():
    from syntrack import scenario as sc

    scenario, label = sc.load(SCENARIO, SETS)
    return sc.Setup.of(scenario, label).simulate()


def _header(store, t_s: float):
    sec, nanosec = itf.stamp_of(t_s)
    return store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
        frame_id=itf.ODOM_FRAME)


def _odometry(store, t_s, x, y, theta, v, omega):
    T = store.types
    vector = T["geometry_msgs/msg/Vector3"]
    qx, qy, qz, qw = itf.quaternion_of(theta)
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))
    twist = T["geometry_msgs/msg/Twist"](linear=vector(x=v, y=0.0, z=0.0),
                                         angular=vector(x=0.0, y=0.0, z=omega))
    return T["nav_msgs/msg/Odometry"](
        header=_header(store, t_s), child_frame_id=itf.BASE_FRAME,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def _array(store, values):
    T = store.types
    return T["std_msgs/msg/Float64MultiArray"](
        layout=T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0),
        data=np.asarray(values, dtype=float))


def _joint_states(store, t_s, result, k, positions: bool):
    return store.types["sensor_msgs/msg/JointState"](
        header=_header(store, t_s), name=list(itf.WHEEL_JOINTS),
        position=np.array([result.phi_left_rad[k], result.phi_right_rad[k]] if positions
                          else []),
        velocity=np.array([result.omega_wheel_left_rad_s[k], result.omega_wheel_right_rad_s[k]]),
        effort=np.zeros(0))


def write_bag(path, result, control: bool = True, joints: str | None = None) -> None:
    """A bag of the run's log as the nodes would publish it: odom (the true pose, the heading
    as a quaternion), syntrack/control (its Command) and the efforts [left, right], each at
    receive times 1 ms apart in the lockstep's order; joints "positions" (the sim's
    joint_states: the wheels' angles and speeds) or "velocities" (the speeds alone): with
    joint_states after each odometry."""
    from syntrack.ros.bag import BagWriter, typestore

    store = typestore()
    topics = {itf.ODOM: itf.TOPIC_TYPES[itf.ODOM], itf.EFFORT: itf.TOPIC_TYPES[itf.EFFORT]}
    if control:
        topics[itf.CONTROL] = itf.TOPIC_TYPES[itf.CONTROL]
    if joints is not None:
        topics[itf.JOINT_STATES] = itf.TOPIC_TYPES[itf.JOINT_STATES]
    fields = [result[name] for name in itf.CONTROL_FIELDS[1:-1]]
    with BagWriter(path, topics) as bag:
        for k, t_s in enumerate(result.t_s):
            received = 10**9 + k * 10**6
            odom = _odometry(store, t_s, result.x_m[k], result.y_m[k], result.theta_rad[k],
                             result.v_m_s[k], result.omega_rad_s[k])
            bag.write(itf.ODOM, received, store.serialize_cdr(odom, itf.TOPIC_TYPES[itf.ODOM]))
            if joints is not None:
                bag.write(itf.JOINT_STATES, received + 500, store.serialize_cdr(
                    _joint_states(store, t_s, result, k, joints == "positions"),
                    itf.TOPIC_TYPES[itf.JOINT_STATES]))
            if control:
                values = [t_s, *(f[k] for f in fields), itf.CONTROL_OK]
                bag.write(itf.CONTROL, received + 1000, store.serialize_cdr(
                    _array(store, values), itf.TOPIC_TYPES[itf.CONTROL]))
            effort = [result.tau_left_cmd_Nm[k], result.tau_right_cmd_Nm[k]]
            bag.write(itf.EFFORT, received + 2000, store.serialize_cdr(
                _array(store, effort), itf.TOPIC_TYPES[itf.EFFORT]))


@pytest.fixture(scope="module")
def simulated():
    return _simulated()


def _score(tmp_path, bag, *extra):
    out = tmp_path / "scored"
    code = main(["score", str(bag), "--scenario", SCENARIO, *[w for s in SETS for w in
                 ("--set", s)], "--out", str(out), "--no-plots", "--quiet", *extra])
    return code, out


def test_a_bag_of_a_run_scores_to_its_metrics_bit_for_bit(tmp_path, simulated):
    write_bag(tmp_path / "bag", simulated)
    code, out = _score(tmp_path, tmp_path / "bag")
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["whole"] == simulated.metrics.to_dict()["whole"]
    assert metrics["steady"] == simulated.metrics.to_dict()["steady"]
    assert metrics["recovery_times_s"] == simulated.metrics.recovery_times_s  # a slip at 4 s
    assert metrics["diverged"] is False
    # an independent check of two of them, from the run's own series
    steady = simulated.t_s >= 2.0 - 1e-9
    e_pos = np.hypot(simulated.x_ref_m - simulated.x_m, simulated.y_ref_m - simulated.y_m)
    assert metrics["steady"]["rmse_position_m"] == pytest.approx(
        math.sqrt(np.mean(e_pos[steady] ** 2)), rel=1e-12)
    tau_r, tau_l = simulated.tau_right_Nm[:-1], simulated.tau_left_Nm[:-1]
    effort = float(np.sum(tau_r ** 2 + tau_l ** 2) * simulated.dt_s)
    assert metrics["whole"]["control_effort_N2m2s"] == pytest.approx(effort, rel=1e-12)
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t_s", "x_m", "y_m"]
    assert len((out / "timeseries.csv").read_text().splitlines()) == simulated.t_s.size + 1


@pytest.mark.parametrize("joints", ["positions", "velocities"])
def test_the_wheels_are_logged_from_joint_states(tmp_path, simulated, joints, capfd):
    """The sim's joint_states give the log's wheel angles and speeds, exactly; without
    positions the angles are 0, and a note says so."""
    write_bag(tmp_path / "bag", simulated, joints=joints)
    out = tmp_path / "scored"
    assert main(["score", str(tmp_path / "bag"), "--scenario", SCENARIO,
                 *[w for s in SETS for w in ("--set", s)], "--out", str(out),
                 "--no-plots"]) == 0
    table = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    for name in ("omega_wheel_right_rad_s", "omega_wheel_left_rad_s"):
        assert np.array_equal(table[name], simulated[name]), name
    note = "no wheel positions in joint_states: the wheel angles are logged as 0"
    err = capfd.readouterr().err
    for name in ("phi_right_rad", "phi_left_rad"):
        if joints == "positions":
            assert np.array_equal(table[name], simulated[name]), name
            assert simulated[name][-1] != 0.0 and note not in err
        else:
            assert not table[name].any() and note in err


def test_without_syntrack_control_the_errors_come_from_the_reference(tmp_path, simulated):
    write_bag(tmp_path / "bag", simulated, control=False)
    code, out = _score(tmp_path, tmp_path / "bag")
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    expected = simulated.metrics.to_dict()
    # the position error and the torques are the bag's, the heading error is recomputed
    for key in ("rmse_position_m", "max_position_error_m", "control_effort_N2m2s",
                "max_abs_commanded_wheel_torque_Nm"):
        assert metrics["whole"][key] == expected["whole"][key], key
    assert metrics["whole"]["rmse_heading_rad"] == pytest.approx(
        expected["whole"]["rmse_heading_rad"], rel=1e-9)


def test_a_folder_that_is_no_bag_exits_2_with_one_line(tmp_path, capsys):
    (tmp_path / "nobag").mkdir()
    code, _ = _score(tmp_path, tmp_path / "nobag")
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "not a readable rosbag2 bag" in err


def test_a_bag_without_odometry_exits_2_naming_the_option(tmp_path, simulated, capsys):
    write_bag(tmp_path / "bag", simulated)
    code, _ = _score(tmp_path, tmp_path / "bag", "--odom-topic", "wheel_odom")
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "--odom-topic" in err


def _cut(result, n: int, **changed):
    """The run's first n steps, as a RunResult-like object, signals replaced by `changed`."""
    signals = {name: values[:n].copy() for name, values in result.signals.items()}
    for name, (k, value) in changed.items():
        signals[name][k] = value
    return _Signals(signals)


class _Signals(dict):
    """Signals as attributes and items, what write_bag reads of a RunResult."""

    def __getattr__(self, name):
        return self[name]


def test_a_bag_that_ends_early_is_scored_over_its_steps(tmp_path, simulated, capfd):
    write_bag(tmp_path / "bag", _cut(simulated, 300))
    code, out = _score(tmp_path, tmp_path / "bag", "--no-plots")
    assert code == 0
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == 301
    metrics = json.loads((out / "metrics.json").read_text())
    e_pos = np.hypot(simulated.x_ref_m - simulated.x_m, simulated.y_ref_m - simulated.y_m)
    assert metrics["whole"]["max_position_error_m"] == e_pos[:300].max()


def test_a_recorded_state_that_diverged_ends_the_run_there_exit_3(tmp_path, simulated, capfd):
    write_bag(tmp_path / "bag", _cut(simulated, 300, x_m=(100, math.inf)))
    out = tmp_path / "scored"
    code = main(["score", str(tmp_path / "bag"), "--scenario", SCENARIO,
                 *[w for s in SETS for w in ("--set", s)], "--out", str(out), "--no-plots"])
    assert code == 3
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["diverged"] is True and metrics["diverged_at_s"] == 100 * simulated.dt_s
    assert "non-finite" in metrics["divergence_cause"]
    assert "diverged at t = 0.5 s" in capfd.readouterr().err
