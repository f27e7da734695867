"""`syntrack tune`, `syntrack compare` and `syntrack compare --tune` on Dask: on --workers 2 (a
LocalCluster) and on a real scheduler with two workers on the loopback interface
(--scheduler), every output the same bytes as in this process (report.json: all but its
timings)."""

import re
import subprocess

import pytest

from syntrack.cli import main

EIGHT = ["paper-eight", "--set", "duration_s=4", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
BUDGET = ["--runs-per-candidate", "12", "--generations", "2", "--candidates", "4",
          "--holdout", "40", "--vary", "robot.mass_kg=uniform:-20%,+20%"]
QUIET = ["--no-plots", "--quiet"]
COMMANDS = {
    "tune": ["tune", *EIGHT, "--gains", "k_x,T_v_s", *BUDGET, *QUIET],
    # the held-out runs repeated on another scenario (a heavier robot) are sliced there too
    "tune --check": ["tune", *EIGHT, "--gains", "k_x,T_v_s", *BUDGET, "--check",
                     "paper-eight --set duration_s=4 --set metrics.steady_from_s=2 "
                     "--set robot.mass_kg=35", *QUIET],
    "compare": ["compare", *EIGHT, "--controllers",
                "cascade-synergetic,cascade-pi,kinematic-ideal", "--runs", "33", *QUIET],
    # kinematic-ideal applies no torques: compare --tune leaves it out
    "compare --tune": ["compare", *EIGHT, "--controllers",
                       "cascade-synergetic,cascade-pi,kinematic-ideal", "--tune", *BUDGET,
                       *QUIET],
}
TUNE_FILES = ["candidates.csv", "history.csv", "report.json", "report.md", "scenario.toml",
              "tuned.toml"]
FILES = {
    "tune": TUNE_FILES,
    "tune --check": TUNE_FILES,
    "compare": ["comparison.csv", "comparison.md", "scenario.toml"],
    "compare --tune": sorted(["comparison.csv", "comparison.md", "scenario.toml",
                              *(f"{c}/{f}" for c in ("cascade-pi", "cascade-synergetic")
                                for f in TUNE_FILES)]),
}
TIMING = re.compile(r'\n  "timing": \{[^}]*\}')


def outputs(folder) -> dict[str, bytes]:
    """Every file under `folder` by its relative path, each report.json without its timings
    (which differ from run to run, and only they: there is exactly one timing block), less
    the folder's manifest.json (the command line and the time it was written)."""
    files = {}
    for p in sorted(folder.rglob("*")):
        if not p.is_file() or p == folder / "manifest.json":
            continue
        name, data = p.relative_to(folder).as_posix(), p.read_bytes()
        if p.name == "report.json":
            text = data.decode()
            assert len(TIMING.findall(text)) == 1, name
            data = TIMING.sub("", text).encode()
        files[name] = data
    return files


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    """outputs(folder) of a command of COMMANDS run in this process (the default executor),
    run once for the module on first use."""
    done = {}

    def of(command: str) -> dict[str, bytes]:
        if command not in done:
            out = tmp_path_factory.mktemp("in-process") / "out"
            assert main([*COMMANDS[command], "--out", str(out)]) == 0
            done[command] = outputs(out)
            assert sorted(done[command]) == FILES[command]
        return done[command]

    return of


def assert_same_outputs(expected: dict[str, bytes], folder) -> None:
    got = outputs(folder)
    assert sorted(got) == sorted(expected)
    for name in expected:
        assert got[name] == expected[name], name


@pytest.mark.parametrize("command", list(COMMANDS))
def test_two_local_workers_write_the_in_process_outputs(command, in_process, tmp_path,
                                                        monkeypatch):
    from syntrack.campaign import executor

    submitted = []  # the tasks handed to the LocalCluster: its run, not this process's
    real_run = executor.Dask.run

    def run(self, task, items, *args, **kwargs):
        items = list(items)
        submitted.extend(items)
        return real_run(self, task, items, *args, **kwargs)

    monkeypatch.setattr(executor.Dask, "run", run)
    out = tmp_path / "out"
    assert main([*COMMANDS[command], "--workers", "2", "--out", str(out)]) == 0
    assert submitted
    assert_same_outputs(in_process(command), out)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_scheduler_on_loopback_writes_the_in_process_outputs(command, in_process,
                                                               loopback_cluster, tmp_path,
                                                               syntrack_cmd, cli_env):
    """The command line as a user gives it, its tasks run by two `dask worker` processes
    (the fixture checks that they and the scheduler are stopped, and its port closed)."""
    out = tmp_path / "out"
    before = loopback_cluster.tasks_run()
    done = subprocess.run([*syntrack_cmd, *COMMANDS[command], "--scheduler",
                           loopback_cluster.address, "--out", str(out)],
                          env=cli_env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert loopback_cluster.tasks_run() > before  # the slices ran on the cluster's workers
    assert_same_outputs(in_process(command), out)


def test_a_worker_killed_mid_tune_changes_no_output(in_process, loopback_cluster, tmp_path,
                                                    syntrack_cmd, cli_env):
    """The worker killed holds slices of the tune at that moment: Dask runs them again on the
    other one, and every output is the same. Runs last here: a fresh worker takes its place."""
    out = tmp_path / "out"
    code, err, running_at_kill = loopback_cluster.kill_a_busy_worker_during(
        [*syntrack_cmd, *COMMANDS["tune"], "--scheduler", loopback_cluster.address, "--out",
         str(out)], cli_env)
    assert code == 0, err
    assert running_at_kill  # the kill came mid-tune
    assert_same_outputs(in_process("tune"), out)


@pytest.mark.parametrize("command", ["tune", "compare"])
def test_a_scheduler_that_is_not_there_is_one_line_exit_2(command, nothing_listening, tmp_path,
                                                          capsys, monkeypatch):
    from syntrack.campaign import executor

    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 1)
    address = nothing_listening
    out = tmp_path / "out"
    assert main([*COMMANDS[command], "--scheduler", address, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"error: --scheduler {address}: cannot connect: "), err
    assert not out.exists()
