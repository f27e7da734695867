"""Tests that need the `mujoco` package: skipped, each with a reason, when it is not installed.

Modules in this folder take MuJoCo from the `mujoco` fixture and never import it at module
level, so that they are collected (and reported as skipped) without it.
"""

import importlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REASON = "needs the mujoco extra: pip install 'syntrack[mujoco]'"

def _mujoco_or_none():
    try:
        module = importlib.import_module("mujoco")
    except ImportError:
        return None
    return module


def pytest_collection_modifyitems(config, items):
    """Skip the items of this folder, and only those, when MuJoCo is missing."""
    if _mujoco_or_none() is not None:
        return
    skip = pytest.mark.skip(reason=REASON)
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)


@pytest.fixture
def mujoco():
    """The mujoco module (the tests here are skipped before this runs when it is missing)."""
    module = _mujoco_or_none()
    assert module is not None, REASON
    return module
