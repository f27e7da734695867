"""Benchmark of `syntrack animate`: a 100 s run at 4x speed and 25 fps (625 frames) at 720p.

    .venv/bin/python bench/animation.py        # or as part of bench/run.py

Measured in one process: the whole MP4 (frames drawn one at a time and streamed to ffmpeg;
target <= 30 s on the project's 2-core machine), the same as a GIF, and the drawing alone,
per frame, of the blitted fixed artist set against redrawing the whole figure each frame (the
same Scene with every artist drawn by canvas.draw()), side by side.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from syntrack.animation.frames import frame_times
from syntrack.animation.movie import MovieOptions, make_movie
from syntrack.animation.scene import Scene
from syntrack.animation.sources import load_source

TARGET_S = 30.0
SIZE_PX = (1280, 720)
PER_FRAME_SAMPLE = 60  # frames timed for the per-frame comparison


def _full_redraw_s(source, times) -> float:
    scene = Scene(source, SIZE_PX, speed=4.0)
    for artist in scene.animated:
        artist.set_animated(False)
    started = time.perf_counter()
    for t in times:
        scene.update(float(t))
        scene.canvas.draw()
        np.array(scene.canvas.buffer_rgba())
    return (time.perf_counter() - started) / len(times)


def _blitted_s(source, times) -> float:
    scene = Scene(source, SIZE_PX, speed=4.0)
    started = time.perf_counter()
    for t in times:
        scene.render(float(t))
    return (time.perf_counter() - started) / len(times)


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
