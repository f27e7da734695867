"""A frame of `syntrack animate` (drawn without ffmpeg): the plane's axes labelled and filling
their part of the frame, a small robot magnified, a torque bar beyond the scale marked."""

import numpy as np
import pytest

from syntrack.animation.robot_artist import BODY_LENGTH
from syntrack.animation.scene import MIN_BODY_FRACTION, Scene
from syntrack.animation.sources import load_source


@pytest.fixture(scope="module")
def scene():
    source = load_source("paper-eight", ["duration_s=16", "metrics.steady_from_s=1"])
    return Scene(source, (640, 360), trail_s=0.5)


def test_plane_axes_are_labelled_in_metres(scene):
    ax = scene.planes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "y [m]")


def test_no_empty_band_above_the_plane(scene):
    scene.render(1.0)
    x0, y0, x1, y1 = scene.planes[0].get_position().extents  # after the aspect was applied
    assert y1 >= 0.9 and y0 <= 0.1  # the plane spans the frame's height under the title
    # and the equal aspect is kept: one metre is as many pixels across as up
    ax = scene.planes[0]
    (px0, py0), (px1, py1) = ax.transData.transform([(0.0, 0.0), (1.0, 1.0)])
    assert px1 - px0 == pytest.approx(py1 - py0, rel=1e-6)


def test_small_robot_is_drawn_magnified_and_says_so(scene):
    assert scene.magnified > 1
    ax = scene.planes[0]
    span = max(np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()))
    drawn = BODY_LENGTH * scene.source.half_track_m * scene.magnified
    assert drawn >= MIN_BODY_FRACTION * 0.9 * span
    assert any(f"x{scene.magnified:g}" in t.get_text() for t in ax.texts)


def test_torque_bar_beyond_the_scale_is_marked(scene):
    track = scene.robots[0].track
    torque = np.maximum(np.abs(track.tau_right_Nm), np.abs(track.tau_left_Nm))
    beyond = np.flatnonzero(torque > scene.bar_scale_Nm)
    within = np.flatnonzero(torque < 0.5 * scene.bar_scale_Nm)
    assert beyond.size and within.size  # paper-eight's start asks for 160 N m
    scene.render(float(track.t_s[beyond[0]]))
    assert any(m.get_visible() for m in scene.clip_marks)
    scene.render(float(track.t_s[within[-1]]))
    assert not any(m.get_visible() for m in scene.clip_marks)
