"""Frame times: which instants of a run an animation shows.

Frame k (k = 0 .. n-1) shows the run at t_k = from_s + k * speed / fps, with
n = round((to_s - from_s) * fps / speed): a 100 s run at 4x and 25 fps has 625 frames, and the
video lasts (to_s - from_s) / speed seconds. Pure arithmetic on the arguments, so the same
arguments always give the same times.
"""

from __future__ import annotations

import math

import numpy as np

from syntrack.errors import UserError

MAX_FPS = 120
MAX_FRAMES = 100_000  # about an hour at 25 fps: refused above, before anything is drawn


def frame_times(end_s: float, speed: float = 4.0, fps: int = 25, from_s: float | None = None,
                to_s: float | None = None) -> np.ndarray:
    """Frame times [s], shape (n,), for a run that ends at end_s.

    from_s defaults to 0 and to_s to end_s; refused (UserError naming the option): a speed or
    fps that is not positive and finite, --from before 0, --to after the run's end, --from
    not before --to, a span too short for one frame, more than MAX_FRAMES frames.
    """
    if not (isinstance(speed, int | float) and math.isfinite(speed) and speed > 0):
        raise UserError(f"--speed: expected a positive number, got {speed!r}")
    if isinstance(fps, bool) or not isinstance(fps, int) or not 1 <= fps <= MAX_FPS:
        raise UserError(f"--fps: expected an integer from 1 to {MAX_FPS}, got {fps!r}")
    start = 0.0 if from_s is None else float(from_s)
    stop = end_s if to_s is None else float(to_s)
    if not math.isfinite(start) or start < 0:
        raise UserError(f"--from {from_s!r}: expected a time >= 0 s")
    if not math.isfinite(stop) or stop > end_s * (1 + 1e-12):
        raise UserError(f"--to {stop:g} s: after the run's end ({end_s:g} s)")
    if not start < stop:
        raise UserError(f"--from {start:g} s is not before --to {stop:g} s" if to_s is not None
                        else f"--from {start:g} s is not before the run's end ({end_s:g} s)")
    n = round((stop - start) * fps / speed)
    if n < 1:
        raise UserError(f"--from {start:g} --to {stop:g}: {stop - start:g} s at --speed "
                        f"{speed:g} and --fps {fps} is less than one frame")
    if n > MAX_FRAMES:
        raise UserError(f"{n:,} frames at --speed {speed:g} and --fps {fps} (more than "
                        f"{MAX_FRAMES:,}); raise --speed or shorten --from/--to")
    return start + np.arange(n) * (speed / fps)
