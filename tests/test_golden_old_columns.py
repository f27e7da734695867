"""tests/golden_old_columns.py's projection: a timeseries.csv with its added columns cut off is
the file it was before them, byte for byte."""

from __future__ import annotations

import pytest

from golden_old_columns import ADDED, without_added_columns
from syntrack.results import SIGNALS


def test_the_added_columns_are_the_last_signals():
    assert SIGNALS[-len(ADDED):] == ADDED


def test_cutting_the_added_columns_gives_the_old_bytes():
    old = b"t_s,x_m\n0.0,1.5\n0.005,-2e-05\n"
    new = b"t_s,x_m,a,b\n0.0,1.5,0.0,3.25\n0.005,-2e-05,1e-09,-7.0\n"
    assert without_added_columns(new, ("a", "b")) == old
    with pytest.raises(ValueError, match="does not end with b, a"):
        without_added_columns(new, ("b", "a"))
