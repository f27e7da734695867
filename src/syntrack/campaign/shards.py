"""One Parquet shard per chunk of a study, in the study folder's `shards/`.

A shard holds a chunk's rows with typed columns (run, seed: int64; sampled values and
metrics: float64, null where there is none; unrecovered_slips: int64; diverged: bool;
divergence_cause: string), and in its metadata (CSV_KEY, zlib) the same rows as runs.csv
lines, formatted by the worker as the in-process study writes them (`montecarlo.rows.csv_lines`).
It is written to a temporary name and renamed, so a file with a shard's name is whole;
`complete` also reads it back and checks its runs before counting it. runs.csv is put
together from the shards' lines in run order, so it is the same file byte for byte, and the
client copies text instead of formatting each of a study's values itself (which took longer
than the workers' share of the study's work beyond a few thousand runs).
"""

from __future__ import annotations

import io
import json
import os
import zlib
from pathlib import Path

from syntrack.campaign.chunks import Chunk

SHARDS = "shards"  # the folder of a study's shards, in its output folder
MANIFEST = "study.json"  # in SHARDS: what the shards are of (checked by --resume)
PARTIAL = ".partial"  # suffix of a shard being written
CSV_KEY = b"syntrack.runs_csv_lines.zlib"  # a shard's rows as runs.csv lines, in its metadata


def _schema(variations):
    import pyarrow as pa

    from syntrack.montecarlo.rows import RESULT_COLUMNS

    types = {"unrecovered_slips": pa.int64(), "diverged": pa.bool_(),
             "divergence_cause": pa.string()}
    return pa.schema([("run", pa.int64()), ("seed", pa.int64()),
                      *((v.key, pa.float64()) for v in variations),
                      *((c, types.get(c, pa.float64())) for c in RESULT_COLUMNS)])


_PYTHON_TYPES = {"int64": int, "double": float, "bool": bool, "string": str}


def encode(rows: list[list], variations) -> bytes:
    """A chunk's rows (`montecarlo.study.chunk_values`) as Parquet bytes, with their runs.csv lines.

    Every value must already have its column's type (or be None): a value that a column would
    convert (an int in a float column) would come back written differently, so it is refused.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from syntrack.montecarlo.rows import csv_lines

    schema = _schema(variations)
    arrays = []
    for j, field in enumerate(schema):
        column = [row[j] for row in rows]
        kind = _PYTHON_TYPES[str(field.type)]
        wrong = next((x for x in column if x is not None and (
            type(x) is bool and kind is not bool or not isinstance(x, kind))), None)
        if wrong is not None:
            raise TypeError(f"shard column {field.name}: {wrong!r} is not a {kind.__name__}")
        arrays.append(pa.array(column, type=field.type, from_pandas=False))
    lines = zlib.compress(csv_lines(rows).encode(), 1)
    table = pa.Table.from_arrays(arrays, schema=schema.with_metadata({CSV_KEY: lines}))
    buffer = io.BytesIO()
    pq.write_table(table, buffer, compression="zstd")
    return buffer.getvalue()


def shard_path(folder: Path, chunk: Chunk) -> Path:
    return Path(folder) / f"runs-{chunk.start:010d}-{chunk.stop:010d}.parquet"


def write(folder: Path, chunk: Chunk, data: bytes) -> None:
    """Write a chunk's shard: to a temporary name, flushed to disk, then renamed."""
    path = shard_path(folder, chunk)
    partial = path.with_name(path.name + PARTIAL)
    with open(partial, "wb") as file:
        file.write(data)
        file.flush()
        os.fsync(file.fileno())
    os.replace(partial, path)


def _checked_schema(path: Path, variations):
    """The shard's schema (its footer only), refused unless it is this study's."""
    import pyarrow.parquet as pq

    schema = pq.read_schema(path)
    if schema != _schema(variations) or CSV_KEY not in (schema.metadata or {}):
        raise ValueError("its columns are not this study's")
    return schema


def _csv_lines(path: Path, variations) -> str:
    return zlib.decompress(_checked_schema(path, variations).metadata[CSV_KEY]).decode()


def complete(folder: Path, chunks: list[Chunk], variations) -> set[Chunk]:
    """The chunks whose shard is whole: the final name, readable, this study's columns, and
    exactly the chunk's runs in order. Anything else (a partial file, a torn or foreign
    shard) does not count, and the chunk is run again."""
    done = set()
    for chunk in chunks:
        path = shard_path(folder, chunk)
        if not path.is_file():
            continue
        try:
            import pyarrow.parquet as pq

            _checked_schema(path, variations)
            runs = pq.read_table(path, columns=["run"]).column("run").to_pylist()
        except Exception:  # noqa: BLE001 - any unreadable file is simply not a shard
            continue
        if runs == list(range(chunk.start, chunk.stop)):
            done.add(chunk)
    return done


def write_csv(folder: Path, chunks: list[Chunk], variations, rows_path: Path) -> int:
    """runs.csv from the shards of `chunks` (in run order; those without a shard are left
    out): the header, then each shard's runs.csv lines. Returns the number of rows written."""
    from syntrack.montecarlo.rows import csv_header

    n_rows = 0
    with open(rows_path, "w", newline="") as file:
        file.write(csv_header(variations))
        for chunk in sorted(chunks, key=lambda c: c.start):
            file.write(_csv_lines(shard_path(folder, chunk), variations))
            n_rows += chunk.runs
    return n_rows


def write_manifest(folder: Path, manifest: dict) -> None:
    path = Path(folder) / MANIFEST
    partial = path.with_name(path.name + PARTIAL)
    partial.write_text(json.dumps(manifest, indent=2) + "\n")
    os.replace(partial, path)


def read_manifest(folder: Path) -> dict | None:
    try:
        return json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
