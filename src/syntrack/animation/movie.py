"""A whole animation: a Source, frame times, a Scene and a writer, put together."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from syntrack.animation.frames import frame_times
from syntrack.animation.scene import Scene
from syntrack.animation.sources import Source
from syntrack.animation.writer import write_video
from syntrack.errors import UserError

MIN_SIZE_PX, MAX_SIZE_PX = (160, 90), (3840, 2160)


@dataclass(frozen=True)
class MovieOptions:
    """How an animation is made: --speed (simulated seconds per second of video), --fps,
    --from/--to [s] (default: the whole run), --size (width, height) [px], --grid (compare:
    a panel per controller), --trail [s] (the fading trail's length)."""

    speed: float = 4.0
    fps: int = 25
    from_s: float | None = None
    to_s: float | None = None
    size_px: tuple[int, int] = (1280, 720)
    grid: bool = False
    trail_s: float = 4.0

    def __post_init__(self):
        w, h = self.size_px
        if not (MIN_SIZE_PX[0] <= w <= MAX_SIZE_PX[0] and MIN_SIZE_PX[1] <= h <= MAX_SIZE_PX[1]):
            raise UserError(f"--size {w}x{h}: expected {MIN_SIZE_PX[0]}x{MIN_SIZE_PX[1]} to "
                            f"{MAX_SIZE_PX[0]}x{MAX_SIZE_PX[1]}")
        if w % 2 or h % 2:
            raise UserError(f"--size {w}x{h}: width and height must be even (H.264's yuv420p)")
        if not (math.isfinite(self.trail_s) and self.trail_s > 0):
            raise UserError(f"--trail {self.trail_s!r}: expected a positive number of seconds")


def parse_size(text: str) -> tuple[int, int]:
    """'WIDTHxHEIGHT' -> (width, height); UserError otherwise."""
    w, sep, h = text.lower().partition("x")
    if not sep or not w.isdigit() or not h.isdigit():
        raise UserError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 1280x720")
    return int(w), int(h)


def make_movie(source: Source, out: Path, fmt: str, options: MovieOptions) -> int:
    """Render `source` to `out` (fmt "mp4" | "gif"); the number of frames. Frames are drawn
    one at a time as the writer asks for them (Scene.frames is a generator)."""
    times = frame_times(source.end_s, options.speed, options.fps, options.from_s, options.to_s)
    stop = source.end_s if options.to_s is None else options.to_s
    scene = Scene(source, options.size_px, grid=options.grid, trail_s=options.trail_s,
                  span_s=(float(times[0]), float(stop)), speed=options.speed)
    return write_video(out, scene.frames(times), fmt, options.fps, options.size_px,
                       scene.palette_colors)
