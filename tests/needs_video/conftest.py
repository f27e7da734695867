"""Tests that need the `video` extra (imageio, imageio-ffmpeg): skipped, each with a reason,
when it is not installed.

Modules in this folder take imageio from the `iio` fixture and never import it at module
level, so that they are collected (and reported as skipped) without it.
"""

import importlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REASON = "needs the video extra: pip install 'syntrack[video]'"


def _video_or_none():
    try:
        importlib.import_module("imageio_ffmpeg")
        return importlib.import_module("imageio.v3")
    except ImportError:
        return None


def pytest_collection_modifyitems(config, items):
    """Skip the items of this folder, and only those, when the video extra is missing."""
    if _video_or_none() is not None:
        return
    skip = pytest.mark.skip(reason=REASON)
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)


@pytest.fixture
def iio():
    """imageio.v3 (the tests here are skipped before this runs when it is missing)."""
    module = _video_or_none()
    assert module is not None, REASON
    return module
