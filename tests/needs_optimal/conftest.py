"""Tests that need the `casadi` package (the optimal extra): skipped, each with a reason, when
it is not installed.

Modules in this folder take CasADi from the `casadi` fixture and never import it at module
level, so that they are collected (and reported as skipped) without it.
"""

import importlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REASON = "needs the optimal extra: pip install 'syntrack[optimal]'"

def _casadi_or_none():
    try:
        module = importlib.import_module("casadi")
    except ImportError:
        return None
    return module


def pytest_collection_modifyitems(config, items):
    """Skip the items of this folder, and only those, when CasADi is missing."""
    if _casadi_or_none() is not None:
        return
    skip = pytest.mark.skip(reason=REASON)
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)


@pytest.fixture
def casadi():
    """The casadi module (the tests here are skipped before this runs when it is missing)."""
    module = _casadi_or_none()
    assert module is not None, REASON
    return module
