"""The campaign package without Dask: chunk plans and sizes, rows independent of the
chunking, and the choice of executor (its mistakes refused in one line)."""

import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.campaign import chunks, executor
from syntrack.errors import UserError


def test_a_plan_covers_every_run_once_in_order():
    for n, k in ((1, 1), (10, 3), (4096, 1024), (4097, 1024), (5, 100)):
        plan = chunks.plan(n, k)
        assert [r for c in plan for r in range(c.start, c.stop)] == list(range(n))
        assert all(c.runs == k for c in plan[:-1]) and 1 <= plan[-1].runs <= k


def test_task_size_is_about_the_target_work_and_at_least_the_minimum():
    # 100 s runs (20 000 steps): 1 000 runs of 2e7 steps, raised to the minimum
    assert chunks.default_chunk_runs(10**6, 20_000, 64) == chunks.MIN_TASK_RUNS
    # 1 s runs (200 steps): 1e5 runs a task, every worker still gets several
    assert chunks.default_chunk_runs(10**6, 200, 2) == 100_000
    assert chunks.default_chunk_runs(10**6, 200, 16) == 10**6 // (4 * 16)
    # a small study is split no finer than the minimum, and never beyond itself
    assert chunks.default_chunk_runs(3000, 200, 2) == chunks.MIN_TASK_RUNS
    assert chunks.default_chunk_runs(500, 200, 2) == 500


def test_rows_depend_on_the_run_index_not_on_the_chunking():
    scenario, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1"])
    setup = sc.Setup.of(scenario, label)
    v = [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", scenario)]
    whole = mc.csv_lines(mc.chunk_values(setup, v, 3, 0, 60))
    for k in (7, 60, 1):
        parts = chunks.plan(60, k) if k != 1 else chunks.plan(60, 60)[::-1]
        text = {c.start: mc.csv_lines(mc.chunk_values(setup, v, 3, c.start, c.stop))
                for c in parts}
        assert "".join(text[s] for s in sorted(text)) == whole


def test_neither_option_is_the_in_process_executor():
    assert isinstance(executor.executor(None, None), executor.InProcess)


@pytest.mark.parametrize("workers, scheduler, message", [
    (2, "tcp://127.0.0.1:8786", "--workers and --scheduler: give one of them"),
    (None, "127.0.0.1:8786", "--scheduler 127.0.0.1:8786: expected tcp://HOST:PORT"),
    (None, "tcp://host", "expected tcp://HOST:PORT"),
])
def test_executor_mistakes_are_one_line(workers, scheduler, message):
    with pytest.raises(UserError, match=message):
        executor.executor(workers, scheduler)


def test_chunk_runs_without_a_sharded_study_is_refused(tmp_path, capsys):
    from syntrack.cli import main

    assert main(["montecarlo", "paper-eight", "--runs", "4", "--chunk-runs", "2",
                 "--out", str(tmp_path / "mc")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--chunk-runs: only with --workers" in err
    assert not (tmp_path / "mc").exists()
