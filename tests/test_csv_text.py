"""timeseries.csv without pandas: the same bytes as pandas' to_csv, for any float."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from syntrack import scenario as sc
from syntrack.csv_text import float_columns_csv, float_columns_csv_blocks

FLOATS = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64)


def _pandas_csv(columns: dict) -> str:
    return pd.DataFrame(columns).to_csv(index=False)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 6).flatmap(lambda n: st.lists(
    hnp.arrays(np.float64, n, elements=FLOATS), min_size=1, max_size=4)))
def test_any_floats_give_pandas_bytes(arrays):
    columns = {f"c{i}_m": a for i, a in enumerate(arrays)}
    assert float_columns_csv(columns) == _pandas_csv(columns)


def test_edge_values_give_pandas_bytes():
    values = np.array([0.0, -0.0, 1e16, 1e15, 9999999999999998.0, 1e-4, 1e-5, 5e-324,
                       1.7976931348623157e308, np.nan, np.inf, -np.inf, 0.1 + 0.2, -2.5e-7])
    columns = {"a": values, "b": values[::-1].copy()}
    assert float_columns_csv(columns) == _pandas_csv(columns)


def test_a_run_gives_pandas_bytes(tmp_path):
    scenario, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1"])
    result = sc.Setup.of(scenario, label).simulate()
    result.write_csv(tmp_path / "timeseries.csv")
    assert (tmp_path / "timeseries.csv").read_bytes() == (
        result.to_pandas().to_csv(index=False).encode())


@pytest.mark.parametrize("rows_per_block", [1, 3, 7, 100])
def test_blocks_join_to_the_same_text_whatever_their_size(rows_per_block):
    values = np.linspace(-1.0, 1.0, 17)
    values[[2, 9]] = np.nan
    columns = {"a": values, "b": values * 1e-7}
    text = "".join(float_columns_csv_blocks(columns, rows_per_block))
    assert text == _pandas_csv(columns)


def test_refuses_what_it_cannot_write_as_pandas_would():
    with pytest.raises(ValueError, match="quoting"):
        float_columns_csv({"a,b": np.zeros(2)})
    with pytest.raises(ValueError, match="float64"):
        float_columns_csv({"a": np.zeros(2, dtype=np.int64)})
    with pytest.raises(ValueError, match="one length"):
        float_columns_csv({"a": np.zeros(2), "b": np.zeros(3)})
