"""The `syntrack` command, run as a subprocess on built-in and checked-in scenarios."""

import importlib.metadata
import json
import os
import signal
import subprocess
import threading
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from syntrack import cli, compare
from syntrack.cli import main
from syntrack.plotting import FIGURE_NAMES
from syntrack.results import SIGNALS

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
EXAMPLES = ROOT / "examples"


def run(cmd, *args, env=None):
    return subprocess.run([*cmd, *args], capture_output=True, text=True, env=env, timeout=120)


def test_run_builtin_writes_everything(syntrack_cmd, cli_env, tmp_path):
    out = tmp_path / "sq"
    p = run(syntrack_cmd, "run", "paper-square", "--out", str(out), env=cli_env)
    assert p.returncode == 0, p.stderr
    assert "paper-square" in p.stdout and "steady" in p.stdout
    metrics = json.loads((out / "metrics.json").read_text())
    for window in ("whole", "steady"):
        for key in ("rmse_position_m", "max_position_error_m", "rmse_heading_rad",
                    "max_abs_wheel_torque_Nm", "control_effort_N2m2s"):
            assert metrics[window][key] > 0
    assert metrics["diverged"] is False
    assert metrics["steady"]["rmse_position_m"] < metrics["whole"]["rmse_position_m"]
    ts = pd.read_csv(out / "timeseries.csv")
    assert list(ts.columns) == list(SIGNALS) and len(ts) == 20001
    assert np.isfinite(ts.to_numpy()).all()
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(FIGURE_NAMES)
    assert all((out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in pngs)


def test_resolved_scenario_reproduces_the_run_bit_for_bit(syntrack_cmd, cli_env, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    p = run(syntrack_cmd, "run", "paper-eight", "--seed", "11", "--set", "controller.k_x=2.5",
            "--no-plots", "--quiet", "--out", str(a), env=cli_env)
    assert p.returncode == 0 and p.stdout == "", p.stderr
    p = run(syntrack_cmd, "run", str(a / "scenario.toml"), "--no-plots", "--quiet",
            "--out", str(b), env=cli_env)
    assert p.returncode == 0, p.stderr
    assert (a / "timeseries.csv").read_bytes() == (b / "timeseries.csv").read_bytes()
    assert (a / "metrics.json").read_text() == (b / "metrics.json").read_text()
    assert "seed = 11" in (a / "scenario.toml").read_text()


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_checked_in_examples_run(example, tmp_path):
    assert main(["run", str(example), "--no-plots", "--quiet", "--out", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["diverged"] is False
    assert metrics["steady"]["rmse_position_m"] < 0.5


def test_no_disturbance_flag(tmp_path):
    assert main(["run", "paper-eight", "--no-disturbance", "--no-plots", "--quiet",
                 "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["recovery_times_s"] == [] and m["steady"]["rmse_position_m"] < 1e-3
    assert "enabled = false" in (tmp_path / "scenario.toml").read_text()


def test_scenarios_and_show(capsys):
    assert main(["scenarios"]) == 0
    listing = capsys.readouterr().out
    assert "paper-square" in listing and "paper-eight" in listing
    assert main(["show", "paper-eight", "--set", "controller.k_x=3"]) == 0
    shown = capsys.readouterr().out
    assert "k_x = 3.0" in shown and "[disturbance.slip]" in shown


def test_diverged_run_exits_3_and_says_when_and_why(tmp_path, capsys):
    code = main(["run", "paper-eight", "--set", "controller.T_v_s=1e-4", "--no-plots",
                 "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 3
    assert "diverged at t = 0.01 s" in err and "|v| exceeded" in err
    ts = pd.read_csv(tmp_path / "timeseries.csv")
    assert np.isfinite(ts.to_numpy()).all() and len(ts) < 20001


BAD_ARGS = [
    (["run", "paper-eight", "--set", "controller.kx=1"], "did you mean 'k_x'"),
    (["run", "paper-eight", "--set", "robot.mass_kg=0"], "robot.mass_kg: should be greater"),
    (["run", "paper-eight", "--set", "robot.mass_kg=inf"], "robot.mass_kg: should be a finite"),
    (["run", "paper-eight", "--set", "controller.k_theta=-1"], "controller.k_theta"),
    (["run", "paper-eight", "--set", "trajectory.kind=spiral"], "trajectory.kind: 'spiral'"),
    (["run", "paper-eight", "--set", "controller.kind=mpc"], "controller.kind: 'mpc'"),
    (["run", "paper-eight", "--set", "dt_s=1000"], "dt_s"),
    (["run", "paper-eight", "--set", "disturbance.slip.period_s=0"], "slip.period_s"),
    (["run", "paper-eight", "--set", "duration_s=1e8"], "GiB"),
    (["run", str(DATA / "bad-syntax.toml")], "bad-syntax.toml: TOML syntax error"),
    (["run", str(DATA / "bad-key.toml")], "bad-key.toml: controller.kx: unknown key"),
    (["run", str(DATA / "bad-formula.toml")], "bad-formula.toml: trajectory.x: formula"),
    (["run", "no/such/file.toml"], "no such scenario file"),
    (["run", "paper-nine"], "not a built-in scenario (mujoco-eight, mujoco-square, paper-eight"),
    (["run", "paper-eight", "--seed", "-1"], "--seed: expected an integer >= 0"),
    (["run", "paper-eight", "--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["fly"], "invalid choice: 'fly'"),
]


@pytest.mark.parametrize("argv,expected", BAD_ARGS, ids=lambda a: " ".join(a)[:40])
def test_bad_input_one_line_exit_2(argv, expected, capsys, tmp_path):
    code = main([*argv, "--out", str(tmp_path)] if argv[0] == "run" else argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2
    assert len(lines) == 1, captured.err
    assert expected in lines[0]
    assert not any(tmp_path.iterdir())  # nothing ran, nothing written


IMPLAUSIBLE = [  # (key, value, what the message says)
    ("robot.mass_kg", "1e308", "robot.mass_kg: outside the plausible range 0.001 .. 1e5 kg, "
     "got 1e+308"),
    ("robot.wheel_radius_m", "1e-300", "robot.wheel_radius_m: outside the plausible range "
     "1e-4 .. 10 m"),
    ("disturbance.slip.period_s", "1e-300", "disturbance.slip.period_s: outside the plausible "
     "range 1e-6 .. 1e9 s"),
    ("dt_s", "1e-300", "dt_s: outside the plausible range 1e-9 .. 1e4 s"),
    ("trajectory.amplitude_m", "1e308", "trajectory.amplitude_m: outside the plausible range "
     "0.001 .. 1e6 m"),
]


@pytest.mark.parametrize("surface", ["--set", "file"])
@pytest.mark.parametrize("key,value,expected", IMPLAUSIBLE, ids=[k for k, *_ in IMPLAUSIBLE])
def test_an_implausible_value_is_refused_in_one_line(surface, key, value, expected, capsys,
                                                     tmp_path):
    """A run that would end in exit 3 with a folder left (1e308 kg) is bad input instead."""
    if surface == "--set":
        argv = ["run", "paper-eight", "--set", f"{key}={value}"]
    else:
        *tables, name = key.split(".")
        path = tmp_path / "s.toml"
        path.write_text("".join(f"[{t}]\n" for t in [".".join(tables)] if tables)
                        + f"{name} = {value}\n")
        argv = ["run", str(path)]
    code = main([*argv, "--no-plots", "--out", str(tmp_path / "out")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and expected in lines[0], lines
    assert not (tmp_path / "out").exists()
    assert {p.name for p in tmp_path.iterdir()} <= {"s.toml"}  # no staging folder left


def test_an_implausible_sample_is_refused_before_a_study_starts(capsys, tmp_path):
    code = main(["montecarlo", "paper-eight", "--runs", "4", "--vary",
                 "robot.mass_kg=uniform:1e6,2e6", "--out", str(tmp_path / "out")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert "robot.mass_kg: outside the plausible range 0.001 .. 1e5 kg" in lines[0]
    assert not any(tmp_path.iterdir())


def test_bad_input_as_a_process_has_no_traceback(syntrack_cmd, cli_env):
    p = run(syntrack_cmd, "run", str(DATA / "bad-key.toml"), env=cli_env)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and p.stderr.count("\n") == 1
    assert "did you mean 'kx'" not in p.stderr and "unknown key" in p.stderr


SHORT = ["--set", "duration_s=24"]  # the steady window (t >= 20 s) still inside the run


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


COMMANDS = {  # each command, and the function that would do its simulation work
    "run": (["run", "paper-eight", *SHORT], "syntrack.scenario.Setup.simulate"),
    "montecarlo": (["montecarlo", "paper-eight", "--runs", "4", *SHORT],
                   "syntrack.montecarlo.study.run_study"),
    "compare": (["compare", "paper-eight", "--controllers", "cascade-pi", *SHORT],
                "syntrack.compare.run_comparison"),
}


@pytest.mark.parametrize("command", COMMANDS)
def test_existing_out_is_refused_before_anything_runs(command, tmp_path, capsys, monkeypatch):
    argv, work = COMMANDS[command]

    def must_not_run(*args, **kwargs):
        raise AssertionError(f"{work} ran although --out was refused")

    monkeypatch.setattr(work, must_not_run)
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text("an earlier run")
    code = main([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith(f"error: --out {out}: exists and is not empty")
    assert "--force" in err and "Traceback" not in err
    assert _tree(tmp_path) == ["out", "out/metrics.json"]
    assert (out / "metrics.json").read_text() == "an earlier run"


def test_existing_out_refused_as_a_process_without_traceback(syntrack_cmd, cli_env, tmp_path):
    (tmp_path / "old.txt").write_text("x")
    p = run(syntrack_cmd, "run", "paper-eight", "--out", str(tmp_path), env=cli_env)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and "--force" in p.stderr and "Traceback" not in p.stderr
    assert _tree(tmp_path) == ["old.txt"]


def test_force_replaces_the_folder_as_a_whole(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "paper-eight", *SHORT, "--quiet", "--out", str(out)]) == 0
    assert len(list(out.glob("*.png"))) == len(FIGURE_NAMES)
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--out", str(out)]) == 2
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--force",
                 "--out", str(out)]) == 0
    assert _tree(out) == ["manifest.json", "metrics.json", "scenario.toml",
                          "timeseries.csv"]  # no stale figure
    assert _tree(tmp_path) == ["out", *(f"out/{n}" for n in _tree(out))]  # nothing beside it
    assert main(["run", "paper-eight", "--force", "--out", str(out / "metrics.json")]) == 2


def _interrupt_while_writing_figures(monkeypatch, module, name, how):
    """Make the figure writer write one file, then be interrupted (or fail)."""
    import importlib

    target = importlib.import_module(module)

    def interrupted(*args, **kwargs):
        out = next(a for a in args if hasattr(a, "mkdir"))
        (out / "half-a-figure.png").write_bytes(b"\x89PNG")
        if how == "SIGTERM":
            os.kill(os.getpid(), signal.SIGTERM)  # main()'s handler raises here
        elif how == "SIGINT":
            raise KeyboardInterrupt
        raise RuntimeError("a bug in the figures")

    monkeypatch.setattr(target, name, interrupted)


CASES = {"run": (["run", "paper-eight", *SHORT], "syntrack.plotting", "save_figures"),
         "compare": (["compare", "paper-eight", "--controllers", "cascade-pi", *SHORT],
                     "syntrack.plotting", "save_comparison_figures")}


@pytest.mark.parametrize("how,code", [("SIGINT", 130), ("SIGTERM", 143)])
@pytest.mark.parametrize("command", CASES)
def test_an_interrupted_command_leaves_no_folder(command, how, code, tmp_path, monkeypatch,
                                                 capsys):
    argv, module, name = CASES[command]
    _interrupt_while_writing_figures(monkeypatch, module, name, how)

    def not_main(signum, frame):  # what a SIGTERM does without main()'s own handler
        raise AssertionError("SIGTERM reached the handler outside main()")

    before = signal.signal(signal.SIGTERM, not_main)
    try:
        assert main([*argv, "--quiet", "--out", str(tmp_path / "new" / "out")]) == code
        assert signal.getsignal(signal.SIGTERM) is not_main  # main() put it back
    finally:
        signal.signal(signal.SIGTERM, before)
    assert capsys.readouterr().err == f"syntrack: interrupted by {how}; nothing was written\n"
    assert _tree(tmp_path) == []  # no folder, no staging folder, no parents it created


def test_an_interrupted_force_keeps_the_earlier_folder_intact(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--out", str(out)]) == 0
    before = {n: (out / n).read_bytes() for n in _tree(out)}
    _interrupt_while_writing_figures(monkeypatch, "syntrack.plotting", "save_figures", "SIGINT")
    assert main(["run", "paper-eight", "--seed", "5", *SHORT, "--force", "--quiet",
                 "--out", str(out)]) == 130
    assert {n: (out / n).read_bytes() for n in _tree(out)} == before
    assert _tree(tmp_path) == ["out", *(f"out/{n}" for n in before)]


def test_a_failing_command_leaves_no_folder(tmp_path, monkeypatch):
    _interrupt_while_writing_figures(monkeypatch, "syntrack.plotting", "save_figures", "bug")
    with pytest.raises(RuntimeError, match="a bug in the figures"):
        main(["run", "paper-eight", *SHORT, "--quiet", "--out", str(tmp_path / "out")])
    assert _tree(tmp_path) == []


def test_version(syntrack_cmd, cli_env):
    p = run(syntrack_cmd, "--version", env=cli_env)
    assert p.returncode == 0 and p.stderr == ""
    assert p.stdout == f"syntrack {importlib.metadata.version('syntrack')}\n"


def test_version_falls_back_to_pyproject_when_not_installed(monkeypatch):
    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", not_installed)
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert cli.version() == pyproject["project"]["version"]


def test_compare_with_the_kinematic_reference_on_a_noisy_scenario(tmp_path, capsys):
    """paper-eight has torque noise on, which the kinematic plant refuses: the kinematic
    reference runs without it (it applies no torques), every other controller with it."""
    out = tmp_path / "cmp"
    assert main(["compare", "paper-eight", "--controllers", "kinematic-ideal,cascade-pi",
                 *SHORT, "--no-plots", "--quiet", "--out", str(out)]) == 0, capsys.readouterr()
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["controller"]) == ["kinematic-ideal", "cascade-pi"]
    assert (table["diverged"] == 0).all() and table["steady.rmse_position_m.mean"].notna().all()


def test_compare_on_a_shaped_scenario_leaves_out_the_finite_difference_variant(tmp_path, capsys):
    """With shaping on, the inner loop takes the shaped command's exact rate, so
    cascade-synergetic-fd would be cascade-synergetic under another name: the default set
    leaves it out, and asking for it is refused naming both keys."""
    out = tmp_path / "cmp"
    shaped = ["--set", "plant=dynamic", *SHORT, "--no-plots", "--quiet"]
    assert main(["compare", "mujoco-square", *shaped, "--out", str(out)]) == 0, (
        capsys.readouterr())
    names = list(pd.read_csv(out / "comparison.csv")["controller"])
    assert "cascade-synergetic-fd" not in names and "cascade-synergetic" in names
    assert len(names) == len(set(names)) == len(compare.CONTROLLERS) - 1
    capsys.readouterr()
    assert main(["compare", "mujoco-square", *shaped, "--controllers", "cascade-synergetic-fd",
                 "--out", str(tmp_path / "fd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "shaping" in err and "cascade-synergetic-fd" in err, err


@pytest.mark.parametrize("command", COMMANDS)
def test_force_refuses_a_folder_that_is_not_a_syntrack_output(command, tmp_path, capsys,
                                                              monkeypatch):
    """`--out ~/Documents --force` used to delete ~/Documents: --force replaces only a folder
    with a manifest.json of syntrack's at its top (every output folder has one)."""
    argv, work = COMMANDS[command]

    def must_not_run(*args, **kwargs):
        raise AssertionError(f"{work} ran although --out was refused")

    monkeypatch.setattr(work, must_not_run)
    out = tmp_path / "Documents"
    (out / "photos").mkdir(parents=True)
    (out / "thesis.tex").write_text("years of work")
    code = main([*argv, "--force", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err == (f"error: --out {out}: exists and is not a syntrack output folder (no "
                   "manifest.json in it); --force only replaces a syntrack output folder: "
                   "choose another --out\n")
    assert _tree(tmp_path) == ["Documents", "Documents/photos", "Documents/thesis.tex"]


def _signal_after_publishing(monkeypatch, how: str):
    """Send `how` (SIGINT or SIGTERM) to the main thread as the staging folder is renamed
    into place (after that rename)."""
    real = os.rename

    def rename(src, dst):
        real(src, dst)
        if ".partial-" in Path(src).name:
            signal.pthread_kill(threading.main_thread().ident, getattr(signal, how))

    monkeypatch.setattr("syntrack.outputs.os.rename", rename)


@pytest.mark.parametrize("how,code", [("SIGINT", 130), ("SIGTERM", 143)])
@pytest.mark.parametrize("command", ["run", "compare"])
def test_a_signal_as_the_results_are_put_in_place_says_they_are_complete(
        command, how, code, tmp_path, monkeypatch, capsys):
    """The signal is held through the renames and raised after them: --out is complete, the
    earlier folder is gone (it survived as .out.replaced-PID), and the message says so instead
    of "nothing was written"."""
    argv = [*COMMANDS[command][0], "--no-plots", "--quiet", "--out", str(tmp_path / "out")]
    assert main([*argv, "--seed", "3"]) == 0
    first = _tree(tmp_path / "out")
    (tmp_path / "out" / "scenario.toml").unlink()  # of the earlier run
    _signal_after_publishing(monkeypatch, how)
    assert main([*argv, "--force"]) == code
    assert capsys.readouterr().err == (f"syntrack: interrupted by {how} as its results were "
                                       f"put in place; {tmp_path / 'out'} is complete\n")
    assert _tree(tmp_path) == ["out", *(f"out/{n}" for n in first)]
