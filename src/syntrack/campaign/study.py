"""A Monte Carlo study run chunk by chunk on an executor, each chunk kept as a shard.

`run` simulates the chunks that have no complete shard (all of them in a new folder; the
rest after an interruption, with `--resume`), writing each shard as its task completes, in
whatever order. `write_rows` then puts runs.csv together from the complete shards in run
order: the same file as the in-process study's, so its summary.json is the same too.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

from syntrack.campaign import chunks as ch
from syntrack.campaign import shards
from syntrack.errors import UserError


def manifest(spec: ch.StudySpec, chunk_runs: int) -> dict:
    """What a study's shards are of: --resume continues only the same study."""
    from syntrack.montecarlo.rows import columns

    return {"runs": spec.n_runs, "seed": spec.master_seed, "chunk_runs": chunk_runs,
            "varied": [v.text for v in spec.variations],
            "columns": columns(list(spec.variations))}


def resumed_chunk_runs(old: Path, spec: ch.StudySpec, chunk_runs: int | None) -> int:
    """The chunk size of the interrupted study in `old` (an output folder) after checking
    that it is this study; a one-line UserError naming what differs otherwise."""
    found = shards.read_manifest(old / shards.SHARDS)
    if found is None:
        raise UserError(f"--resume {old}: no {shards.SHARDS}/{shards.MANIFEST} there: only a "
                        "study run with --workers or --scheduler can be resumed")
    expected = manifest(spec, found.get("chunk_runs", 0))
    for key in ("runs", "seed", "varied", "columns"):
        if found.get(key) != expected[key]:
            raise UserError(f"--resume {old}: its study has {key} {found.get(key)!r}, this "
                            f"command {expected[key]!r}; give the same options")
    if chunk_runs is not None and chunk_runs != found["chunk_runs"]:
        raise UserError(f"--chunk-runs {chunk_runs}: the study in {old} was chunked by "
                        f"{found['chunk_runs']}; leave --chunk-runs out to resume it")
    return int(found["chunk_runs"])


def complete_chunks(old: Path, chunk_list: list[ch.Chunk], variations) -> set[ch.Chunk]:
    """The chunks of `chunk_list` with a complete shard in `old`'s study (an output folder)."""
    return shards.complete(old / shards.SHARDS, chunk_list, variations)


def copy_shards(old: Path, new: Path, done: set[ch.Chunk]) -> None:
    """Hard-link (or copy) the shards of the chunks `done` (complete_chunks) of `old`'s study
    into the folder `new`."""
    src, dst = old / shards.SHARDS, new / shards.SHARDS
    dst.mkdir(exist_ok=True)
    for chunk in done:
        a, b = shards.shard_path(src, chunk), shards.shard_path(dst, chunk)
        try:
            os.link(a, b)
        except OSError:
            shutil.copyfile(a, b)


def run_chunk(spec: ch.StudySpec, chunk: ch.Chunk) -> bytes:
    """The task: simulate the chunk's runs together in the compiled batch loop and return
    its rows as a Parquet shard (bytes, see `shards.encode`). A user error (a sampled value
    refused) is raised again naming the chunk's runs and the study's seed."""
    from syntrack.montecarlo.study import chunk_values

    try:
        rows = chunk_values(ch.setup_of(spec.scenario, spec.label), list(spec.variations),
                            spec.master_seed, chunk.start, chunk.stop)
    except UserError as exc:
        raise UserError(ch.chunk_failed(spec, chunk, exc)) from None
    return shards.encode(rows, list(spec.variations))


def run(spec: ch.StudySpec, folder: Path, executor, n_steps: int, *,
        chunk_runs: int | None = None, progress: Callable[[int], None] | None = None) -> int:
    """Simulate the chunks of the study without a complete shard in folder/shards, on the
    executor (entered here), writing each shard as it completes; `progress(n)` after each
    chunk simulated (not for those already there).
    Returns the chunk size. A task's exception is raised, the shards written until then
    kept."""
    target = Path(folder) / shards.SHARDS
    target.mkdir(exist_ok=True)
    variations = list(spec.variations)
    with executor:
        if chunk_runs is None:
            chunk_runs = ch.default_chunk_runs(spec.n_runs, n_steps, executor.workers)
        shards.write_manifest(target, manifest(spec, chunk_runs))
        chunk_list = ch.plan(spec.n_runs, chunk_runs)
        done = shards.complete(target, chunk_list, variations)  # resumed: not progress
        todo = [c for c in chunk_list if c not in done]
        for chunk, data in executor.run(run_chunk, todo, spec,
                                        describe=lambda c: ch.chunk_failed(spec, c)):
            shards.write(target, chunk, data)
            if progress is not None:
                progress(chunk.runs)
    return chunk_runs


def write_rows(folder: Path, spec: ch.StudySpec, rows_path: Path) -> int:
    """runs.csv from the study's complete shards in folder/shards (all of them after `run`,
    those done after an interruption); the number of rows."""
    target = Path(folder) / shards.SHARDS
    found = shards.read_manifest(target)
    if found is None:  # stopped before the first shard's folder was described
        chunk_list = []
    else:
        chunk_list = ch.plan(spec.n_runs, int(found["chunk_runs"]))
    variations = list(spec.variations)
    done = shards.complete(target, chunk_list, variations)
    return shards.write_csv(target, list(done), variations, rows_path)
