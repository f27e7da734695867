"""CSV text of float columns, byte for byte as pandas' `DataFrame.to_csv(index=False)` writes
them (floats in their shortest round-trip form, NaN as an empty field, "\\n" line ends), without
importing pandas: about 3x faster for a 100 s run's time series, and pandas' import is saved.
Written in blocks of rows, so that memory stays that of one block's strings, not the file's.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

ROWS_PER_BLOCK = 2048  # ~70 000 strings of a 33-column time series at a time: a few MB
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


def float_columns_csv_blocks(columns: dict[str, np.ndarray],
                             rows_per_block: int = ROWS_PER_BLOCK) -> Iterator[str]:
    """The CSV text in pieces: the header line, then blocks of rows_per_block lines.
    columns: name -> float64 array, shape (n,), every column of the same length n; names are
    written as they are (none may need quoting)."""
    names, arrays = _checked(columns)
    yield ",".join(names) + "\n"
    empty = '""' if len(arrays) == 1 else ""  # a line of one empty field is quoted
    n = arrays[0].shape[0] if arrays else 0
    for start in range(0, n, rows_per_block):
        cells = []
        for array in arrays:
            block = array[start:start + rows_per_block]
            text = list(map(repr, block.tolist()))  # Python's repr: shortest round-trip form
            for k in np.flatnonzero(np.isnan(block)).tolist():
                text[k] = empty
            cells.append(text)
        yield "\n".join(map(",".join, zip(*cells, strict=True))) + "\n"


def float_columns_csv(columns: dict[str, np.ndarray]) -> str:
    """The whole CSV text (see float_columns_csv_blocks)."""
    return "".join(float_columns_csv_blocks(columns))


def write_float_columns_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write the CSV text to path, block by block."""
    with open(path, "w", encoding="utf-8", newline="") as f:
        for block in float_columns_csv_blocks(columns):
            f.write(block)
