"""What every `syntrack` command shares: exit codes, signals, the argument parser, its
subcommands, option groups and types, loading the scenario named on the command line, and the
--out folder (named, checked, staged and written)."""

from __future__ import annotations

import argparse
import hashlib
import signal
from contextlib import contextmanager
from pathlib import Path

from syntrack import version as version  # the installed version (re-exported for the commands)
from syntrack.errors import UserError
from syntrack.outputs import StagedFolder, check_out, default_out

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_DIVERGED = 0, 1, 2, 3  # 1: not the user's mistake
EXIT_INFEASIBLE = 4  # tune finished, but no gains met the constraints (tuning/verdict.py)
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM  # 130, 143


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanup runs (a BaseException, like
    KeyboardInterrupt, so that no `except Exception` swallows it)."""


INTERRUPTS = (KeyboardInterrupt, Terminated)


def signal_name(exc: BaseException) -> str:
    return "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"


def exit_code(exc: BaseException) -> int:
    return EXIT_SIGTERM if isinstance(exc, Terminated) else EXIT_SIGINT


def _raise_terminated(signum, frame):
    raise Terminated()


@contextmanager
def sigterm_raises():
    """SIGTERM raises Terminated while the command runs (main thread only)."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


@contextmanager
def signals_ignored():
    """Ignore SIGINT and SIGTERM for a moment (while completed work is being saved)."""
    held = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in held.items():
            signal.signal(s, handler)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage + message."""

    def error(self, message: str):  # noqa: D102
        raise UserError(f"{self.prog}: {message} (see --help)")


def add_command(sub, name: str, handler, summary: str,
                description: str) -> argparse.ArgumentParser:
    """The parser of `syntrack name`: listed with `summary` by `syntrack --help`, its own --help
    opening with `description`; handler(args) runs it and returns the exit code."""
    p = sub.add_parser(name, help=summary, description=description)
    p.set_defaults(handler=handler)
    return p


OVERLAY_HELP = ("merge a TOML scenario fragment onto the scenario, before --set (tables key by "
                "key: [controller.model] mass_kg = 30 changes that key alone; its keys refused "
                "as in a scenario file), repeatable, applied in order: --overlay "
                "identified.toml")


def add_overlay_option(p: argparse.ArgumentParser, help_text: str = OVERLAY_HELP) -> None:
    """--overlay FILE, repeatable (args.overlays, in order): what load_scenario merges."""
    p.add_argument("--overlay", dest="overlays", action="append", default=[], metavar="FILE",
                   help=help_text)


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="a built-in scenario name (see `syntrack scenarios`) or a "
                   "TOML file")
    add_overlay_option(p)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, dotted, repeatable: --set controller.k_x=2.0")
    p.add_argument("--seed", type=seed_arg, default=None, help="random seed (integer >= 0)")
    p.add_argument("--no-disturbance", action="store_true",
                   help="switch off the torque noise and the slips")


OUT_RULE = ("runs/NAME{suffix}, where NAME is the scenario's name followed by -no-disturbance, "
            "-seed-N and, for an --overlay or a --set of any key but name, -HASH (the first 8 "
            "hex digits of the sha256 of the resolved scenario.toml it writes), in that order")


def add_output_options(p: argparse.ArgumentParser, suffix: str = "") -> None:
    """--out (its default: OUT_RULE with the command's suffix, e.g. -tune), --force,
    --no-plots, --quiet."""
    p.add_argument("--out", type=Path, default=None, help="output folder (default "
                   + OUT_RULE.format(suffix=suffix).replace("%", "%%") + ")")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out folder as a whole (refused without it), "
                   "if it holds only files that its manifest.json says syntrack wrote")
    p.add_argument("--no-plots", action="store_true", help="write no figures")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def add_executor_options(p, what: str) -> argparse._ArgumentGroup:
    """--workers and --scheduler (the cluster extra); the group, for a command's own options.
    `what` says what becomes the tasks."""
    where = p.add_argument_group(
        "where the runs go (default: this process, the compiled loop on every core)")
    where.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help=f"run {what} on a local Dask cluster of N single-threaded worker "
                       "processes (the cluster extra); the results are the same bit for bit")
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help=f"run {what} on the workers of a running Dask scheduler (see "
                       "docs/distributed.md)")
    return where


def executor_of(args):
    """The executor --workers / --scheduler ask for (not entered), refused in one line
    without the cluster extra; None for neither (this process, as always)."""
    if args.workers is None and args.scheduler is None:
        return None
    from syntrack.campaign import executor

    runner = executor.executor(args.workers, args.scheduler)
    executor.require_extra(dask=True)
    return runner


@contextmanager
def entered(runner):
    """`with runner` for an executor of executor_of; nothing for None."""
    if runner is None:
        yield None
    else:
        with runner:
            yield runner


def integer_at_least(minimum: int):
    """An argparse type: an integer >= minimum."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return value

    return parse


seed_arg = integer_at_least(0)
positive_int = integer_at_least(1)


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0:  # also refuses nan
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def load_scenario(args, extra: list[str] | tuple = ()):
    """The scenario named on the command line with its --overlay files merged in order, then
    its --set, --seed, --no-disturbance and `extra` overrides (later ones win)."""
    from syntrack import scenario as sc

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if args.no_disturbance:
        overrides += ["disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false"]
    return sc.load(args.scenario, [*overrides, *extra], overlays(args))


def overlays(args) -> list[str]:
    """The --overlay files as given, in order (none for a parser without the option)."""
    return list(getattr(args, "overlays", []))


def overlay_arguments(args, resolved: bool = False) -> list[str]:
    """The --overlay options as command words, each file as given or (resolved) absolute."""
    return [w for path in overlays(args)
            for w in ("--overlay", str(Path(path).resolve()) if resolved else path)]


def scenario_arguments(args) -> list[str]:
    """The scenario and its --overlay, --set, --seed and --no-disturbance as given, as command
    words."""
    words = [args.scenario, *overlay_arguments(args)]
    for value in args.overrides:
        words += ["--set", value]
    if args.seed is not None:
        words += ["--seed", str(args.seed)]
    if args.no_disturbance:
        words.append("--no-disturbance")
    return words


def invoked(args) -> str | None:
    """The command line as given (set by `cli.main`; None without it), for the manifest of the
    folder the command writes (`outputs.StagedFolder`)."""
    return getattr(args, "invoked", None)


def scenario_sha256(scenario) -> str:
    """The sha256 (hex) of the scenario as the output folder's scenario.toml holds it."""
    return hashlib.sha256(scenario.to_toml().encode()).hexdigest()


def out_name(args, scenario, suffix: str = "") -> str:
    """The default output folder's name (OUT_RULE): the same command gives the same name, and
    a command that changes the scenario (--no-disturbance, --seed, --overlay, --set) another
    one."""
    parts = [scenario.name]
    if args.no_disturbance:
        parts.append("no-disturbance")
    if args.seed is not None:
        parts.append(f"seed-{args.seed}")
    if overlays(args) or any(o.partition("=")[0].strip() != "name" for o in args.overrides):
        parts.append(scenario_sha256(scenario)[:8])
    return "-".join(parts) + suffix


def out_of(args, scenario, suffix: str = "") -> Path:
    """--out, or runs/ out_name(...) when it is not given."""
    return default_out(args.out, out_name(args, scenario, suffix))


def checked_out(args, scenario, suffix: str = "") -> Path:
    """out_of(...), refused before any work if it cannot take the results."""
    return check_out(out_of(args, scenario, suffix), args.force)


def executor_and_out(args, scenario, suffix: str) -> tuple:
    """(executor_of(args), checked_out(args, scenario, suffix)), in that order: a missing
    cluster extra is said before a refused --out, and both before any work."""
    return executor_of(args), checked_out(args, scenario, suffix)


def cannot_write(out: Path, exc: OSError) -> UserError:
    return UserError(f"--out {out}: cannot write: {exc.strerror or exc}")


@contextmanager
def staged(args, out: Path, runner=None):
    """The staging folder of --out (outputs.StagedFolder, replaced with --force, its manifest
    naming the command line) with `runner` entered (see `entered`); yields the StagedFolder."""
    with StagedFolder(out, args.force, invoked(args)) as stage, entered(runner):
        yield stage


@contextmanager
def writing(out: Path):
    """An OSError inside (writing the results) becomes the one-line UserError of cannot_write."""
    try:
        yield
    except OSError as exc:
        raise cannot_write(out, exc) from None
