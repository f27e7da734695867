"""--resume: an interrupted sharded study, continued, equals the uninterrupted one bit for
bit, running only the chunks without a complete shard; a partial or torn shard never counts."""

import json

import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.campaign import chunks, executor, shards, study
from syntrack.cli import main
from test_default_out import _folders, _tiny

SHORT = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
STUDY = ["montecarlo", "paper-eight", "--runs", "1800", "--seed", "5",
         "--vary", "robot.mass_kg=uniform:-20%,+20%", *SHORT, "--no-plots", "--quiet"]
CHUNK_RUNS = 256  # 8 chunks, the last one of 8 runs


class InterruptedAfter(executor.InProcess):
    """In this process, then a Ctrl-C once `n` chunks are done."""

    def __init__(self, n: int):
        self.n = n

    def run(self, task, items, *args, describe=str):
        for k, done in enumerate(super().run(task, items, *args, describe=describe)):
            if k == self.n:
                raise KeyboardInterrupt
            yield done


def test_resume_runs_only_the_missing_chunks_and_equals_an_uninterrupted_study(
        tmp_path, monkeypatch, capsys):
    whole = tmp_path / "whole"
    assert main([*STUDY, "--out", str(whole)]) == 0  # in this process, no shards
    out = tmp_path / "mc"
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(3))
    assert main([*STUDY, "--workers", "2", "--chunk-runs", str(CHUNK_RUNS),
                 "--out", str(out)]) == 130
    assert "interrupted by SIGINT: kept 768 of 1,800 runs" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["runs"] == 3 * CHUNK_RUNS
    monkeypatch.undo()

    plan = chunks.plan(1800, CHUNK_RUNS)
    folder = out / shards.SHARDS
    scenario, _ = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1", "seed=5"])
    variations = [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", scenario)]
    assert shards.complete(folder, plan, variations) == set(plan[:3])
    # a torn shard under a final name, and one still being written: neither counts
    whole_shard = shards.shard_path(folder, plan[0]).read_bytes()
    shards.shard_path(folder, plan[3]).write_bytes(whole_shard[:len(whole_shard) // 2])
    partial = shards.shard_path(folder, plan[4])
    partial.with_name(partial.name + shards.PARTIAL).write_bytes(whole_shard)
    # a shard of other runs under a chunk's name does not count either
    shards.shard_path(folder, plan[5]).write_bytes(whole_shard)
    from syntrack.outputs import adopt

    for path in (*(shards.shard_path(folder, plan[k]) for k in (3, 5)),
                 partial.with_name(partial.name + shards.PARTIAL)):
        assert adopt(path) == out  # syntrack's files (a file of the user's blocks --resume)
    assert shards.complete(folder, plan, variations) == set(plan[:3])

    ran = []
    real = study.run_chunk
    monkeypatch.setattr(study, "run_chunk", lambda spec, c: ran.append(c) or real(spec, c))
    assert main([*STUDY, "--resume", "--out", str(out)]) == 0
    assert ran == plan[3:]
    assert (out / "runs.csv").read_bytes() == (whole / "runs.csv").read_bytes()
    assert (out / "summary.json").read_bytes() == (whole / "summary.json").read_bytes()
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        [shards.shard_path(folder, c).name for c in plan] + [shards.MANIFEST])


def test_resume_continues_a_study_written_before_manifests(tmp_path, monkeypatch, capsys):
    """An interrupted study of an older syntrack (no manifest.json) is resumed, not refused
    with a line that says to remove it, chunks and all."""
    whole = tmp_path / "whole"
    assert main([*STUDY, "--out", str(whole)]) == 0
    out = tmp_path / "mc"
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(3))
    assert main([*STUDY, "--workers", "2", "--chunk-runs", str(CHUNK_RUNS),
                 "--out", str(out)]) == 130
    monkeypatch.undo()
    (out / "manifest.json").unlink()
    capsys.readouterr()
    assert main([*STUDY, "--resume", "--out", str(out)]) == 0, capsys.readouterr().err
    assert (out / "runs.csv").read_bytes() == (whole / "runs.csv").read_bytes()
    assert (out / "manifest.json").is_file()


@pytest.mark.parametrize("change, names", [
    (["--runs", "1801"], "runs 1800"),
    (["--set", "robot.mass_kg=30"], "scenario.toml"),
])
def test_resume_refuses_another_study(tmp_path, monkeypatch, capsys, change, names):
    out = tmp_path / "mc"
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(1))
    assert main([*STUDY, "--workers", "2", "--chunk-runs", str(CHUNK_RUNS),
                 "--out", str(out)]) == 130
    capsys.readouterr()
    before = sorted(p.name for p in (out / shards.SHARDS).iterdir())
    assert main([*STUDY, *change, "--resume", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and names in err, err
    assert sorted(p.name for p in (out / shards.SHARDS).iterdir()) == before


def test_resume_refuses_a_study_folder_with_a_file_of_the_users(tmp_path, monkeypatch,
                                                                capsys):
    """--resume replaces the study's folder as a whole, as --force does: it used to delete a
    file the user had put there."""
    out = tmp_path / "mc"
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(1))
    assert main([*STUDY, "--workers", "2", "--chunk-runs", str(CHUNK_RUNS),
                 "--out", str(out)]) == 130
    capsys.readouterr()
    monkeypatch.undo()  # the resumed study would run to its end here
    (out / "notes.txt").write_text("mine")
    before = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
    assert main([*STUDY, "--resume", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"error: --resume {out}: holds notes.txt, which syntrack did not write (not in its "
        "manifest.json); --force only replaces syntrack's own files: move it out or choose "
        "another --out\n")
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == before
    assert (out / "notes.txt").read_text() == "mine"


def test_resume_of_a_folder_without_shards_says_so(tmp_path, capsys):
    out = tmp_path / "mc"
    assert main([*STUDY, "--runs", "8", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main([*STUDY, "--runs", "8", "--resume", "--out", str(out)]) == 2
    assert "only a study run with --workers or --scheduler can be resumed" in (
        capsys.readouterr().err)


def test_a_resumed_study_estimates_the_runs_left(tmp_path, monkeypatch, capsys):
    out = tmp_path / "mc"
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(3))
    assert main([*STUDY, "--workers", "2", "--chunk-runs", str(CHUNK_RUNS),
                 "--out", str(out)]) == 130
    monkeypatch.undo()
    capsys.readouterr()
    loud = [a for a in STUDY if a != "--quiet"]
    assert main([*loud, "--resume", "--out", str(out)]) == 0
    left = 1800 - 3 * CHUNK_RUNS
    err = capsys.readouterr().err.splitlines()
    assert err[:2] == [f"resuming {out}: 768 of 1,800 runs done",
                       f"paper-eight: {left:,} runs x 400 steps = {left * 400:,} robot-steps"]
    assert err[2].startswith("paper-eight: about ") and f" for the {left:,} runs left (a " in err[2]


def test_montecarlo_resume_finds_the_interrupted_studys_default_folder(tmp_path, monkeypatch):
    tiny = _tiny(tmp_path, monkeypatch)  # tests/test_default_out.py's
    study = ["montecarlo", tiny, "--runs", "4", "--seed", "5", "--no-plots", "--quiet"]
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(1))
    assert main([*study, "--workers", "2", "--chunk-runs", "2"]) == 130
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert _folders(tmp_path) == ["tiny-seed-5-montecarlo"]
    assert main([*study, "--resume"]) == 0
    assert _folders(tmp_path) == ["tiny-seed-5-montecarlo"]
    assert (tmp_path / "runs/tiny-seed-5-montecarlo/summary.json").read_text().count(
        '"complete": true') == 1
