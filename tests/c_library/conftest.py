"""Tests of the C library (c/) and of the simulator with it in the loop: they need `make` and a
C compiler (`cc`); without them they are skipped, each with this reason (`make test` runs
`make -C c test` first, which needs them too)."""

import shutil
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
C_DIR = HERE.parents[1] / "c"
MISSING = [tool for tool in ("make", "cc") if shutil.which(tool) is None]
REASON = f"needs {' and '.join(MISSING)} to build the C library (c/)"


def pytest_collection_modifyitems(config, items):
    if not MISSING:
        return
    skip = pytest.mark.skip(reason=REASON)
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)
