"""CSV text of float columns, byte for byte as pandas' `DataFrame.to_csv(index=False)` writes
them (floats in their shortest round-trip form, NaN as an empty field, "\\n" line ends), without
importing pandas: about 3x faster for a 100 s run's time series, and pandas' import is saved.
"""

from __future__ import annotations

import numpy as np

_NEEDS_QUOTES = frozenset(',"\n\r')


def float_columns_csv(columns: dict[str, np.ndarray]) -> str:
    """The header line, then one line per row. columns: name -> float array, shape (n,), every
    column of the same length n; names are written as they are (none may need quoting)."""
    names = list(columns)
    for name in names:
        if _NEEDS_QUOTES & set(name):
            raise ValueError(f"column name {name!r} would need quoting in CSV")
    arrays = [np.asarray(columns[name]) for name in names]
    if any(a.dtype != np.float64 for a in arrays):  # pandas writes integers without ".0"
        raise ValueError("columns must be float64")
    if len({a.shape for a in arrays}) > 1 or any(a.ndim != 1 for a in arrays):
        raise ValueError("columns must be 1-D and of one length")
    empty = '""' if len(arrays) == 1 else ""  # a line of one empty field is quoted
    cells = []
    for array in arrays:
        text = list(map(repr, array.tolist()))  # Python's repr: the shortest round-trip form
        for k in np.flatnonzero(np.isnan(array)).tolist():
            text[k] = empty
        cells.append(text)
    return "\n".join([",".join(names), *map(",".join, zip(*cells, strict=True))]) + "\n"
