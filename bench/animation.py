"""Benchmark of `syntrack animate`: a 100 s run at 4x speed and 25 fps (625 frames) at 720p.

    .venv/bin/python bench/animation.py        # or as part of bench/run.py

Measured in one process: the whole MP4 (frames drawn one at a time and streamed to ffmpeg;
target <= 30 s on the project's 2-core machine), the same as a GIF, and the drawing alone,
per frame, of the blitted fixed artist set against redrawing the whole figure each frame (the
same Scene with every artist drawn by canvas.draw()), side by side; and the resident memory
from frame 100 to the last while an MP4 is written (the frames are streamed, so it stays flat).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from syntrack.animation.frames import frame_times
from syntrack.animation.movie import MovieOptions, make_movie
from syntrack.animation.scene import Scene
from syntrack.animation.sources import load_source
from syntrack.animation.writer import write_video

TARGET_S = 30.0
SIZE_PX = (1280, 720)
PER_FRAME_SAMPLE = 30  # frames timed for the per-frame comparison, best of REPEATS
REPEATS = 3


def _full_redraw_s(source, times) -> float:
    scene = Scene(source, SIZE_PX, speed=4.0)
    for artist in scene.animated:
        artist.set_animated(False)
    best = float("inf")
    for _ in range(REPEATS):
        started = time.perf_counter()
        for t in times:
            scene.update(float(t))
            scene.canvas.draw()
            np.array(scene.canvas.buffer_rgba())
        best = min(best, (time.perf_counter() - started) / len(times))
    return best


def _blitted_s(source, times) -> float:
    scene = Scene(source, SIZE_PX, speed=4.0)
    best = float("inf")
    for _ in range(REPEATS):
        started = time.perf_counter()
        for t in times:
            scene.render(float(t))
        best = min(best, (time.perf_counter() - started) / len(times))
    return best


def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _rss_growth_mib(source, times, folder: Path) -> float:
    """Resident memory [MiB] after the last frame less after frame 100, writing an MP4."""
    scene = Scene(source, SIZE_PX, speed=4.0)
    rss = {}

    def frames():
        for k, frame in enumerate(scene.frames(times)):
            if k in (100, len(times) - 1):
                rss[k] = _rss_mib()
            yield frame

    write_video(folder / "rss.mp4", frames(), "mp4", 25, SIZE_PX)
    return rss[len(times) - 1] - rss[100]


def animation_lines(quick: bool = False) -> tuple[list[str], bool]:
    """Markdown lines of the measurements, and whether the MP4 met TARGET_S."""
    source = load_source("paper-eight")  # 100 s, with its slips
    times = frame_times(source.end_s, speed=4.0, fps=25)
    lines = []
    with tempfile.TemporaryDirectory() as folder:
        walls = {}
        for fmt in ("mp4",) if quick else ("mp4", "gif"):
            out = Path(folder) / f"a.{fmt}"
            started = time.perf_counter()
            n = make_movie(source, out, fmt, MovieOptions(speed=4.0, fps=25, size_px=SIZE_PX))
            walls[fmt] = time.perf_counter() - started
            lines.append(f"`syntrack animate` paper-eight, 100 s at 4x, 25 fps, {n} frames "
                         f"{SIZE_PX[0]}x{SIZE_PX[1]}, {fmt.upper()}: {walls[fmt]:.1f} s wall "
                         f"({out.stat().st_size / 2**20:.1f} MiB)"
                         + (f", {'within' if walls[fmt] <= TARGET_S else 'OVER'} the "
                            f"{TARGET_S:.0f} s target." if fmt == "mp4" else "."))
        growth = _rss_growth_mib(source, times, Path(folder))
        lines.append(f"Resident memory from frame 100 to frame {len(times)} of that MP4: "
                     f"{growth:+.1f} MiB (frames streamed one at a time).")
    sample = times[::max(1, len(times) // PER_FRAME_SAMPLE)][:PER_FRAME_SAMPLE]
    blit, full = _blitted_s(source, sample), _full_redraw_s(source, sample)
    lines.append(f"Drawing one 720p frame: {blit * 1e3:.1f} ms blitted (fixed artist set "
                 f"updated in place) against {full * 1e3:.1f} ms redrawing the whole figure: "
                 f"{full / blit:.1f}x.")
    return lines, walls["mp4"] <= TARGET_S


if __name__ == "__main__":
    text, ok = animation_lines(quick="--quick" in sys.argv)
    print("\n".join(text))
    sys.exit(0 if ok else 1)
