"""`syntrack montecarlo` on Dask: the same runs.csv and summary.json as in this process, bit
for bit, on a LocalCluster (--workers) and on a real scheduler on the loopback interface
(--scheduler), also when a worker is killed mid-study; a failing chunk's error."""

import json
import subprocess

import pytest

from syntrack import montecarlo as mc
from syntrack.cli import main

SHORT = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
VARY = ["--vary", "robot.mass_kg=uniform:-20%,+20%", "--vary", "initial.x_m=uniform:-0.5,0.5"]
N_RUNS = 4096
SEED = 11


def study(*extra: str) -> list[str]:
    return ["montecarlo", "paper-eight", "--runs", str(N_RUNS), "--seed", str(SEED), *VARY,
            *SHORT, "--no-plots", "--quiet", *extra]


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    """The study in this process (today's default executor): its folder."""
    out = tmp_path_factory.mktemp("in-process") / "mc"
    assert main([*study(), "--out", str(out)]) == 0
    return out


def assert_same_study(a, b) -> None:
    assert (a / "runs.csv").read_bytes() == (b / "runs.csv").read_bytes()
    assert (a / "summary.json").read_bytes() == (b / "summary.json").read_bytes()


def test_local_cluster_of_two_workers_gives_the_in_process_study(in_process, tmp_path,
                                                                   syntrack_cmd, cli_env):
    out = tmp_path / "mc"
    done = subprocess.run([*syntrack_cmd, *study("--workers", "2", "--chunk-runs", "1024",
                                                 "--out", str(out))],
                          env=cli_env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert_same_study(in_process, out)
    assert sorted(p.name for p in (out / "shards").iterdir()) == [
        *(f"runs-{a:010d}-{a + 1024:010d}.parquet" for a in range(0, N_RUNS, 1024)),
        "study.json"]


def test_a_scheduler_on_loopback_gives_the_in_process_study(in_process, loopback_cluster,
                                                            tmp_path, syntrack_cmd, cli_env):
    out = tmp_path / "mc"
    done = subprocess.run([*syntrack_cmd, *study("--scheduler", loopback_cluster.address,
                                                 "--chunk-runs", "512", "--out", str(out))],
                          env=cli_env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert_same_study(in_process, out)


def test_a_failing_chunk_fails_the_study_with_its_error_and_runs(loopback_cluster, tmp_path,
                                                                 syntrack_cmd, cli_env):
    """A sampled mass <= 0 at run `bad`, in the study's last chunk: that chunk fails the
    study, exit 2, one line naming the chunk's runs, the study's seed and the run; the
    chunks completed by then are kept, whole, in runs.csv."""
    from syntrack import scenario as sc
    from syntrack.errors import UserError

    spec, seed, chunk_runs = "robot.mass_kg=normal:30%", 0, 64
    scenario, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1"])
    setup = sc.Setup.of(scenario, label)
    v = [mc.parse_variation(spec, scenario)]

    def refused(i: int) -> bool:
        try:
            mc.run_components(setup, v, mc.sample_values(mc.run_seed(seed, i), v))
        except UserError:
            return True
        return False

    bad = next(i for i in range(1, 100_000) if refused(i))
    first = bad // chunk_runs * chunk_runs
    assert first >= 2 * chunk_runs  # the premise: whole chunks before it
    out = tmp_path / "mc"
    done = subprocess.run(
        [*syntrack_cmd, "montecarlo", "paper-eight", "--runs", str(first + chunk_runs),
         "--seed", str(seed), "--vary", spec, *SHORT, "--no-plots", "--quiet",
         "--scheduler", loopback_cluster.address, "--chunk-runs", str(chunk_runs),
         "--out", str(out)], env=cli_env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert done.stderr.startswith(
        f"error: runs {first}..{first + chunk_runs - 1} of the study with seed {seed}: "
        f"--vary: run {bad} (seed {mc.run_seed(seed, bad)})"), done.stderr
    if out.exists():  # the chunks that completed before the failing one came back
        summary = json.loads((out / "summary.json").read_text())
        assert summary["complete"] is False and summary["error"] in done.stderr
        runs = list(mc.read_rows(out / "runs.csv")["run"])
        assert len(runs) == summary["runs"] and len(runs) % chunk_runs == 0
        assert runs == sorted(runs) and all(r < first for r in runs)


def test_a_worker_killed_mid_study_loses_no_run(in_process, loopback_cluster, tmp_path,
                                                syntrack_cmd, cli_env):
    """The worker killed is one that holds tasks of the study at that moment, so they must
    be run again elsewhere. Runs last here: a fresh worker takes its place."""
    out = tmp_path / "mc"
    code, err, running_at_kill = loopback_cluster.kill_a_busy_worker_during(
        [*syntrack_cmd, *study("--scheduler", loopback_cluster.address, "--chunk-runs", "256",
                               "--out", str(out))], cli_env)
    assert code == 0, err
    assert running_at_kill  # the kill came mid-study
    assert_same_study(in_process, out)
