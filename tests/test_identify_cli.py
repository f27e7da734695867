"""`syntrack identify`: the folder it writes (identified.toml loads as scenario keys, the
report's schema), its readers, and bad input in one line, exit 2."""

import json
import tomllib

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.csv_text import write_float_columns_csv
from syntrack.errors import UserError
from syntrack.identify.fields import ROBOT_FIELDS
from syntrack.identify.synthetic import WHEEL_COLUMNS, simulated, write_run_folder
from syntrack.results import SIGNALS

PRIOR = ["controller.model.mass_kg=31.0", "controller.model.chassis_inertia_kgm2=0.9",
         "controller.model.com_offset_m=0.07"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Three 40 s run folders of the paper's robot (the controller believing PRIOR), with
    wheel columns, and one without them."""
    root = tmp_path_factory.mktemp("runs")
    scenario, robot, signals = simulated("paper-eight", ["duration_s=40", *PRIOR], [1, 2, 3])
    folders = [write_run_folder(root / f"run{i}", scenario, s, robot)
               for i, s in enumerate(signals)]
    bare = root / "no-wheels"
    bare.mkdir()
    (bare / "scenario.toml").write_text(scenario.to_toml())
    write_float_columns_csv(bare / "timeseries.csv", {n: signals[0][n] for n in SIGNALS
                                                      if n not in WHEEL_COLUMNS})
    return {"folders": folders, "bare": bare, "robot": robot, "signals": signals}


def identify_cli(*args, capsys):
    code = main(["identify", *map(str, args), "--draws", "40"])
    return code, capsys.readouterr()


def test_identify_writes_a_fragment_that_loads_and_a_report_with_the_fields(runs, tmp_path,
                                                                            capsys):
    out = tmp_path / "id"
    code, captured = identify_cli(*runs["folders"][:2], "--held-out", runs["folders"][2],
                                  "--out", out, capsys=capsys)
    assert code == 0, captured.err
    assert sorted(p.name for p in out.iterdir()) == ["fit.png", "identified.toml",
                                                     "manifest.json", "report.json",
                                                     "report.md"]
    text = (out / "identified.toml").read_text()
    data = tomllib.loads(text)
    assert set(data) == {"robot", "controller"} and set(data["robot"]) == set(ROBOT_FIELDS)
    assert data["robot"] == data["controller"]["model"]
    assert text.count("  # identified: ") == 2 * 5
    assert text.count("  # fixed at the prior: ") == 2 * 3
    scenario, _ = sc.load("paper-eight", overlays=[out / "identified.toml"])
    assert scenario.robot.model_dump().items() >= data["robot"].items()
    assert scenario.controller.model.model_dump().items() >= data["controller"]["model"].items()
    report = json.loads((out / "report.json").read_text())
    truth = runs["robot"]
    for name in ROBOT_FIELDS:
        f = report["fields"][f"controller.model.{name}"]
        assert f["value"] == data["controller"]["model"][name]
        if f["identified"]:
            assert f["std"] > 0 and abs(f["value"] - getattr(truth, name)) < 4 * f["std"], name
        else:
            assert f["std"] is None and f["value"] == f["prior"]
    assert report["fields"]["controller.model.mass_kg"]["prior"] == 31.0  # the run's model
    assert report["uncertainty"]["method"] == "block bootstrap over time"
    assert "d1_mean_N" in report["environment"] and "d1_mean_N" not in text
    two = report["prediction"]["2s"]
    assert two["identified"]["v_rms_m_s"] < 0.2 * two["prior"]["v_rms_m_s"]
    assert two["identified"]["omega_rms_rad_s"] < 0.2 * two["prior"]["omega_rms_rad_s"]
    assert report["samples"]["fraction_rejected"] == 0.0
    assert "block bootstrap" in (out / "report.md").read_text()
    code, captured = identify_cli(runs["folders"][0], "--out", out, capsys=capsys)
    assert code == 2 and "--force" in captured.err  # never silently overwritten
    code, captured = identify_cli(runs["folders"][0], "--out", out, "--force", "--no-plots",
                                  capsys=capsys)
    assert code == 0 and not (out / "fit.png").exists()  # replaced as a whole


def test_without_wheel_speeds_r_and_l_stay_at_the_prior_and_say_so(runs, tmp_path, capsys):
    out = tmp_path / "bare"
    code, captured = identify_cli(runs["bare"], "--out", out, "--no-plots", capsys=capsys)
    assert code == 0, captured.err
    assert "R and l fixed at the prior" in captured.err
    text = (out / "identified.toml").read_text()
    assert "wheel_radius_m = 0.0975  # fixed at the prior: the logs have no wheel speeds" in text
    report = json.loads((out / "report.json").read_text())
    assert report["fields"]["controller.model.half_track_m"]["identified"] is False
    # the combinations are still identified, whatever R and l
    c = report["combinations"]["R_M_v_kgm"]
    assert abs(c["value"] / (0.0975 * runs["robot"].linear_inertia_kg) - 1) < 0.01


def test_a_csv_file_through_a_column_map_with_a_scale(runs, tmp_path, capsys):
    s = runs["signals"][0]
    csv = tmp_path / "robot.csv"
    write_float_columns_csv(csv, {"ms": s["t_s"] * 1e3, "er": s["tau_right_Nm"],
                                  "el": s["tau_left_Nm"], "vx": s["v_m_s"],
                                  "wz": s["omega_rad_s"]})
    column_map = tmp_path / "map.toml"
    column_map.write_text('[columns]\nt_s = "ms"\ntau_right_Nm = "er"\ntau_left_Nm = "el"\n'
                          'v_m_s = "vx"\nomega_rad_s = "wz"\n[scale]\nt_s = 1e-3\n')
    out = tmp_path / "csv"
    code, captured = identify_cli(csv, "--columns", column_map, "--prior", "paper-eight",
                                  "--out", out, "--no-plots", capsys=capsys)
    assert code == 0, captured.err
    report = json.loads((out / "report.json").read_text())
    assert report["prior_source"].startswith("--prior paper-eight")
    mass = report["fields"]["controller.model.mass_kg"]
    assert abs(mass["value"] - 27.0) < 0.1 and mass["identified"]


def _poor_log(tmp_path):
    t = np.arange(4000) * 0.005
    csv = tmp_path / "straight.csv"
    write_float_columns_csv(csv, {"t_s": t, "tau_right_Nm": 0.5 + 0.01 * np.sin(t),
                                  "tau_left_Nm": 0.5 + 0.01 * np.sin(t), "v_m_s": 0.01 * t,
                                  "omega_rad_s": np.zeros_like(t)})
    return csv


@pytest.mark.parametrize(("case", "expected"), [
    ("no torques", "no column 'tau_right_Nm'"),
    ("missing column", "no column 'odom_vx' (for v_m_s)"),
    ("map lacks a signal", "[columns] names no column for omega_rad_s"),
    ("csv without map", "needs --columns MAP.toml"),
    ("poor data", "excite the robot too little"),
    ("no logs", "give at least one LOG"),
    ("bag", "--bag"),
    ("bad wheel joints", "--wheel-joints: expected two names separated by a comma"),
])
def test_bad_input_is_one_line_exit_2(case, expected, runs, tmp_path, capsys):
    out = tmp_path / "out"
    column_map = tmp_path / "map.toml"
    names = dict(t_s="t_s", tau_right_Nm="tau_right_Nm", tau_left_Nm="tau_left_Nm",
                 v_m_s="v_m_s", omega_rad_s="omega_rad_s")
    args = []
    if case == "no torques":
        folder = tmp_path / "run"
        folder.mkdir()
        s = runs["signals"][0]
        write_float_columns_csv(folder / "timeseries.csv",
                                {n: s[n] for n in SIGNALS if not n.startswith("tau_")})
        args = [folder]
    elif case in ("missing column", "map lacks a signal", "poor data"):
        if case == "missing column":
            names["v_m_s"] = "odom_vx"
        if case == "map lacks a signal":
            del names["omega_rad_s"]
        column_map.write_text("[columns]\n" + "".join(f'{k} = "{v}"\n'
                                                      for k, v in names.items()))
        args = [_poor_log(tmp_path), "--columns", column_map]
    elif case == "csv without map":
        args = [_poor_log(tmp_path)]
    elif case == "bag":
        args = ["--bag", tmp_path / "no-such-bag"]
    elif case == "bad wheel joints":
        args = ["--bag", tmp_path / "no-such-bag", "--wheel-joints", "left"]
    code, captured = identify_cli(*args, "--out", out, capsys=capsys)
    assert code == 2
    assert expected in captured.err and len(captured.err.strip().splitlines()) == 1
    assert not out.exists()


def test_the_excitation_refusal_names_the_fix(tmp_path, capsys):
    column_map = tmp_path / "map.toml"
    column_map.write_text('[columns]\nt_s = "t_s"\ntau_right_Nm = "tau_right_Nm"\n'
                          'tau_left_Nm = "tau_left_Nm"\nv_m_s = "v_m_s"\n'
                          'omega_rad_s = "omega_rad_s"\n')
    code, captured = identify_cli(_poor_log(tmp_path), "--columns", column_map, "--out",
                                  tmp_path / "o", capsys=capsys)
    assert code == 2 and "syntrack identify --excitation SCENARIO" in captured.err
    assert "95th percentile of |omega| is 0 rad/s" in captured.err


def test_every_topic_a_bag_is_read_by_is_an_option_passed_through(tmp_path, monkeypatch):
    """Each BagTopics field that ros.bag_log reads (all but cmd_vel) has its option, and
    what is given reaches the reader, for --bag and for a bag's folder given as a LOG."""
    from dataclasses import fields

    from syntrack.identify import readers
    from syntrack.ros.score import BagTopics

    given = {}

    def reader(path, topics, label="--bag "):
        given[label] = topics
        raise UserError("stop here")

    monkeypatch.setattr(readers, "read_bag_log", reader)
    from syntrack.tuning.cma_process import portable_numpy_env

    for key, value in portable_numpy_env().items():  # so the command runs in this process
        monkeypatch.setenv(key, value)
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / readers.BAG_METADATA).write_text("rosbag2_bagfile_information: {}\n")
    options = {"odom": "o", "effort": "e", "control": "c", "joint_states": "j"}
    args = [arg for key, name in options.items()
            for arg in (f"--{key.replace('_', '-')}-topic", name)]
    args += ["--wheel-joints", "l,r", "--wheel-order", "right,left"]
    expected = {**options, "wheel_joints": ("l", "r"), "wheel_order": ("right", "left")}
    assert set(expected) == {f.name for f in fields(BagTopics)} - {"cmd_vel"}
    assert main(["identify", "--bag", str(bag), *args, "--out", str(tmp_path / "a")]) == 2
    assert main(["identify", str(bag), *args, "--out", str(tmp_path / "b")]) == 2
    assert given == {"--bag ": expected, "": expected}


def test_identify_runs_held_to_portable_numpy_and_gives_the_same_bits_on_other_kernels(
        runs, tmp_path):
    """Started on any OpenBLAS kernel, identify re-runs itself on the portable ones: the
    same files, byte for byte (the machine's own kernels gave other last bits)."""
    import os
    import subprocess
    import sys

    outputs = []
    for kernels in ("Haswell", "Nehalem"):
        out = tmp_path / kernels
        env = {**os.environ, "OPENBLAS_CORETYPE": kernels}
        done = subprocess.run([sys.executable, "-m", "syntrack", "identify",
                               *map(str, runs["folders"][:2]), "--out", str(out), "--no-plots",
                               "--draws", "40", "--quiet"], env=env, capture_output=True,
                              text=True, timeout=600, check=False)
        assert done.returncode == 0, done.stderr
        outputs.append([(out / name).read_bytes() for name in ("identified.toml",
                                                                "report.json")])
    assert outputs[0] == outputs[1]
