"""The `syntrack` command: one module per command (run, montecarlo, compare, tune, bound,
animate, catalogue, export, ros with `score`, identify), each adding its parsers; common.py
holds what they share. ros.py imports syntrack.ros's nodes only inside its commands: no other
command, and not --help, imports rclpy.

Exit codes: 0 success, 1 the cluster failed the work (a task given up by Dask because its
workers died running it, or the scheduler lost; one line),
2 bad input (one line on stderr, no traceback), 3 a run that diverged, 4 a tune that
finished with no gains meeting its constraints (`tune`: best-infeasible.toml, no tuned.toml),
130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM). Outputs go through
`syntrack.outputs`: written beside `--out` and renamed into place when complete, so an
interrupted or failed command leaves no folder that looks complete. The exceptions:
`montecarlo`, which on an interruption, a late run refused by a user error or a cluster
failure keeps the runs completed so far (see `cli.montecarlo.cmd_montecarlo`), and `tune`,
which on an interruption or a lost scheduler writes everything for its best gains so far. A
signal that arrives while the complete folder is renamed into place is raised once it is
there, and the message says --out is complete.
"""

from __future__ import annotations

import shlex
import sys

from syntrack.campaign.executor import ClusterFailure
from syntrack.cli import (
    animate,
    bound,
    catalogue,
    compare,
    export,
    identify,
    montecarlo,
    ros,
    run,
    tune,
)
from syntrack.cli.common import (
    EXIT_FAILED,
    EXIT_USAGE,
    INTERRUPTS,
    Parser,
    exit_code,
    signal_name,
    sigterm_raises,
    version,
)
from syntrack.errors import UserError

# in `--help` order
COMMANDS = (run, montecarlo, compare, tune, bound, animate, catalogue, export, ros, identify)


def build_parser() -> Parser:
    parser = Parser(prog="syntrack", description="Trajectory tracking of differential-drive "
                    "robots: the paper's cascade synergetic controller and studies around it.")
    parser.add_argument("--version", action="version", version=f"syntrack {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    with sigterm_raises():
        try:
            args = parser.parse_args(argv)
            args.invoked = shlex.join(["syntrack", *(sys.argv[1:] if argv is None else argv)])
            return args.handler(args)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except ClusterFailure as exc:
            print(f"error: {exc}; nothing was written", file=sys.stderr)
            return EXIT_FAILED
        except INTERRUPTS as exc:
            published = getattr(exc, "published_out", None)  # see syntrack.outputs
            if published is not None:
                print(f"syntrack: interrupted by {signal_name(exc)} as its results were put "
                      f"in place; {published} is complete", file=sys.stderr)
            else:
                print(f"syntrack: interrupted by {signal_name(exc)}; nothing was written",
                      file=sys.stderr)
            return exit_code(exc)
