"""CSV text of float columns, byte for byte as pandas' `DataFrame.to_csv(index=False)` writes
them (floats in their shortest round-trip form, NaN as an empty field, "\\n" line ends), without
importing pandas: the fields are formatted by the compiled float_text.csv_rows (Ryu's
shortest digits laid out as Python's repr), and pandas' import is saved. Written in blocks of
rows, so that memory stays that of one block, not the file's.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

ROWS_PER_BLOCK = 2048  # a 33-column time series: ~1.7 MB of text at most a block
_NEEDS_QUOTES = frozenset(',"\n\r')


def _checked(columns: dict[str, np.ndarray]) -> tuple[list[str], list[np.ndarray]]:
    names = list(columns)
    for name in names:
        if _NEEDS_QUOTES & set(name):
            raise ValueError(f"column name {name!r} would need quoting in CSV")
    arrays = [np.asarray(columns[name]) for name in names]
    if any(a.dtype != np.float64 for a in arrays):  # pandas writes integers without ".0"
        raise ValueError("columns must be float64")
    if len({a.shape for a in arrays}) > 1 or any(a.ndim != 1 for a in arrays):
        raise ValueError("columns must be 1-D and of one length")
    return names, arrays


def float_columns_csv_bytes(columns: dict[str, np.ndarray],
                            rows_per_block: int = ROWS_PER_BLOCK) -> Iterator[bytes]:
    """The CSV text (ASCII) in pieces: the header line, then blocks of rows_per_block lines.
    columns: name -> float64 array, shape (n,), every column of the same length n; names are
    written as they are (none may need quoting)."""
    from syntrack.float_text import MAX_CHARS, csv_rows

    names, arrays = _checked(columns)
    yield (",".join(names) + "\n").encode()
    n = arrays[0].shape[0] if arrays else 0
    if not arrays or n == 0:
        return
    empty_quoted = len(arrays) == 1  # a line of one empty field is quoted
    out = np.empty(min(n, rows_per_block) * (len(arrays) * (MAX_CHARS + 1) + 2), dtype=np.uint8)
    for start in range(0, n, rows_per_block):
        stop = min(n, start + rows_per_block)
        block = np.stack([a[start:stop] for a in arrays])
        used = csv_rows(block, block.view(np.uint64), 0, stop - start, empty_quoted, out)
        yield out[:used].tobytes()


def float_columns_csv_blocks(columns: dict[str, np.ndarray],
                             rows_per_block: int = ROWS_PER_BLOCK) -> Iterator[str]:
    """float_columns_csv_bytes as str pieces."""
    for piece in float_columns_csv_bytes(columns, rows_per_block):
        yield piece.decode("ascii")


def float_columns_csv(columns: dict[str, np.ndarray]) -> str:
    """The whole CSV text (see float_columns_csv_blocks)."""
    return "".join(float_columns_csv_blocks(columns))


def write_float_columns_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write the CSV text to path, block by block."""
    with open(path, "wb") as f:
        for block in float_columns_csv_bytes(columns):
            f.write(block)
