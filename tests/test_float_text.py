"""float_text: Ryu's shortest digits laid out as Python's repr, byte for byte."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from syntrack.float_text import MAX_CHARS, csv_rows, shortest_digits


def _texts(values) -> list[str]:
    """repr of each value through csv_rows (one column, so one field per line)."""
    column = np.ascontiguousarray(np.asarray(values, dtype=np.float64)[None, :])
    out = np.empty(column.shape[1] * (MAX_CHARS + 1) + 2, dtype=np.uint8)
    used = csv_rows(column, column.view(np.uint64), 0, column.shape[1], False, out)
    return out[:used].tobytes().decode("ascii").split("\n")[:-1]


EDGES = [0.0, -0.0, 1.0, -1.0, 0.1, 0.1 + 0.2, 2 / 3, 0.5, 9.5, 100.0, 1e15, 1e16, 1e22, 1e23,
         9999999999999998.0, 1234567890123456.0, 12345678901234567.0, 1e-4, 1e-5, 0.00012345,
         5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308,
         1e100, 1e-100, 1e-300, np.inf, -np.inf, 2.0**-1074 * 3, 2.0**63, 2.0**64, 2.0**-60]


def test_edge_values_read_as_repr():
    assert _texts(EDGES) == [repr(float(v)) for v in EDGES]


def test_random_bit_patterns_read_as_repr():
    bits = np.random.default_rng(7).integers(0, 2**64, size=200_000, dtype=np.uint64)
    values = bits.view(np.float64)
    values = values[np.isfinite(values)]
    assert _texts(values) == list(map(repr, values.tolist()))


def test_decimal_grids_read_as_repr():
    # short decimals are where the shortest digits and the round-to-even ties matter
    values = np.concatenate([np.arange(-2000, 2000) * 0.001, np.arange(-2000, 2000) * 0.1,
                             np.round(np.random.default_rng(3).uniform(-1e6, 1e6, 20_000), 2),
                             2.0 ** np.arange(-1074, 1024)])
    assert _texts(values) == list(map(repr, values.tolist()))


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True, width=64))
def test_digits_read_back_to_the_same_double(value):
    if value == 0.0:
        return
    digits, exponent, negative = shortest_digits(np.array([value]).view(np.uint64)[0])
    assert float(f"{'-' if negative else ''}{int(digits)}e{int(exponent)}") == value
    assert len(str(int(digits))) == len(repr(abs(value)).split("e")[0].replace(".", "")
                                        .lstrip("0").rstrip("0") or "0")


def test_nan_is_an_empty_field_quoted_only_alone():
    for n_columns, line in ((1, '""'), (2, ",")):
        columns = np.full((n_columns, 1), np.nan)
        out = np.empty(64, dtype=np.uint8)
        used = csv_rows(columns, columns.view(np.uint64), 0, 1, n_columns == 1, out)
        assert out[:used].tobytes().decode() == line + "\n"
