"""A scheduler killed (SIGKILL) mid-command loses nothing that had come back: one line naming
the scheduler, exit 1, no traceback, and the partial outputs that Ctrl-C leaves. A Monte
Carlo study keeps its completed chunks ("complete": false) and `--resume` on a new scheduler
completes it, runs.csv and summary.json the in-process study's bytes; a tune keeps its best
gains so far (the rest of it runs in this process), and loses nothing when the scheduler goes
after its search; a comparison writes nothing."""

import json
import subprocess

import pytest

from syntrack import montecarlo as mc
from syntrack.cli import main
from syntrack.outputs import STAGING_MARK

SHORT = ["--set", "duration_s=4", "--set", "metrics.steady_from_s=2"]
N_RUNS, CHUNK_RUNS = 4096, 256  # 16 chunks
STUDY = ["montecarlo", "paper-eight", "--runs", str(N_RUNS), "--seed", "3",
         "--vary", "robot.mass_kg=uniform:-20%,+20%", *SHORT, "--no-plots", "--quiet"]
LOST = "lost the connection to the scheduler (stopped, killed or unreachable)"


def test_a_study_keeps_its_chunks_and_resumes_on_a_new_scheduler(loopback_clusters, tmp_path,
                                                                  syntrack_cmd, cli_env):
    whole = tmp_path / "whole"
    assert main([*STUDY, "--out", str(whole)]) == 0  # in this process, no shards
    out = tmp_path / "mc"
    command = [*syntrack_cmd, *STUDY, "--chunk-runs", str(CHUNK_RUNS), "--out", str(out)]

    def a_shard_written(client) -> bool:
        return any(tmp_path.glob(f".mc{STAGING_MARK}*/shards/runs-*.parquet"))

    cluster = loopback_clusters()
    code, err, running_at_kill = cluster.kill_the_scheduler_when(
        a_shard_written, [*command, "--scheduler", cluster.address], cli_env)
    assert running_at_kill
    assert code == 1, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    summary = json.loads((out / "summary.json").read_text())
    kept = summary["runs"]
    assert summary["complete"] is False and 0 < kept < N_RUNS and kept % CHUNK_RUNS == 0
    assert err.startswith(f"error: --scheduler {cluster.address}: {LOST}; kept {kept:,} of "
                          f"{N_RUNS:,} runs in {out} "), err
    assert err.rstrip().endswith("the same command with --resume continues it"), err
    assert summary["error"] in err
    # whole chunks, each row as in the uninterrupted study
    lines = (whole / "runs.csv").read_text().splitlines(keepends=True)
    kept_lines = (out / "runs.csv").read_text().splitlines(keepends=True)
    runs = list(mc.read_rows(out / "runs.csv")["run"])
    assert kept_lines == [lines[0], *(lines[1 + r] for r in runs)]
    assert len(list((out / "shards").glob("runs-*.parquet"))) == kept // CHUNK_RUNS
    cluster.stop()

    fresh = loopback_clusters()
    done = subprocess.run([*command, "--scheduler", fresh.address, "--resume"], env=cli_env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (out / "runs.csv").read_bytes() == (whole / "runs.csv").read_bytes()
    assert (out / "summary.json").read_bytes() == (whole / "summary.json").read_bytes()


EIGHT = ["paper-eight", *SHORT, "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
GENERATIONS = 20  # pycma does not stop this search before: it runs them all in this process
SLICES_PER_GENERATION = 3  # 4 candidates x 12 runs, in slices of 16 robots
TUNE = ["tune", *EIGHT, "--gains", "k_x,T_v_s", "--runs-per-candidate", "12", "--candidates",
        "4", "--holdout", "40", "--vary", "robot.mass_kg=uniform:-20%,+20%", "--no-plots",
        "--quiet"]
TUNE_FILES = ["candidates.csv", "history.csv", "manifest.json", "report.json", "report.md",
              "scenario.toml", "tuned.toml"]


def test_a_tune_keeps_its_best_gains_so_far(loopback_clusters, tmp_path, syntrack_cmd,
                                            cli_env):
    """The scheduler is killed once a task of the second generation has run (so the first
    generation's results are here): the search stops there, as on Ctrl-C, and its final
    choice and held-out check run in this process. What the search found is what a tune of
    that many generations finds in this process."""
    out = tmp_path / "tune"
    cluster = loopback_clusters()
    code, err, running_at_kill = cluster.kill_the_scheduler_when(
        lambda client: cluster.tasks_run(client) > SLICES_PER_GENERATION,
        [*syntrack_cmd, *TUNE, "--generations", str(GENERATIONS), "--scheduler",
         cluster.address, "--out", str(out)], cli_env)
    assert running_at_kill
    assert code == 1, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    report = json.loads((out / "report.json").read_text())
    generations = report["generations_run"]
    assert 1 <= generations < GENERATIONS
    assert report["stop_reason"] == "the scheduler was lost"
    assert err == (f"error: --scheduler {cluster.address}: {LOST} after {generations} "
                   f"generation{'' if generations == 1 else 's'}; the best so far is in {out} "
                   "(its final choice and held-out runs ran in this process)\n")
    assert sorted(p.name for p in out.iterdir()) == TUNE_FILES
    here = tmp_path / "here"
    assert main([*TUNE, "--generations", str(generations), "--out", str(here)]) == 0
    for name in ("candidates.csv", "history.csv", "tuned.toml"):
        assert (out / name).read_bytes() == (here / name).read_bytes(), name


def test_a_scheduler_lost_after_the_search_costs_the_tune_nothing(loopback_clusters, tmp_path,
                                                                  syntrack_cmd, cli_env):
    """Killed once both generations' tasks have run, during the final choice or the held-out
    runs: those run in this process instead, the tune completes (exit 0, one note line), and
    every file is what a tune in this process writes."""
    out = tmp_path / "tune"
    cluster = loopback_clusters()
    code, err, running_at_kill = cluster.kill_the_scheduler_when(
        lambda client: cluster.tasks_run(client) > 2 * SLICES_PER_GENERATION,
        [*syntrack_cmd, *TUNE, "--generations", "2", "--scheduler", cluster.address,
         "--out", str(out)], cli_env)
    assert running_at_kill
    assert code == 0, err
    assert err == (f"note: --scheduler {cluster.address}: {LOST} after the search; its final "
                   "choice, held-out runs and checks ran in this process (the same results)\n")
    here = tmp_path / "here"
    assert main([*TUNE, "--generations", "2", "--out", str(here)]) == 0
    for name in ("candidates.csv", "history.csv", "tuned.toml"):
        assert (out / name).read_bytes() == (here / name).read_bytes(), name
    held_out = [json.loads((d / "report.json").read_text())["held_out"] for d in (out, here)]
    assert held_out[0] == held_out[1]


COMPARE = ["compare", *EIGHT, "--controllers", "cascade-synergetic,cascade-pi", "--no-plots",
           "--quiet"]


@pytest.mark.parametrize("how", [["--runs", "65"], ["--tune", "--runs-per-candidate", "12",
                                                     "--generations", "2", "--candidates", "4",
                                                     "--holdout", "40"]],
                         ids=["compare", "compare --tune"])
def test_a_comparison_writes_nothing(how, loopback_clusters, tmp_path, syntrack_cmd, cli_env):
    """As after Ctrl-C: nothing written, no staging folder left; killed as soon as one of
    its tasks is on a worker."""
    out = tmp_path / "cmp"
    cluster = loopback_clusters()
    code, err, running_at_kill = cluster.kill_the_scheduler_when(
        lambda client: any(client.processing().values()),
        [*syntrack_cmd, *COMPARE, *how, "--scheduler", cluster.address, "--out", str(out)],
        cli_env)
    assert running_at_kill
    assert code == 1, err
    assert err == f"error: --scheduler {cluster.address}: {LOST}; nothing was written\n", err
    assert list(tmp_path.iterdir()) == []
