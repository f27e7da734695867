"""`syntrack animate` end to end: decoded frame counts and sizes, the robot where the run
says, determinism, bad input, frames streamed one at a time."""

import hashlib
import inspect
import os
import weakref

import numpy as np
import pytest

from syntrack.animation.frames import frame_times
from syntrack.animation.scene import TRACK_COLORS, Scene
from syntrack.animation.sources import load_folder, load_source
from syntrack.animation.writer import write_video
from syntrack.cli import main

SHORT = ["--set", "duration_s=8", "--set", "metrics.steady_from_s=2"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim") / "run"
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--out", str(out)]) == 0
    return out


def animate(*argv) -> int:
    return main(["animate", *map(str, argv), "--quiet"])


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_frame_count_and_size_as_asked(iio, run_dir, tmp_path, fmt):
    out = tmp_path / f"a.{fmt}"
    # 8 s at 2x and 10 fps: 40 frames; --from 2 --to 6: 20
    assert animate(run_dir, "--speed", 2, "--fps", 10, "--size", "320x180", "--out", out) == 0
    frames = iio.imread(out, index=None)
    assert frames.shape[1:] == (180, 320, 3)
    assert abs(frames.shape[0] - 8 / 2 * 10) <= 1
    assert animate(run_dir, "--speed", 2, "--fps", 10, "--from", 2, "--to", 6, "--size",
                   "240x160", "--out", out, "--force") == 0
    frames = iio.imread(out, index=None)
    assert frames.shape[1:] == (160, 240, 3)
    assert abs(frames.shape[0] - 4 / 2 * 10) <= 1


def test_same_input_same_frames(iio, run_dir, tmp_path):
    for fmt in ("mp4", "gif"):
        paths = [tmp_path / f"{k}.{fmt}" for k in range(2)]
        for p in paths:
            assert animate(run_dir, "--speed", 4, "--fps", 10, "--size", "320x180",
                           "--out", p) == 0
        if fmt == "gif":
            assert paths[0].read_bytes() == paths[1].read_bytes()
        hashes = [[hashlib.sha256(f.tobytes()).hexdigest() for f in iio.imread(p, index=None)]
                  for p in paths]
        assert hashes[0] == hashes[1] and len(set(hashes[0])) > 1  # and the robot moves


def _blob_centre(frame: np.ndarray, color: str, box) -> tuple[float, float]:
    """(column, row) of the pixel centres of exactly `color` inside box (x0, x1, y0, y1)."""
    rgb = np.array([int(color[i:i + 2], 16) for i in (1, 3, 5)], np.uint8)
    x0, x1, y0, y1 = box
    mask = np.zeros(frame.shape[:2], bool)
    mask[y0:y1, x0:x1] = (frame[y0:y1, x0:x1, :3] == rgb).all(axis=2)
    rows, cols = np.nonzero(mask)
    assert rows.size > 50, "the robot's body is not in the frame"
    return cols.mean() + 0.5, rows.mean() + 0.5


def test_robot_drawn_where_the_run_says():
    source = load_source("paper-eight", ["trajectory.amplitude_m=1.5", "duration_s=6",
                                         "metrics.steady_from_s=1"])
    track = source.tracks[0]
    scene = Scene(source, (640, 360), trail_s=0.05)
    ax = scene.planes[0]
    x0, y0, x1, y1 = ax.bbox.extents
    box = (int(x0), int(x1), int(360 - y1), int(360 - y0))
    # times when the reference point lies off the body: the start, the slip at 4 s
    far = np.flatnonzero(track.position_error_m > 0.3)
    assert far.size > 100
    for i in far[[0, far.size // 2, -1]]:
        t = float(track.t_s[i])
        col, row = _blob_centre(scene.render(t), TRACK_COLORS[0], box)
        want = scene.to_pixel(track.x_m[i], track.y_m[i])
        assert np.hypot(col - want[0], row - want[1]) <= 2.0, (t, (col, row), want)


@pytest.mark.parametrize("argv, words", [
    (["{empty}"], "not a run, compare or montecarlo folder"),
    (["{missing}/"], "no such folder"),
    (["{run}", "--speed", "0"], "--speed"),
    (["{run}", "--from", "6", "--to", "3"], "--from 6 s is not before --to 3 s"),
    (["{run}", "--to", "9"], "after the run's end"),
    (["{run}", "--format", "avi"], "--format"),
    (["{run}", "--out", "{empty}/a.avi"], "expected a .mp4 or .gif file"),
    (["{run}", "--set", "seed=1"], "apply to a scenario"),
])
def test_bad_input_is_one_line_and_exit_2(run_dir, tmp_path, capsys, argv, words):
    (tmp_path / "empty").mkdir()
    names = {"empty": tmp_path / "empty", "missing": tmp_path / "missing", "run": run_dir}
    assert main(["animate", *[a.format(**names) for a in argv]]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and words in err, err
    assert not list((tmp_path / "empty").iterdir())


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.parametrize("fmt, n_frames", [("gif", 1000), ("mp4", 200)])
def test_frames_are_consumed_one_at_a_time(tmp_path, fmt, n_frames):
    """The writer asks for a frame only after it encoded the one before (at most the current
    frame is alive when it asks), so memory stays flat: 1000 frames of 320x180 (230 kB each,
    220 MiB if they were kept) within 100 MiB of the RSS at frame 100."""
    alive, rss = [], {}

    def frames():
        for k in range(n_frames):
            assert sum(r() is not None for r in alive) <= 1, "frames kept by the writer"
            if k in (100, n_frames - 1):
                rss[k] = _rss_bytes()
            frame = np.full((180, 320, 4), 255, np.uint8)
            frame[20:60, k % 280:(k % 280) + 40, :3] = (31, 119, 180)
            alive.append(weakref.ref(frame))
            yield frame

    assert write_video(tmp_path / f"f.{fmt}", frames(), fmt, 25, (320, 180)) == n_frames
    assert rss[n_frames - 1] - rss[100] < 100 * 2**20


def test_scene_frames_is_a_generator_drawing_on_demand(run_dir):
    source = load_folder(run_dir)
    scene = Scene(source, (320, 180))
    times = frame_times(source.end_s, speed=4, fps=5)
    drawn = []
    original = scene.render
    scene.render = lambda t: drawn.append(t) or original(t)
    frames = scene.frames(times)
    assert inspect.isgenerator(frames) and drawn == []
    first = next(frames)
    assert len(drawn) == 1 and first.shape == (180, 320, 4)
    second = next(frames)
    assert len(drawn) == 2 and not np.shares_memory(first, second)


def test_compare_folder_overlay_and_grid(iio, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "paper-eight", *SHORT, "--controllers",
                 "cascade-synergetic,cascade-pi", "--no-plots", "--quiet", "--out",
                 str(out)]) == 0
    source = load_folder(out)
    assert [t.label for t in source.tracks] == ["cascade-synergetic", "cascade-pi"]
    import pandas as pd

    table = pd.read_csv(out / "comparison.csv").set_index("controller")
    for track in source.tracks:  # the compared run, simulated again bit for bit
        assert track.position_error_m.max() == table.loc[track.label,
                                                         "whole.max_position_error_m.mean"]
    for extra in ([], ["--grid"]):
        video = tmp_path / f"cmp{len(extra)}.gif"
        assert animate(out, "--speed", 4, "--fps", 5, "--size", "320x180", "--out", video,
                       *extra) == 0
        assert iio.imread(video, index=None).shape == (10, 180, 320, 3)


def test_montecarlo_folder_and_run_animate(iio, tmp_path):
    mc = tmp_path / "mc"
    assert main(["montecarlo", "paper-eight", *SHORT, "--runs", "6", "--record-sample", "3",
                 "--vary", "initial.y_m=uniform:1,3", "--no-plots", "--quiet", "--out",
                 str(mc)]) == 0
    source = load_folder(mc)
    assert source.fan is not None and list(source.fan.runs) == [0, 2, 4]
    assert animate(mc, "--fps", 5, "--size", "320x180") == 0
    assert iio.imread(mc / "animation.mp4", index=None).shape == (10, 180, 320, 3)
    run = tmp_path / "run"
    assert main(["run", "paper-eight", *SHORT, "--no-plots", "--quiet", "--animate",
                 "--out", str(run)]) == 0
    assert iio.imread(run / "animation.mp4", index=None).shape == (50, 720, 1280, 3)
