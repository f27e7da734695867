"""CSV text of float columns, byte for byte as pandas' `DataFrame.to_csv(index=False)` writes
them (floats in their shortest round-trip form, NaN as an empty field, "\\n" line ends), without
importing pandas: the fields are formatted by the compiled float_text.csv_rows (Ryu's
shortest digits laid out as Python's repr), and pandas' import is saved. Written in blocks of
rows, so that memory stays that of one block, not the file's. Also tables of float, integer,
bool and text columns as csv.writer writes their rows (`table_csv_bytes`, for runs.csv).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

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


class TextColumn(NamedTuple):
    """A column of a few distinct texts: row r reads cells[codes[r]] (codes: (n,) int)."""

    codes: np.ndarray
    cells: tuple[str, ...]


def csv_field(text: str) -> str:
    """text as the csv module writes a field (QUOTE_MINIMAL, "\\n" line ends); a carriage
    return, which no text syntrack writes has, is quoted too (csv.writer's choice there
    depends on the Python version)."""
    if _NEEDS_QUOTES & set(text):
        return '"' + text.replace('"', '""') + '"'
    return text


def table_csv_bytes(columns: list) -> bytes:
    """CSV lines (no header) of a table, byte for byte as csv.writer writes rows of its Python
    values (with "\n" line ends): each column, of one length n, is a float64 array (repr, NaN
    an empty field), an integer array (decimal), a bool array (True/False) or a TextColumn."""
    from syntrack.float_text import FLOAT, INT, MAX_CHARS, MAX_INT_CHARS, TEXT, table_rows

    kinds, slots, floats, ints, widths = [], [], [], [], []
    cells: list[bytes] = []  # every TEXT column's cells, one after the other
    for column in columns:
        if not isinstance(column, TextColumn) and np.asarray(column).dtype == np.bool_:
            column = TextColumn(np.asarray(column), ("False", "True"))
        if isinstance(column, TextColumn):
            kinds.append(TEXT)
            slots.append(len(ints))
            ints.append(np.asarray(column.codes, dtype=np.int64) + len(cells))
            own = [csv_field(c).encode() for c in column.cells]
            cells += own
            widths.append(max(map(len, own), default=0))
            continue
        array = np.asarray(column)
        if array.dtype == np.float64:
            kinds.append(FLOAT)
            slots.append(len(floats))
            floats.append(array)
            widths.append(MAX_CHARS)
        elif array.dtype.kind in "iu" and not (array.size and array.max() >= 2**63):
            kinds.append(INT)
            slots.append(len(ints))
            ints.append(array.astype(np.int64))
            widths.append(MAX_INT_CHARS)
        else:
            raise ValueError(f"a column of {array.dtype} cannot be written as CSV")
    lengths = {len(a) for a in (*floats, *ints)}
    if len(lengths) > 1:
        raise ValueError("columns must be of one length")
    n = lengths.pop() if lengths else 0
    if n == 0:
        return b""
    float_table = np.stack(floats) if floats else np.zeros((0, n))
    int_table = np.stack(ints) if ints else np.zeros((0, n), dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum([len(c) for c in cells], dtype=np.int64)])
    out = np.empty(n * (sum(widths) + len(widths) + 3), dtype=np.uint8)
    used = table_rows(np.array(kinds, dtype=np.int64), np.array(slots, dtype=np.int64),
                      float_table, float_table.view(np.uint64), int_table,
                      np.frombuffer(b"".join(cells), dtype=np.uint8), starts.astype(np.int64),
                      0, n, len(kinds) == 1, out)
    return out[:used].tobytes()


def compile_writers() -> None:
    """Call each compiled writer once, on a one-row table, so that numba compiles it into its
    disk cache (or finds it there): what a second process runs while `syntrack run` compiles
    the simulator (cli/compiling.py). Every table gives the writers these argument types."""
    for _ in float_columns_csv_bytes({"a": np.zeros(1), "b": np.full(1, np.nan)}):
        pass
    table_csv_bytes([np.zeros(1), np.zeros(1, dtype=np.int64),
                     TextColumn(np.zeros(1, dtype=np.int64), ("a",))])
