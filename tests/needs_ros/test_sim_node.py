"""`syntrack ros sim` (syntrack.cli.ros_sim) with a small controller node of its own
(sim_test_controller.py, the simulator's compiled controller on what odom says), both in the
test's sandbox: lockstep gives `syntrack run`'s metrics, on the eq. (9) plant and on MuJoCo;
a lost controller, a missing one, real time and bad parameters."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

from syntrack import scenario as sc
from syntrack.cli.run import write_run
from syntrack.ros.sim_plant import PlantRun, compiled_controller, run_with
from syntrack.scenario import Setup

HERE = Path(__file__).resolve().parent
SHORT = ["--set", "duration_s=5", "--set", "metrics.steady_from_s=2"]
RELATIVE = 1e-12  # the heading's quaternion costs a few ulp (interface.py)
TIMEOUT_S = 240


def flat(d: dict, prefix: str = "") -> dict:
    """metrics.json's values by dotted key (lists by index)."""
    out = {}
    for key, value in d.items():
        if isinstance(value, dict):
            out.update(flat(value, f"{prefix}{key}."))
        elif isinstance(value, list):
            out.update({f"{prefix}{key}[{i}]": v for i, v in enumerate(value)})
        else:
            out[prefix + key] = value
    return out


def worst_relative(a: dict, b: dict, ignore=()) -> float:
    """The largest relative difference of two metrics.json's numbers; AssertionError where a
    key or a non-number differs."""
    fa, fb = flat(a), flat(b)
    assert fa.keys() == fb.keys()
    worst = 0.0
    for key in fa:
        x, y = fa[key], fb[key]
        if key in ignore:
            continue
        if isinstance(x, float) and isinstance(y, float):
            worst = max(worst, abs(x - y) / max(abs(x), abs(y), math.ulp(0.0)))
        else:
            assert x == y, key
    return worst


def controller(scenario_args, *more) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(HERE / "sim_test_controller.py"),
                             *scenario_args, *more], stdout=subprocess.PIPE, text=True)


def sim(scenario_args, *more) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "syntrack.cli.ros_sim", *scenario_args,
                           *more], capture_output=True, text=True, timeout=TIMEOUT_S)


def lockstep(scenario_args, out: Path, *more, peer_args=()) -> subprocess.CompletedProcess:
    """The sim with the test controller (and peer_args), to its end; the sim's process."""
    peer = controller(scenario_args, *peer_args)
    try:
        done = sim(scenario_args, "--out", str(out), "--no-plots", *more)
        answered, _ = peer.communicate(timeout=TIMEOUT_S)
    finally:
        peer.kill()
    assert done.returncode == 0, done.stderr
    assert json.loads(answered)["answered"] > 0
    return done


def simulator_metrics(scenario_args, tmp_path: Path, *sets: str) -> dict:
    """metrics.json of `syntrack run` with these arguments (and --set sets)."""
    out = tmp_path / "simulator"
    subprocess.run([sys.executable, "-m", "syntrack", "run", *scenario_args,
                    *(w for s in sets for w in ("--set", s)), "--out", str(out), "--no-plots",
                    "--quiet", "--force"], check=True, timeout=TIMEOUT_S)
    return json.loads((out / "metrics.json").read_text())


def test_lockstep_paper_eight_gives_syntrack_runs_metrics(tmp_path):
    args = ["paper-eight", *SHORT]
    done = lockstep(args, tmp_path / "ros")
    ros = json.loads((tmp_path / "ros" / "metrics.json").read_text())
    assert {p.name for p in (tmp_path / "ros").iterdir()} == {
        "manifest.json", "metrics.json", "scenario.toml", "timeseries.csv"}
    assert "periods/s, lockstep" in done.stderr
    assert ros["transcendentals"] == "libm"
    # the same libm run: within RELATIVE (bit for bit but for the quaternion's ulp)
    assert worst_relative(ros, simulator_metrics(args, tmp_path, "transcendentals=libm")) \
        < RELATIVE
    # `syntrack run paper-eight` as it is (the SIMD lanes' polynomials): within RELATIVE too
    assert worst_relative(ros, simulator_metrics(args, tmp_path), ignore={"transcendentals"}) \
        < RELATIVE
    assert (tmp_path / "ros" / "scenario.toml").read_text() == \
        (tmp_path / "simulator" / "scenario.toml").read_text()


def test_lockstep_mujoco_eight_gives_syntrack_runs_metrics(tmp_path):
    args = ["mujoco-eight", "--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
    lockstep(args, tmp_path / "ros")
    ros = json.loads((tmp_path / "ros" / "metrics.json").read_text())
    assert worst_relative(ros, simulator_metrics(args, tmp_path)) < RELATIVE


def test_lockstep_kinematic_plant_follows_the_control_messages_velocity(tmp_path):
    args = ["paper-eight", *SHORT, "--set", "plant=kinematic", "--set",
            "controller.kind=kinematic", "--set", "disturbance.torque_noise.enabled=false"]
    lockstep(args, tmp_path / "ros")
    ros = json.loads((tmp_path / "ros" / "metrics.json").read_text())
    assert worst_relative(ros, simulator_metrics(args, tmp_path, "transcendentals=libm")) \
        < RELATIVE


def test_a_command_with_a_non_ok_status_is_applied_and_the_run_goes_on(tmp_path):
    disarm_k = 200
    lockstep(["paper-eight", *SHORT], tmp_path / "ros", peer_args=["--disarm-from",
                                                                   str(disarm_k)])
    rows = (tmp_path / "ros" / "timeseries.csv").read_text().splitlines()
    header = rows[0].split(",")
    taus = [header.index(n) for n in ("tau_right_Nm", "tau_left_Nm", "v_cmd_m_s")]
    values = [[float(row.split(",")[i]) for i in taus] for row in rows[1:]]
    assert len(values) == 1001
    assert all(v == [0.0, 0.0, 0.0] for v in values[disarm_k:])
    assert any(v[0] != 0.0 for v in values[:disarm_k])


def test_the_plant_run_with_the_compiled_controller_is_syntrack_run_bit_for_bit(tmp_path):
    scenario, label = sc.load("paper-eight", ["duration_s=5", "metrics.steady_from_s=2",
                                              "transcendentals=libm"])
    setup = Setup.of(scenario, label)
    run = PlantRun(setup)
    write_run(run_with(run, compiled_controller(run)).run(0), scenario, tmp_path / "a", False)
    write_run(setup.simulate(), scenario, tmp_path / "b", False)
    for name in ("metrics.json", "timeseries.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_lost_controller_ends_a_lockstep_run_with_one_line_and_no_outputs(tmp_path):
    args = ["paper-eight", *SHORT]
    peer = controller(args, "--answer", "50")
    try:
        done = sim(args, "--out", str(tmp_path / "ros"), "--no-plots", "--ros-args", "-p",
                   "command_timeout_s:=1.0")
    finally:
        peer.kill()
    assert done.returncode == 1
    assert "no command for step 50" in done.stderr and "controller is lost" in done.stderr
    assert not (tmp_path / "ros").exists()
    assert list(tmp_path.iterdir()) == []  # the staging folder is gone too


def test_no_controller_is_one_line_and_exit_1(tmp_path):
    done = sim(["paper-eight", *SHORT], "--out", str(tmp_path / "ros"), "--ros-args", "-p",
               "match_timeout_s:=1.0")
    assert done.returncode == 1
    assert "no controller matched within 1 s" in done.stderr
    assert not (tmp_path / "ros").exists()


def test_a_bad_parameter_is_one_line_and_exit_2(tmp_path):
    done = sim(["paper-eight", *SHORT], "--ros-args", "-p", "stale_periods:=many")
    assert done.returncode == 2, done.stderr
    assert "parameter stale_periods" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_realtime_runs_to_the_end_and_reports_its_timing(tmp_path):
    args = ["paper-eight", "--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
    done = lockstep(args, tmp_path / "ros", "--realtime")
    stats = json.loads((tmp_path / "ros" / "realtime.json").read_text())
    assert stats["periods"] == 401
    assert 0.004 < stats["loop_period_s"]["p50"] < 0.006  # dt_s = 5 ms on the wall clock
    # most efforts come within their period (how many do not depends on the machine's load)
    assert 0 < stats["effort_round_trip_s"]["p50"] < 0.01  # two periods: a loaded machine
    assert stats["late_efforts"] + stats["missing_efforts"] < 401
    assert stats["zero_effort_periods"] <= stats["late_efforts"]
    assert json.loads(done.stderr.strip().splitlines()[-1])["realtime"] == stats
    ros = json.loads((tmp_path / "ros" / "metrics.json").read_text())
    assert math.isfinite(ros["whole"]["rmse_position_m"])


def test_realtime_goes_on_with_zero_effort_when_the_controller_dies(tmp_path):
    args = ["paper-eight", "--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
    peer = controller(args, "--answer", "100")
    try:
        done = sim(args, "--realtime", "--out", str(tmp_path / "ros"), "--no-plots",
                   "--ros-args", "-p", "stale_periods:=5")
    finally:
        peer.kill()
    assert done.returncode == 0, done.stderr
    stats = json.loads((tmp_path / "ros" / "realtime.json").read_text())
    # 401 periods, about 100 answered: the rest late, and zero effort after 5 quiet ones
    assert stats["late_efforts"] >= 401 - 100 - 1
    assert stats["zero_effort_periods"] >= 401 - 100 - 5 - 1


def test_sigterm_mid_run_exits_143_and_leaves_nothing(tmp_path):
    args = ["paper-eight", *SHORT]
    peer = controller(args, "--answer", "50")
    node = subprocess.Popen([sys.executable, "-m", "syntrack.cli.ros_sim", *args, "--out",
                             str(tmp_path / "ros"), "--no-plots"], stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 60
        while not any(tmp_path.iterdir()):  # the staging folder: the run has begun
            assert time.monotonic() < deadline and node.poll() is None
            time.sleep(0.05)
        time.sleep(0.5)  # waiting on step 50's command now
        node.send_signal(signal.SIGTERM)
        node.communicate(timeout=30)
    finally:
        node.kill()
        peer.kill()
    assert node.returncode == 143
    assert list(tmp_path.iterdir()) == []
