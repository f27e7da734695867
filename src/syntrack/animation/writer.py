"""Writing frames to a video file, one at a time.

`write_video` consumes an iterator of frames (RGBA uint8 arrays of shape (height, width, 4), as
matplotlib's Agg canvas holds them) and
hands each to the encoder before it asks for the next, so memory does not grow with the
number of frames. MP4 (H.264, yuv420p) goes to the ffmpeg binary that the imageio-ffmpeg
wheel ships (the `video` extra); a GIF is encoded here with Pillow's GIF helpers: one palette
for the whole file (from the first frame and the scene's colours), and after the first frame
only the rectangle that changed, its unchanged pixels transparent. The file is written beside
its target and renamed into place when complete; an existing file is replaced only with
`force`.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import numpy as np

from syntrack.animation import FORMATS
from syntrack.errors import UserError

TRANSPARENT = 255  # the GIF palette index kept for "unchanged since the last frame"


def ffmpeg_exe() -> str | None:
    """The ffmpeg binary of imageio-ffmpeg, or None when the `video` extra is missing."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return None


def resolve_format(requested: str | None, out: Path | None) -> tuple[str, str | None]:
    """(format, note): --format, else --out's suffix, else mp4 when ffmpeg is there and gif
    otherwise (the note says so). An explicit mp4 without ffmpeg is refused."""
    suffix = out.suffix.lower().lstrip(".") if out is not None else ""
    if requested is not None and requested not in FORMATS:
        raise UserError(f"--format {requested!r}: expected one of {', '.join(FORMATS)}")
    if suffix and suffix not in FORMATS:
        raise UserError(f"--out {out}: expected a .mp4 or .gif file")
    if requested and suffix and requested != suffix:
        raise UserError(f"--format {requested} but --out {out} ends in .{suffix}")
    fmt = requested or suffix or None
    have_ffmpeg = ffmpeg_exe() is not None
    if fmt == "mp4" and not have_ffmpeg:
        raise UserError("MP4 needs ffmpeg, from the video extra: pip install 'syntrack[video]' "
                        "(or --format gif)")
    if fmt is None:
        if have_ffmpeg:
            return "mp4", None
        return "gif", "no ffmpeg (pip install 'syntrack[video]' for MP4): writing a GIF"
    return fmt, None


def check_target(out: Path, force: bool) -> Path:
    """Refuse an --out file before any work: a folder, a link, or an existing file without
    force."""
    if out.is_symlink():
        raise UserError(f"--out {out}: is a symbolic link; give the file it points to")
    if out.is_dir():
        raise UserError(f"--out {out}: is a folder; give a file name ending in .mp4 or .gif")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise UserError(f"--out {out}: {parent} is a file, not a folder")
            break
    if out.exists() and not force:
        raise UserError(f"--out {out}: exists; --force replaces it")
    return out


def write_video(out: Path, frames: Iterable[np.ndarray], fmt: str, fps: int,
                size_px: tuple[int, int], extra_colors: Sequence = ()) -> int:
    """Write `frames` (each (height, width, 4) uint8 RGBA, alpha ignored) to `out` as fmt
    ("mp4" | "gif") at `fps`; the number of frames written. `extra_colors` (RGB 0..1) join
    a GIF's palette. Nothing is left at `out` unless every frame was written."""
    if fmt not in FORMATS:
        raise UserError(f"--format {fmt!r}: expected one of {', '.join(FORMATS)}")
    out = Path(out)
    created = [p for p in reversed(out.parents) if not p.exists()]  # outermost first
    partial = out.parent / f".{out.name}.partial-{os.getpid()}{out.suffix or '.' + fmt}"
    done = False
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if fmt == "mp4":
            count = _write_mp4(partial, iter(frames), fps, size_px)
        else:
            count = _write_gif(partial, iter(frames), fps, size_px, extra_colors)
        os.replace(partial, out)
        done = True
    except OSError as exc:
        raise UserError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    finally:
        partial.unlink(missing_ok=True)
        if not done:  # failed or interrupted: no folder left behind either
            for folder in reversed(created):
                try:
                    folder.rmdir()
                except OSError:
                    break
    return count


def _checked(frame: np.ndarray, size_px: tuple[int, int]) -> np.ndarray:
    width, height = size_px
    if frame.shape != (height, width, 4) or frame.dtype != np.uint8:
        raise ValueError(f"a frame of shape {frame.shape} ({frame.dtype}); expected "
                         f"({height}, {width}, 4) uint8")
    return np.ascontiguousarray(frame)


def _write_mp4(path: Path, frames: Iterator[np.ndarray], fps: int,
               size_px: tuple[int, int]) -> int:
    import imageio_ffmpeg

    # bitexact: no encoder version or time in the file; x264 is deterministic by design
    encoder = imageio_ffmpeg.write_frames(
        str(path), size_px, fps=fps, codec="libx264", pix_fmt_in="rgba", pix_fmt_out="yuv420p",
        quality=None, bitrate=None, macro_block_size=1, ffmpeg_log_level="error",
        output_params=["-crf", "23", "-preset", "veryfast", "-fflags", "+bitexact",
                       "-flags:v", "+bitexact", "-map_metadata", "-1"])
    encoder.send(None)  # starts ffmpeg
    count = 0
    try:
        for frame in frames:
            encoder.send(_checked(frame, size_px))
            count += 1
    finally:
        encoder.close()
    return count


def _palette(first_rgba: np.ndarray, extra_colors: Sequence):
    """A P-mode image holding the file's palette: up to 255 colours of the first frame and of
    ramps from white to each extra colour (what antialiasing and fading make of them); index
    TRANSPARENT stays free."""
    from PIL import Image

    ramps = [np.array([1.0, 1.0, 1.0]) + (np.asarray(c[:3], float) - 1.0) * a
             for c in extra_colors for a in np.linspace(0.1, 1.0, 10)]
    swatch = (np.array(ramps, float).reshape(1, -1, 3) * 255).round().astype(np.uint8) if ramps \
        else np.zeros((1, 0, 3), np.uint8)
    first = first_rgba[:, :, :3]
    width = first.shape[1]
    rows = -(-swatch.shape[1] // width) if swatch.shape[1] else 0
    strip = np.full((rows, width, 3), 255, np.uint8)
    strip.reshape(-1, 3)[:swatch.shape[1]] = swatch[0]
    stacked = np.concatenate([first, *([np.repeat(strip, 8, axis=0)] if rows else [])])
    quantized = Image.fromarray(stacked, "RGB").quantize(colors=TRANSPARENT, dither=0)
    colors = quantized.getpalette()[:3 * TRANSPARENT]
    colors += colors[:3] * (256 - len(colors) // 3)  # padding (and TRANSPARENT): colour 0 again
    palette = Image.new("P", (1, 1))
    palette.putpalette(colors)
    return palette


def _write_gif(path: Path, frames: Iterator[np.ndarray], fps: int, size_px: tuple[int, int],
               extra_colors: Sequence) -> int:
    from PIL import GifImagePlugin, Image

    count = 0
    previous = None
    palette = None
    delay_ends = 0  # centiseconds
    with open(path, "wb") as file:
        for frame in frames:
            frame = _checked(frame, size_px)
            if palette is None:
                palette = _palette(frame, extra_colors)
            indices = np.asarray(Image.fromarray(frame, "RGBA").convert("RGB").quantize(
                palette=palette, dither=Image.Dither.NONE)).copy()
            indices[indices == TRANSPARENT] = 0  # the same colour as 0 (see _palette)
            end = round(100 * (count + 1) / fps)
            delay_ms, delay_ends = 10 * (end - delay_ends), end
            if previous is None:
                image = Image.fromarray(indices, "P")
                image.putpalette(palette.getpalette())
                header, _ = GifImagePlugin.getheader(image, info={"loop": 0, "optimize": False})
                file.write(b"".join(header))
                chunks = GifImagePlugin.getdata(image, (0, 0), duration=delay_ms, disposal=1)
            else:
                chunks = _delta_chunks(previous, indices, delay_ms, palette)
            for chunk in chunks:
                file.write(chunk)
            previous = indices
            count += 1
        file.write(b";")
    return count


def _delta_chunks(previous: np.ndarray, indices: np.ndarray, delay_ms: int, palette):
    """One GIF frame that redraws only the rectangle that changed, with the pixels that did
    not change transparent (left as the previous frame drew them)."""
    from PIL import GifImagePlugin, Image

    changed = previous != indices
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if rows.size == 0:  # nothing changed: one transparent pixel holds the delay
        top, bottom, left, right = 0, 1, 0, 1
    else:
        top, bottom, left, right = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    patch = indices[top:bottom, left:right].copy()
    patch[~changed[top:bottom, left:right]] = TRANSPARENT
    image = Image.fromarray(patch, "P")
    image.putpalette(palette.getpalette())
    return GifImagePlugin.getdata(image, (int(left), int(top)), duration=delay_ms, disposal=1,
                                  transparency=TRANSPARENT)
