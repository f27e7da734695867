"""A task that kills every worker that runs it: Dask gives it up after its allowed failures,
and the command ends in one line naming the chunk's runs and the study's seed, exit 1 (not a
user's mistake), no traceback; chunks completed before it are kept, as after a refused run.
A comparison's slice given up: the line names the controller and its runs, nothing is kept."""

import json
import os
import time
from pathlib import Path

from syntrack import montecarlo as mc
from syntrack.campaign import batches, study
from syntrack.cli import main

REAL_RUN_CHUNK = study.run_chunk
REAL_RUN_SLICE = batches.run_slice
DEADLY_START = 64


WAIT_FOR = "SYNTRACK_TEST_KILL_AFTER_SHARD_IN"  # the folder whose chunk-0 shard the kill awaits


def deadly_run_chunk(spec, chunk):
    """run_chunk, but the chunk starting at DEADLY_START kills its worker's process, once the
    study has written chunk 0's shard (its result is then in: the worker's death counts against
    the deadly chunk alone, whatever the worker's threads ran side by side)."""
    if chunk.start == DEADLY_START:
        folder = Path(os.environ[WAIT_FOR])
        deadline = time.monotonic() + 60.0
        while not any(folder.glob(".mc*/shards/runs-0000000000-*.parquet")) and \
                time.monotonic() < deadline:
            time.sleep(0.05)
        os._exit(3)
    return REAL_RUN_CHUNK(spec, chunk)


def test_a_chunk_that_kills_its_workers_fails_in_one_line_exit_1(tmp_path, capsys,
                                                                  monkeypatch):
    import dask  # here, not at the top: without the extra the module is collected and skipped

    monkeypatch.setattr(study, "run_chunk", deadly_run_chunk)
    monkeypatch.setenv(WAIT_FOR, str(tmp_path))  # the worker processes inherit it
    out = tmp_path / "mc"
    # one task at a time on the worker: the chunk before the deadly one is not on the worker
    # when it dies (Dask counts a death against every task the worker held)
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        code = main(["montecarlo", "paper-eight", "--runs", "128", "--chunk-runs", "64",
                     "--seed", "5", "--set", "duration_s=2", "--set",
                     "metrics.steady_from_s=1", "--workers", "1", "--no-plots", "--quiet",
                     "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1, err
    line = err.splitlines()[-1]
    assert line.startswith("error: runs 64..127 of the study with seed 5: a worker died 2 "
                           "times running it, so Dask gave the task up"), err
    assert "Traceback" not in err and "KilledWorker" not in err
    summary = json.loads((out / "summary.json").read_text())  # chunk 0 ran first: kept
    assert summary["complete"] is False and summary["error"] in line
    assert list(mc.read_rows(out / "runs.csv")["run"]) == list(range(64))


def deadly_run_slice(specs, part):
    """run_slice, but the second controller's slice from its robot 16 kills its worker."""
    if part.batch == 1 and part.start == 16:
        os._exit(3)
    return REAL_RUN_SLICE(specs, part)


def test_a_comparison_slice_that_kills_its_workers_fails_in_one_line_exit_1(
        tmp_path, capsys, monkeypatch):
    """compare's slices are of each controller's runs after its first (recorded here): robots
    16.. of the batch of cascade-pi are its runs 17.. of the comparison."""
    import dask

    monkeypatch.setattr(batches, "run_slice", deadly_run_slice)
    out = tmp_path / "cmp"
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        code = main(["compare", "paper-eight", "--controllers", "cascade-synergetic,cascade-pi",
                     "--runs", "41", "--seed", "5", "--set", "duration_s=2", "--set",
                     "metrics.steady_from_s=1", "--workers", "1", "--no-plots", "--quiet",
                     "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("error: the comparison of paper-eight with seed 5: cascade-pi, runs "
                          "17..32: a worker died 2 times running it, so Dask gave the task up"), err
    assert not out.exists()  # a comparison keeps nothing
