"""`syntrack ros`: its help and its mistakes (in the ordinary process, ros_host: no rclpy), the
bag recorder (a bag that rosbags reads back with every topic and count) and `ros run`'s
orchestration with stand-in nodes (tests/needs_ros/stand_in_node.py), in the sandbox."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from syntrack.cli import build_parser, main
from syntrack.ros import interface as itf

STAND_IN = Path(__file__).resolve().parent / "stand_in_node.py"
MESSAGES = 40
# 10 periods at 5 ms: 11 steps, the stand-ins' count
SHORT = ["--set", "duration_s=0.05", "--set", "metrics.steady_from_s=0.02"]


def _stand_ins(count: int, sim_role: str = "sim"):
    def command(name: str, words: list[str]) -> list[str]:
        role = sim_role if name == "sim" else name
        return [sys.executable, str(STAND_IN), role, str(count), *words]
    return command


def _read_bag(path: Path) -> dict[str, tuple[str, list]]:
    from rosbags.rosbag2 import Reader

    from syntrack.ros.bag import read_topics

    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    found = read_topics(path, types)
    return {topic: (types[topic], [m for _, m in found[topic]]) for topic in types}


def test_the_recorder_writes_a_bag_that_rosbags_reads_back(ros_context, tmp_path):
    import rclpy
    from rclpy.experimental import EventsExecutor

    from syntrack.ros.bag import BagWriter, fully_qualified
    from syntrack.ros.recorder import Recorder, spin_until

    node = rclpy.create_node("syntrack_recorder_test", context=ros_context)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(node)
    publisher = subprocess.Popen([sys.executable, str(STAND_IN), "all", str(MESSAGES)],
                                 stdout=subprocess.PIPE, text=True)
    try:
        with BagWriter(tmp_path / "bag", itf.TOPIC_TYPES) as bag:
            recorder = Recorder(node, bag)
            spin_until(executor, lambda: all(recorder.count(t) == MESSAGES
                                             for t in itf.TOPIC_TYPES), 60.0, "every message")
        published, _ = publisher.communicate(timeout=60)
    finally:
        publisher.kill()
        executor.shutdown()
        node.destroy_node()
    assert json.loads(published) == {"published": MESSAGES}
    bag = _read_bag(tmp_path / "bag")
    assert bag.keys() == {fully_qualified(t) for t in itf.TOPIC_TYPES}
    for topic, type_name in itf.TOPIC_TYPES.items():
        got_type, messages = bag[fully_qualified(topic)]
        assert got_type == type_name
        assert len(messages) == MESSAGES, topic
    odom = bag[fully_qualified(itf.ODOM)][1]
    assert [m.pose.pose.position.x for m in odom] == [float(i) for i in range(MESSAGES)]
    assert [itf.seconds_of(m.header.stamp.sec, m.header.stamp.nanosec) for m in odom] == [
        pytest.approx(0.005 * i, abs=1e-9) for i in range(MESSAGES)]
    control = bag[fully_qualified(itf.CONTROL)][1]
    assert [list(m.data) for m in control] == [[float(i), 0.5 * i] for i in range(MESSAGES)]


def _run_args(out: Path):
    args = build_parser().parse_args(["ros", "run", "paper-eight", *SHORT, "--out", str(out),
                                      "--quiet"])
    return args


def test_ros_run_records_both_nodes_and_puts_the_run_files_beside_the_bag(tmp_path):
    from syntrack.cli.ros_run import ros_run

    out = tmp_path / "run"
    assert ros_run(_run_args(out), node_commands=_stand_ins(11)) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["bag", "manifest.json", "metrics.json", "scenario.toml", "timeseries.csv"]
    manifest = json.loads((out / "manifest.json").read_text())
    listed = {f["path"] for f in manifest["files"]}
    assert {"bag/metadata.yaml", "bag/bag.mcap", "metrics.json"} <= listed
    assert json.loads((out / "metrics.json").read_text()) == {"scenario": "paper-eight"}
    bag = _read_bag(out / "bag")
    for topic in ("/odom", "/joint_states", "/clock", "/effort_controller/commands",
                  "/syntrack/control", "/syntrack/reference", "/cmd_vel"):
        assert len(bag[topic][1]) == 11, topic
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_a_failing_node_is_named_in_one_line_and_nothing_is_written(tmp_path, capfd):
    from syntrack.cli.ros_run import ros_run

    out = tmp_path / "run"
    assert ros_run(_run_args(out), node_commands=_stand_ins(11, sim_role="fail")) == 1
    err = capfd.readouterr().err  # capfd: rclpy's EventsExecutor needs stderr's fileno
    assert err.count("\n") == 1
    assert "the sim node" in err and "exit 3" in err and "stand-in failure" in err
    assert not out.exists()
    assert not list(tmp_path.iterdir())


# the tests in the ordinary process last: the conftest's hook does not tear down the module
# of a sandboxed test, so one in the ordinary process right after it, in another module, errs
@pytest.mark.ros_host
def test_ros_help_lists_its_subcommands(capsys):
    with pytest.raises(SystemExit) as done:
        main(["ros", "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    for sub in ("controller", "sim", "run"):
        assert f"    {sub}" in text, sub


@pytest.mark.ros_host
@pytest.mark.parametrize("argv, says", [
    (["ros"], "required: SUBCOMMAND"),
    (["ros", "fly", "paper-eight"], "invalid choice"),
    (["ros", "run"], "required: scenario"),
    (["ros", "run", "no-such-scenario", "--out", "OUT"], "no-such-scenario"),
    (["ros", "run", "paper-eight", "--seed", "-1"], "--seed"),
    (["score"], "required"),
    (["score", "BAG", "--scenario", "paper-eight", "--wheel-order", "left,left"], "left,left"),
    (["score", "BAG", "--scenario", "paper-eight", "--out", "OUT"], "no such bag folder"),
])
def test_bad_arguments_exit_2_with_one_line(argv, says, tmp_path, capsys):
    argv = [str(tmp_path / w) if w in ("OUT", "BAG") else w for w in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err, err


@pytest.mark.ros_host
def test_the_parser_and_help_import_no_ros():
    code = ("import sys, contextlib, io\nfrom syntrack.cli import build_parser\n"
            "p = build_parser()\nwith contextlib.suppress(SystemExit), "
            "contextlib.redirect_stdout(io.StringIO()):\n"
            "    p.parse_args(['ros', 'run', '--help'])\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags') "
            "or m.endswith(('sim_node', 'controller_node', 'recorder', 'score'))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "[]"


@pytest.mark.ros_host
def test_ros_run_reexecutes_itself_with_the_same_arguments(tmp_path):
    from syntrack.cli.ros_run import reexec_words, scenario_sets

    argv = ["ros", "run", "paper-eight", "--set", "duration_s=2", "--seed", "4",
            "--no-disturbance", "--out", str(tmp_path / "x"), "--realtime", "--force",
            "--quiet"]
    args = build_parser().parse_args(argv)
    again = build_parser().parse_args(reexec_words(args, tmp_path / "x"))
    assert {k: v for k, v in vars(again).items() if k != "handler"} == {
        k: v for k, v in vars(args).items() if k != "handler"}
    assert scenario_sets(args) == [
        "--set", "duration_s=2", "--set", "seed=4", "--set",
        "disturbance.torque_noise.enabled=false", "--set", "disturbance.slip.enabled=false"]
