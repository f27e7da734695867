"""ros.bag_log.read_bag: bags written here with rosbags (sqlite3 and MCAP, and with syntrack's
own BagWriter, the recorder's) read back to the signals written, exactly; a bag without the
topics, a command of the wrong length and missing wheel joints exit with one line. These need
no rclpy and run outside the sandbox (ros_host); the last records a `syntrack ros run` of
the real nodes, in the sandbox, and reads its bag."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.ros import interface as itf
from syntrack.ros.bag_log import BagTopics, read_bag

HOST = pytest.mark.ros_host  # rosbags alone, no rclpy: in the ordinary test process
N = 40
DT_NS = 10_000_000  # 10 ms
START_NS = 5 * 10**9  # the robot's clock at the first state


def _signals(seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    phi = np.cumsum(rng.uniform(0.0, 0.2, (N, 2)), axis=0)  # right, left, increments < pi
    return {"stamp_ns": START_NS + DT_NS * np.arange(N, dtype=np.int64),
            "v": rng.normal(0.5, 0.2, N), "omega": rng.normal(0.0, 1.0, N),
            "tau": rng.uniform(-10.0, 10.0, (N, 2)),  # right, left
            "phi": phi, "omega_wheel": rng.normal(5.0, 1.0, (N, 2))}


def _header(store, stamp_ns: int):
    T = store.types
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
        sec=int(stamp_ns // 10**9), nanosec=int(stamp_ns % 10**9)), frame_id=itf.ODOM_FRAME)


def _odometry(store, stamp_ns, v, omega):
    T = store.types
    vector = T["geometry_msgs/msg/Vector3"]
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    twist = T["geometry_msgs/msg/Twist"](linear=vector(x=v, y=0.0, z=0.0),
                                         angular=vector(x=0.0, y=0.0, z=omega))
    return T["nav_msgs/msg/Odometry"](
        header=_header(store, stamp_ns), child_frame_id=itf.BASE_FRAME,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def _joints(store, stamp_ns, names, position, velocity):
    return store.types["sensor_msgs/msg/JointState"](
        header=_header(store, stamp_ns), name=list(names),
        position=np.ascontiguousarray(position, dtype=float),
        velocity=np.ascontiguousarray(velocity, dtype=float),
        effort=np.zeros(0))


def _array(store, values):
    T = store.types
    return T["std_msgs/msg/Float64MultiArray"](
        layout=T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0),
        data=np.ascontiguousarray(values, dtype=float))


def _messages(store, s: dict, joints: bool = True, joint_names=itf.WHEEL_JOINTS,
              effort_values=None, right_first: bool = False):
    """(topic, received_ns, message) in the lockstep's order: odom, joint_states (left,
    right), then the effort [left, right] (right_first: [right, left]) of each step; receive
    times on the wall clock."""
    out = []
    for k in range(N):
        received = 1_700_000_000 * 10**9 + k * 3_000_000
        out.append((itf.ODOM, received, _odometry(store, int(s["stamp_ns"][k]), s["v"][k],
                                                  s["omega"][k])))
        if joints:
            out.append((itf.JOINT_STATES, received + 500, _joints(
                store, int(s["stamp_ns"][k]), joint_names, s["phi"][k, ::-1],
                s["omega_wheel"][k, ::-1])))
        values = [s["tau"][k, 1], s["tau"][k, 0]] if effort_values is None else effort_values
        values = values[::-1] if right_first else values
        out.append((itf.EFFORT, received + 2000, _array(store, values)))
    return out


def _write(path, messages, storage: str = "mcap", names: dict | None = None) -> None:
    """A rosbag2 bag of (topic, received_ns, message); names: topic -> the name stored."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from syntrack.ros.bag import fully_qualified, typestore

    store = typestore()
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connections = {}
        for topic, received, message in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(
                    fully_qualified((names or {}).get(topic, topic)), itf.TOPIC_TYPES[topic],
                    typestore=store)
            writer.write(connections[topic], received,
                         store.serialize_cdr(message, itf.TOPIC_TYPES[topic]))


def _expect_exact(log, s: dict, wheels: bool = True) -> None:
    assert np.array_equal(log.t_s, (s["stamp_ns"] - s["stamp_ns"][0]) / 1e9)
    assert np.array_equal(log.v_m_s, s["v"]) and np.array_equal(log.omega_rad_s, s["omega"])
    assert np.array_equal(log.tau_right_Nm, s["tau"][:, 0])
    assert np.array_equal(log.tau_left_Nm, s["tau"][:, 1])
    if wheels:
        assert np.array_equal(log.phi_right_rad, s["phi"][:, 0])
        assert np.array_equal(log.phi_left_rad, s["phi"][:, 1])
        assert np.array_equal(log.omega_wheel_right_rad_s, s["omega_wheel"][:, 0])
        assert np.array_equal(log.omega_wheel_left_rad_s, s["omega_wheel"][:, 1])


@HOST
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_bag_reads_back_to_the_signals_written_exactly(tmp_path, storage):
    from syntrack.ros.bag import typestore

    s = _signals()
    _write(tmp_path / "bag", _messages(typestore(), s), storage)
    log = read_bag(tmp_path / "bag")
    assert log.n_samples == N and log.has_wheel_speeds
    _expect_exact(log, s)


@HOST
def test_the_recorders_writer_gives_a_bag_read_the_same(tmp_path):
    """syntrack ros run's recorder writes through ros.bag.BagWriter (MCAP, raw CDR)."""
    from syntrack.ros.bag import BagWriter, typestore

    store, s = typestore(), _signals(1)
    topics = {t: itf.TOPIC_TYPES[t] for t in (itf.ODOM, itf.JOINT_STATES, itf.EFFORT)}
    with BagWriter(tmp_path / "bag", topics) as bag:
        for topic, received, message in _messages(store, s):
            bag.write(topic, received, store.serialize_cdr(message, topics[topic]))
    _expect_exact(read_bag(tmp_path / "bag"), s)


@HOST
def test_without_joint_states_the_log_has_no_wheels(tmp_path):
    from syntrack.ros.bag import typestore

    s = _signals(2)
    _write(tmp_path / "bag", _messages(typestore(), s, joints=False))
    log = read_bag(tmp_path / "bag")
    _expect_exact(log, s, wheels=False)
    assert not log.has_wheel_speeds and log.phi_right_rad is None


@HOST
def test_topic_names_and_wheel_order_are_options(tmp_path):
    from syntrack.ros.bag import typestore

    s = _signals(3)
    renamed = {itf.ODOM: "robot/odom", itf.EFFORT: "/wheels/effort",
               itf.JOINT_STATES: "robot/joints"}
    _write(tmp_path / "bag", _messages(typestore(), s, joint_names=("l", "r"),
                                       right_first=True), names=renamed)
    topics = BagTopics(odom="/robot/odom", effort="wheels/effort", joint_states="robot/joints",
                       wheel_joints=("l", "r"), wheel_order=("right", "left"))
    _expect_exact(read_bag(tmp_path / "bag", topics), s)


@HOST
def test_the_grid_is_the_commands_each_at_the_state_it_answered(tmp_path):
    """A command before the first state is left out; of two after one state the last counts;
    joint_states stamped between the states are interpolated; wrapped angles unwrapped."""
    from syntrack.ros.bag import typestore

    store, s = typestore(), _signals(4)
    messages = _messages(store, s, joints=False)
    messages.insert(0, (itf.EFFORT, 1, _array(store, [99.0, 99.0])))
    first_effort = next(i for i, (t, _, _) in enumerate(messages) if t == itf.EFFORT and i)
    t, r, _ = messages[first_effort]
    messages.insert(first_effort, (t, r - 1, _array(store, [-99.0, -99.0])))  # superseded
    # wheels stamped half a period late, moving linearly, wrapped to (-pi, pi]
    rate = np.array([30.0, -20.0])  # rad/s, right, left
    for k in range(N + 1):
        stamp = START_NS + DT_NS * k + DT_NS // 2
        angle = rate * (stamp - START_NS) * 1e-9
        wrapped = (angle + np.pi) % (2 * np.pi) - np.pi
        messages.append((itf.JOINT_STATES, 2 * 10**18 + k, _joints(
            store, stamp, itf.WHEEL_JOINTS, wrapped[::-1], rate[::-1])))
    _write(tmp_path / "bag", messages)
    log = read_bag(tmp_path / "bag")
    _expect_exact(log, s, wheels=False)
    t_s = log.t_s
    # before the first joint stamp np.interp holds the first value (its angle at 5 ms)
    expected = np.maximum(t_s, 0.005)[:, None] * rate
    assert np.allclose(np.column_stack([log.phi_right_rad, log.phi_left_rad]), expected,
                       rtol=0, atol=1e-9)
    assert np.array_equal(log.omega_wheel_right_rad_s, np.full(N, 30.0))


@HOST
def test_with_syntrack_control_the_torques_come_stamped_whatever_the_receive_order(tmp_path):
    """syntrack's controller publishes syntrack/control (t_s, ..., the torques, status) with
    each effort; a recorder under load may take the effort of step k after the state of
    k + 1: the control messages' t_s still give each step its own torques. A stale-odometry
    message (stamped by the node's clock) is left out."""
    from syntrack.ros.bag import typestore

    store, s = typestore(), _signals(7)
    messages = _messages(store, s)
    for k in range(N):
        values = [0.0] * len(itf.CONTROL_FIELDS)
        values[0] = s["stamp_ns"][k] * 1e-9
        values[itf.CONTROL_FIELDS.index("tau_right_cmd_Nm")] = s["tau"][k, 0]
        values[itf.CONTROL_FIELDS.index("tau_left_cmd_Nm")] = s["tau"][k, 1]
        messages.append((itf.CONTROL, 1_700_000_000 * 10**9 + k * 3_000_000 + 1000,
                         _array(store, values)))
    stale = [0.0] * len(itf.CONTROL_FIELDS)
    stale[0], stale[-1] = 1.7e9, itf.CONTROL_STALE
    messages.append((itf.CONTROL, 2 * 10**18, _array(store, stale)))
    # every effort received late, after the next state: alone, they would pair wrongly
    messages = [(t, r + 4_000_000 if t == itf.EFFORT else r, m) for t, r, m in messages]
    _write(tmp_path / "bag", sorted(messages, key=lambda x: x[1]))
    _expect_exact(read_bag(tmp_path / "bag"), s)
    _write(tmp_path / "efforts", sorted([m for m in messages if m[0] != itf.CONTROL],
                                        key=lambda x: x[1]))
    assert not np.array_equal(read_bag(tmp_path / "efforts").tau_right_Nm[1:], s["tau"][1:, 0])


@HOST
def test_a_bag_without_the_topics_names_the_missing_one_and_those_it_has(tmp_path):
    from syntrack.ros.bag import typestore

    s = _signals(5)
    _write(tmp_path / "bag", [m for m in _messages(typestore(), s) if m[0] != itf.EFFORT])
    with pytest.raises(UserError) as caught:
        read_bag(tmp_path / "bag")
    text = str(caught.value)
    assert "\n" not in text
    assert "no such topic /effort_controller/commands" in text and "--effort-topic" in text
    assert text.endswith("the bag has: /joint_states (sensor_msgs/msg/JointState), /odom "
                         "(nav_msgs/msg/Odometry)")
    with pytest.raises(UserError, match="no such topic /robot/odom"):
        read_bag(tmp_path / "bag", BagTopics(odom="robot/odom"))


@HOST
def test_bad_commands_joints_and_folders_get_one_line(tmp_path):
    from syntrack.ros.bag import typestore

    s = _signals(6)
    _write(tmp_path / "three", _messages(typestore(), s, effort_values=[1.0, 2.0, 3.0]))
    with pytest.raises(UserError, match="holds 3 values, not two"):
        read_bag(tmp_path / "three")
    _write(tmp_path / "names", _messages(typestore(), s, joint_names=("a", "b")))
    with pytest.raises(UserError, match=r"names no joints left_wheel_joint, right_wheel_joint "
                       r"\(it names a, b; give them with --wheel-joints"):
        read_bag(tmp_path / "names")
    (tmp_path / "empty").mkdir()
    with pytest.raises(UserError, match="not a readable rosbag2 bag"):
        read_bag(tmp_path / "empty")
    with pytest.raises(UserError, match="--wheel-order left,left: expected"):
        read_bag(tmp_path / "three", BagTopics(wheel_order=("left", "left")))


@HOST
def test_without_rosbags_the_error_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags raises ImportError
    with pytest.raises(UserError, match=r"reading bags needs the ros extra: pip install "
                       r"'syntrack\[ros\]'"):
        read_bag(tmp_path / "bag")


def test_a_bag_of_syntrack_ros_run_reads_back_to_its_timeseries(tmp_path):
    """The real nodes in lockstep, in the sandbox: the recorder's bag gives the run's odometry
    and commanded torques, step by step, and the wheels of the sim's joint_states."""
    from syntrack.cli import main

    out = tmp_path / "ros"
    assert main(["ros", "run", "paper-eight", "--set", "duration_s=0.5", "--set",
                 "metrics.steady_from_s=0.1", "--quiet", "--out", str(out)]) == 0
    log = read_bag(out / "bag")
    table = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    n = log.n_samples
    assert n >= len(table) - 1 >= 100
    assert np.allclose(log.t_s, table["t_s"][:n], rtol=0, atol=1e-9)  # stamps: whole ns
    for got, name in ((log.v_m_s, "v_m_s"), (log.omega_rad_s, "omega_rad_s"),
                      (log.tau_right_Nm, "tau_right_cmd_Nm"),
                      (log.tau_left_Nm, "tau_left_cmd_Nm")):
        assert np.array_equal(got, table[name][:n]), name
    # the sim's wheels roll without slipping: R phi' = v +- l omega (paper robot)
    radius, half_track = 0.0975, 0.164
    assert np.allclose(radius * log.omega_wheel_right_rad_s, log.v_m_s + half_track
                       * log.omega_rad_s, rtol=0, atol=1e-9)
    assert log.phi_right_rad is not None and log.phi_right_rad[0] == 0.0


@pytest.fixture(scope="module")
def renamed_bag(tmp_path_factory):
    """A bag of a 40 s paper-eight run (its odometry, joint states and syntrack/control, no
    efforts) under a robot's own topic and joint names; and the run's robot."""
    from syntrack.identify.synthetic import simulated
    from syntrack.ros.bag import typestore

    _, robot, (signals,) = simulated("paper-eight", ["duration_s=40"], [1])
    store, path = typestore(), tmp_path_factory.mktemp("renamed") / "bag"
    stamps = START_NS + np.round(signals["t_s"] * 1e9).astype(np.int64)
    tau_at = [itf.CONTROL_FIELDS.index(n) for n in ("tau_right_cmd_Nm", "tau_left_cmd_Nm")]
    messages = []
    for k, stamp in enumerate(stamps):
        received = 1_700_000_000 * 10**9 + k * 3_000_000
        control = [0.0] * len(itf.CONTROL_FIELDS)
        control[0] = stamp * 1e-9
        control[tau_at[0]], control[tau_at[1]] = (signals["tau_right_Nm"][k],
                                                  signals["tau_left_Nm"][k])
        messages += [
            (itf.ODOM, received, _odometry(store, int(stamp), signals["v_m_s"][k],
                                           signals["omega_rad_s"][k])),
            (itf.JOINT_STATES, received + 500, _joints(
                store, int(stamp), ("l", "r"),
                [signals["phi_left_rad"][k], signals["phi_right_rad"][k]],
                [signals["omega_wheel_left_rad_s"][k], signals["omega_wheel_right_rad_s"][k]])),
            (itf.CONTROL, received + 1000, _array(store, control))]
    _write(path, messages, names={itf.ODOM: "robot/odom", itf.JOINT_STATES: "robot/joints",
                                  itf.CONTROL: "robot/control"})
    return path, robot


@HOST
def test_identify_takes_every_topic_option_and_a_bag_as_a_log(renamed_bag, tmp_path, capsys):
    """`syntrack identify` passes --odom-topic, --joint-states-topic, --control-topic and
    --wheel-joints to the reader; a bag's folder is a LOG (and a --held-out LOG) too; a bag
    whose torques are on a topic not named gets one line naming the options."""
    from syntrack.cli import main

    bag, robot = renamed_bag
    options = ["--odom-topic", "robot/odom", "--joint-states-topic", "/robot/joints",
               "--wheel-joints", "l,r", "--draws", "20", "--no-plots", "--quiet"]
    out = tmp_path / "id"
    code = main(["identify", "--bag", str(bag), "--control-topic", "robot/control",
                 *options, "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    fields = json.loads((out / "report.json").read_text())["fields"]
    for name in ("wheel_radius_m", "half_track_m", "mass_kg"):
        f = fields[f"controller.model.{name}"]
        assert f["identified"] and abs(f["value"] / getattr(robot, name) - 1) < 0.01, name
    assert main(["identify", str(bag), "--held-out", str(bag), "--control-topic",
                 "robot/control", *options, "--out", str(tmp_path / "log")]) == 0
    capsys.readouterr()
    assert main(["identify", "--bag", str(bag), *options, "--out", str(tmp_path / "no")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith(f"error: --bag {bag}: no such")
    assert "--effort-topic, or syntrack's /syntrack/control with --control-topic" in err
    assert "/robot/control (std_msgs/msg/Float64MultiArray)" in err
    assert main(["identify", "--bag", str(bag), "--control-topic", "robot/odom", *options,
                 "--out", str(tmp_path / "no")]) == 2
    assert "(give the topic's name with --control-topic)" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()
