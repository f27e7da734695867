"""`syntrack animate`: a video (MP4, or GIF) of a run, a comparison or a Monte Carlo study."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from syntrack.cli.common import (
    EXIT_OK,
    OUT_RULE,
    add_command,
    add_overlay_option,
    integer_at_least,
    load_scenario,
    out_of,
    positive_float,
    seed_arg,
)


def non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is None or not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a time >= 0 s, got {text!r}")
    return value


def add_movie_options(p: argparse.ArgumentParser) -> None:
    """--format, --speed, --fps, --from, --to, --size, --grid, --trail (also `run --animate`)."""
    from syntrack.animation import FORMATS

    p.add_argument("--format", choices=FORMATS, default=None,
                   help="mp4 (needs the video extra) or gif; default: --out's suffix, else mp4 "
                   "if ffmpeg is available, else gif")
    p.add_argument("--speed", type=positive_float, default=4.0,
                   help="simulated seconds per second of video (default 4)")
    p.add_argument("--fps", type=integer_at_least(1), default=25,
                   help="frames per second (default 25, at most 120)")
    p.add_argument("--from", dest="from_s", type=non_negative_float, default=None, metavar="T",
                   help="first time shown [s] (default 0)")
    p.add_argument("--to", dest="to_s", type=non_negative_float, default=None, metavar="T",
                   help="last time shown [s] (default: the run's end)")
    p.add_argument("--size", default="1280x720", metavar="WxH",
                   help="frame size in pixels, even (default 1280x720)")
    p.add_argument("--trail", dest="trail_s", type=positive_float, default=4.0, metavar="S",
                   help="length of the fading trail [s] (default 4)")


def movie_options(args):
    from syntrack.animation.movie import MovieOptions, parse_size

    return MovieOptions(speed=args.speed, fps=args.fps, from_s=args.from_s, to_s=args.to_s,
                        size_px=parse_size(args.size), grid=getattr(args, "grid", False),
                        trail_s=args.trail_s)


def add_parsers(sub) -> None:
    p = add_command(sub, "animate", cmd_animate,
                    "a video of a run, a comparison or a Monte Carlo study",
                    """Animate the output folder of `run`, `compare` or `montecarlo`, or a scenario
                    (simulated first): the robot to scale with its trail, the reference point and
                    error, slips, torques and a strip chart of the position error. Writes an MP4
                    (the video extra: pip install 'syntrack[video]'), or a GIF with --format gif or
                    without ffmpeg.""")
    p.add_argument("source", help="a run, compare or montecarlo folder, or a built-in scenario "
                   "name or TOML file")
    p.add_argument("--out", type=Path, default=None, help="the video file (default: "
                   "FOLDER/animation.mp4 for a folder; for a scenario "
                   + OUT_RULE.format(suffix=".mp4").replace("%", "%%") + ")")
    add_movie_options(p)
    p.add_argument("--grid", action="store_true",
                   help="compare folders: one panel per controller instead of one plane")
    add_overlay_option(p, "a scenario only: merge a TOML scenario fragment onto it before "
                       "--set, repeatable, as for `syntrack run`")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="a scenario only: override a key, as for `syntrack run`")
    p.add_argument("--seed", type=seed_arg, default=None, help="a scenario only: random seed")
    p.add_argument("--no-disturbance", action="store_true",
                   help="a scenario only: switch off the torque noise and the slips")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def cmd_animate(args) -> int:
    from syntrack.animation import sources
    from syntrack.animation.movie import make_movie
    from syntrack.animation.writer import check_target, resolve_format
    from syntrack.errors import UserError
    from syntrack.outputs import adopt

    fmt, note = resolve_format(args.format, args.out)
    options = movie_options(args)  # checked before anything is simulated
    if args.out is not None:
        check_target(args.out, args.force)
    started = time.perf_counter()
    if Path(args.source).is_dir():
        if args.overlays or args.overrides or args.seed is not None or args.no_disturbance:
            raise UserError(f"{args.source}: --overlay, --set, --seed and --no-disturbance "
                            "apply to a scenario, not to an output folder")
        source = sources.load_folder(Path(args.source))
    else:
        sources.check_not_a_missing_folder(args.source)
        args.scenario = args.source
        scenario, label = load_scenario(args)
        source = sources.simulated(scenario, label, out_of(args, scenario))
    default = source.default_out
    out = args.out if args.out is not None else default.with_name(f"{default.name}.{fmt}")
    check_target(out, args.force)
    if note and not args.quiet:
        print(f"syntrack animate: {note}", file=sys.stderr)
    # a movie inside an output folder is listed in its manifest, so that --force replaces it
    # with the folder: before it is written (a listed file that is missing is no problem, an
    # unlisted one would be), and again after, with its size
    adopt(out)
    n_frames = make_movie(source, out, fmt, options)
    adopt(out)
    if not args.quiet:
        w, h = options.size_px
        print(f"{source.title}: {n_frames} frames ({w}x{h}, {options.fps} fps, "
              f"{options.speed:g}x) in {time.perf_counter() - started:.1f} s -> {out}")
    return EXIT_OK
