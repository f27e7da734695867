"""Tests that need the `mujoco` package: skipped, each with a reason, when it is not installed.

Modules in this folder take MuJoCo from the `mujoco` fixture and never import it at module
level, so that they are collected (and reported as skipped) without it. There is no
__init__.py here on purpose: it would make this folder a package named `mujoco` on pytest's
sys.path, in front of the real one.
"""

import importlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REASON = "needs the mujoco extra: pip install 'syntrack[mujoco]'"

# pytest imports every conftest.py outside a package as the module `conftest`, the last one
# loaded replacing the one before in sys.modules: once this one is loaded, a test module's
# `from conftest import ROOT` (tests/test_cli.py) finds it here: the paths of tests/conftest.py.
ROOT = HERE.parents[1]
DATA = ROOT / "tests" / "data"
EXAMPLES = ROOT / "examples"


def _mujoco_or_none():
    try:
        module = importlib.import_module("mujoco")
    except ImportError:
        return None
    # Without the package, `import mujoco` can find this very folder (tests/ is on sys.path)
    # as a namespace package: that is not MuJoCo either.
    return module if hasattr(module, "MjModel") else None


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
