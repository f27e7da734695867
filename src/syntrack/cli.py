"""The `syntrack` command.

Exit codes: 0 success, 2 bad input (one line on stderr, no traceback), 3 a run that diverged,
130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM). Outputs go through
`syntrack.outputs`: written beside `--out` and renamed into place when complete, so an
interrupted or failed command leaves no folder that looks complete. The one exception is
`montecarlo`, which on an interruption, or a late run refused by a user error, keeps the runs
completed so far (see `cmd_montecarlo`). A signal that arrives while the complete folder is
renamed into place is raised once it is there, and the message says --out is complete.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import shutil
import signal
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from syntrack.errors import UserError
from syntrack.outputs import StagedFolder, check_out, default_out

EXIT_OK, EXIT_USAGE, EXIT_DIVERGED = 0, 2, 3
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM  # 130, 143
PROGRESS_INTERVAL_S = 10.0  # the least time between two progress lines when not on a terminal
LONG_STUDY_S = 3600.0  # a study estimated to take longer is said to, plainly


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanup runs (a BaseException, like
    KeyboardInterrupt, so that no `except Exception` swallows it)."""


_INTERRUPTS = (KeyboardInterrupt, Terminated)


class _CompareHelp:
    """compare's --controllers help, read from the controller registry when help is printed
    (importing the controllers at every start would cost a third of a second)."""

    def __str__(self) -> str:
        from syntrack import compare

        return compare.controllers_help()

    def strip(self) -> str:
        return str(self).strip()

    def __mod__(self, params) -> str:
        return str(self) % params


def _signal_name(exc: BaseException) -> str:
    return "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"


def _exit_code(exc: BaseException) -> int:
    return EXIT_SIGTERM if isinstance(exc, Terminated) else EXIT_SIGINT


def version() -> str:
    """The installed distribution's version; from pyproject.toml in a source checkout that is
    not installed; else "unknown"."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed_version

    try:
        return installed_version("syntrack")
    except PackageNotFoundError:
        pass
    try:
        import tomllib

        pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
        return str(tomllib.loads(pyproject.read_text())["project"]["version"])
    except (OSError, KeyError, ValueError):
        return "unknown"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage + message."""

    def error(self, message: str):  # noqa: D102
        raise UserError(f"{self.prog}: {message} (see --help)")


def _add_scenario_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="a built-in scenario name (see `syntrack scenarios`) or a "
                   "TOML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, dotted, repeatable: --set controller.k_x=2.0")
    p.add_argument("--seed", type=_seed, default=None, help="random seed (integer >= 0)")
    p.add_argument("--no-disturbance", action="store_true",
                   help="switch off the torque noise and the slips")


def _add_output_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out", type=Path, default=None, help=f"output folder (default {default_out})")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out folder as a whole (refused without it)")
    p.add_argument("--no-plots", action="store_true", help="write no figures")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def _integer_at_least(minimum: int):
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


_seed = _integer_at_least(0)
_positive_int = _integer_at_least(1)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0:  # also refuses nan
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="syntrack", description="Trajectory tracking of differential-drive "
                     "robots: the paper's cascade synergetic controller and studies around it.")
    parser.add_argument("--version", action="version", version=f"syntrack {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="simulate one scenario; write metrics, time series, figures",
                         description="Simulate one scenario and write scenario.toml (resolved), "
                         "metrics.json, timeseries.csv and figures into --out.")
    _add_scenario_options(run)
    _add_output_options(run, "runs/NAME")
    run.set_defaults(handler=cmd_run)

    mc = sub.add_parser("montecarlo", help="N runs with sampled parameters: robustness study",
                        description="Simulate N runs of a scenario, run i with a seed derived "
                        "from --seed and i and with the --vary parameters sampled, and write "
                        "runs.csv, summary.json, distribution plots and the worst run. "
                        "Interrupted (Ctrl-C, SIGTERM), or stopped by a run whose sampled values "
                        "are refused, it keeps the completed runs: runs.csv and a summary.json "
                        "that says \"complete\": false.")
    _add_scenario_options(mc)
    mc.add_argument("--runs", type=_positive_int, required=True, help="number of runs N")
    mc.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                    help="sample a parameter per run, repeatable: robot.mass_kg=uniform:-20%%,"
                    "+20%%, robot.chassis_inertia_kgm2=normal:10%%, initial.x_m=uniform:-1,1")
    _add_output_options(mc, "runs/NAME-montecarlo")
    mc.set_defaults(handler=cmd_montecarlo)

    cmp = sub.add_parser("compare", help="controllers side by side on one scenario",
                         description="Run each controller on the same scenario, seeds and "
                         "torque budget; write comparison.csv, comparison.md and overlaid "
                         "figures, and print the table.")
    _add_scenario_options(cmp)
    cmp.add_argument("--controllers", default=None, metavar="A,B,...",
                     help=_CompareHelp())
    cmp.add_argument("--runs", type=_positive_int, default=1, help="seeds per controller")
    cmp.add_argument("--max-wheel-torque", type=_positive_float, default=None, metavar="NM",
                     help="the same per-wheel torque limit [N m] for every controller")
    _add_output_options(cmp, "runs/NAME-compare")
    cmp.set_defaults(handler=cmd_compare)

    lst = sub.add_parser("scenarios", help="list the built-in scenarios",
                         description="List the built-in scenarios with their descriptions.")
    lst.set_defaults(handler=cmd_scenarios)

    show = sub.add_parser("show", help="print a scenario fully resolved, as TOML",
                          description="Print a scenario with every key resolved, as TOML.")
    _add_scenario_options(show)
    show.set_defaults(handler=cmd_show)
    return parser


def _load(args, extra: list[str] | tuple = ()):
    """The scenario named on the command line with its --set, --seed, --no-disturbance and
    then `extra` overrides (later ones win)."""
    from syntrack import scenario as sc

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if args.no_disturbance:
        overrides += ["disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false"]
    return sc.load(args.scenario, [*overrides, *extra])


def cmd_scenarios(args) -> int:
    from syntrack.scenario import builtin_scenarios

    items = builtin_scenarios()
    width = max(map(len, items))
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def cmd_show(args) -> int:
    scenario, _ = _load(args)
    sys.stdout.write(scenario.to_toml())
    return EXIT_OK


def _checked_out(args, default_name: str) -> Path:
    """--out (or runs/NAME), refused before any work if it cannot take the results."""
    return check_out(default_out(args.out, default_name), args.force)


def _cannot_write(out: Path, exc: OSError) -> UserError:
    return UserError(f"--out {out}: cannot write: {exc.strerror or exc}")


def write_run(result, scenario, out: Path, plots: bool) -> list[Path]:
    """Write scenario.toml, metrics.json, timeseries.csv and (optionally) figures into out."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "scenario.toml", out / "metrics.json", out / "timeseries.csv"]
    written[0].write_text(scenario.to_toml())
    metrics = {"scenario": scenario.name, "steady_from_s": scenario.metrics.steady_from_s,
               **result.metrics.to_dict()}
    written[1].write_text(json.dumps(metrics, indent=2) + "\n")
    result.to_pandas().to_csv(written[2], index=False)
    if plots:
        from syntrack.plotting import save_figures

        written += save_figures(result, out, title=scenario.name)
    return written


def cmd_run(args) -> int:
    from syntrack.scenario import Setup

    scenario, label = _load(args)
    setup = Setup.of(scenario, label)
    out = _checked_out(args, scenario.name)
    with StagedFolder(out, args.force) as stage:
        started = time.perf_counter()
        result = setup.simulate()
        elapsed = time.perf_counter() - started
        try:
            write_run(result, scenario, stage.path, plots=not args.no_plots)
        except OSError as exc:
            raise _cannot_write(out, exc) from None
        stage.publish()
    m = result.metrics
    if m.diverged:
        print(f"syntrack run: {scenario.name} diverged at t = {m.diverged_at_s:g} s: "
              f"{m.divergence_cause}; outputs up to then in {out}", file=sys.stderr)
        return EXIT_DIVERGED
    if not args.quiet:
        w, s = m.whole, m.steady
        rec = m.max_recovery_time_s
        rec_text = "-" if rec is None else f"{rec:.3f} s"
        if m.recovery_times_s and rec is None:
            rec_text = f"{sum(r is None for r in m.recovery_times_s)} slip(s) not recovered"
        print(f"{scenario.name}: {scenario.duration_s:g} s simulated in {elapsed * 1e3:.0f} ms "
              f"-> {out}")
        print(f"  position RMSE   whole {w['rmse_position_m']:.4g} m   steady (t >= "
              f"{scenario.metrics.steady_from_s:g} s) {s['rmse_position_m']:.4g} m")
        print(f"  max position error (steady) {s['max_position_error_m']:.4g} m   heading RMSE "
              f"(steady) {s['rmse_heading_rad']:.4g} rad")
        print(f"  max |wheel torque| {w['max_abs_wheel_torque_Nm']:.4g} N m   effort "
              f"{w['control_effort_N2m2s']:.4g} N^2 m^2 s   slowest slip recovery {rec_text}")
    return EXIT_OK


def cmd_montecarlo(args) -> int:
    """The study, streamed to runs.csv chunk by chunk.

    Stopped after at least one chunk, it keeps what is done: the folder is put in place with
    scenario.toml, runs.csv (the completed chunks) and a summary.json with "complete": false,
    the counts and the worst completed run with its replay command, but without `worst/` and
    the figures: the worst run is not replayed, so that stopping is immediate (replay it with
    the printed command). Stopped means interrupted (SIGINT or SIGTERM: exit 130 or 143,
    summary.json "interrupted") or a run that a user error refuses, such as a sampled value
    out of range (exit 2 with the one-line error, recorded in summary.json "error"). A second
    Ctrl-C while that is saved is ignored. A signal that arrives as the complete folder is
    being renamed into place is raised once it is there: exit 130 or 143, saying that --out
    is complete.
    """
    from syntrack import montecarlo as mc
    from syntrack.scenario import Setup

    scenario, label = _load(args)
    setup = Setup.of(scenario, label)
    variations = [mc.parse_variation(v, scenario) for v in args.vary]
    master_seed = scenario.seed
    out = _checked_out(args, f"{scenario.name}-montecarlo")
    mc.check_first_run(setup, variations, master_seed)  # before anything is printed
    with StagedFolder(out, args.force) as stage:
        rows_path = stage.path / "runs.csv"
        progress = _StudyProgress(args.runs, setup.n_steps, quiet=args.quiet)
        try:
            (stage.path / "scenario.toml").write_text(scenario.to_toml())
            # run 0 alone, untimed: loads the compiled loop and checks its sampled values
            warm_up = stage.path / ".warm-up.csv"
            progress.start(scenario.name, warm_up=lambda: mc.run_study(
                setup, 1, master_seed, variations, warm_up))
            warm_up.unlink(missing_ok=True)
            try:
                mc.run_study(setup, args.runs, master_seed, variations, rows_path,
                             progress=progress.advance)
            except UserError as exc:  # a late run refused: keep the chunks before it
                with _signals_ignored():
                    progress.close()
                    return _keep_completed_runs(args, setup, variations, stage, master_seed,
                                                exc)
            elapsed = progress.close()
            summary, replay = _study_summary(args, setup, variations, rows_path, master_seed)
            (stage.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
            worst_setup = Setup.of(_load(args, replay)[0], label)
            write_run(worst_setup.simulate(), worst_setup.scenario, stage.path / "worst",
                      plots=not args.no_plots)
            if not args.no_plots:
                from syntrack.plotting import DISTRIBUTION_METRICS, save_distribution_figures

                # unrecovered_slips: which recovery times are censored (not recovered)
                shown = [*(column for column, _ in DISTRIBUTION_METRICS), "unrecovered_slips",
                         "diverged"]
                save_distribution_figures(mc.read_rows(rows_path, shown), stage.path,
                                          title=f"{scenario.name}: {args.runs} runs")
            stage.publish()
        except OSError as exc:
            raise _cannot_write(out, exc) from None
        except _INTERRUPTS as exc:
            with _signals_ignored():  # first: a second Ctrl-C must not lose the chunks
                progress.close()
                if stage.published:  # the signal came as the complete folder was renamed
                    raise
                return _keep_completed_runs(args, setup, variations, stage, master_seed, exc)
    if not args.quiet:
        _print_summary(summary, elapsed, out)
    return EXIT_OK


def _study_summary(args, setup, variations, rows_path: Path,
                   master_seed: int) -> tuple[dict, list[str]]:
    """summary.json from the written rows, with the command that replays the worst run; and
    the --set overrides of that replay."""
    from syntrack import montecarlo as mc

    summary = mc.summarize(rows_path, variations, args.runs)
    summary["seed"] = master_seed
    worst = summary["worst_run"]
    if worst is None:  # no run written
        return summary, []
    overrides = mc.replay_overrides(setup, variations,
                                    [worst["values"][v.key] for v in variations], worst["seed"])
    worst["replay"] = ["syntrack", "run", args.scenario,
                       *(["--no-disturbance"] if args.no_disturbance else []),
                       *[a for o in [*args.overrides, *overrides] for a in ("--set", o)]]
    return summary, overrides


def _keep_completed_runs(args, setup, variations, stage: StagedFolder, master_seed: int,
                         exc: BaseException) -> int:
    """Put the completed runs in place after an interruption or a user error (see
    cmd_montecarlo); the exit code. With no run completed, nothing is kept: an interruption
    says so, a user error is raised again."""
    error = isinstance(exc, UserError)
    name, code = ("error", EXIT_USAGE) if error else (_signal_name(exc), _exit_code(exc))
    rows_path = stage.path / "runs.csv"
    summary = None
    if rows_path.exists():
        summary, _ = _study_summary(args, setup, variations, rows_path, master_seed)
    if summary is None or summary["runs"] == 0:
        stage.discard()
        if error:
            raise exc
        print(f"syntrack montecarlo: interrupted by {name} before any run completed; nothing "
              f"was written to {stage.out}", file=sys.stderr)
        return code
    # what may be half-written
    for partial in ("worst", "distributions.png", "summary.json", ".warm-up.csv"):
        path = stage.path / partial
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    summary["error" if error else "interrupted"] = str(exc) if error else name
    summary["not_written"] = ["worst/", "distributions.png"]
    try:
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        stage.publish()
    except OSError as err:
        raise _cannot_write(stage.out, err) from None
    kept = (f"kept {summary['runs']:,} of {summary['runs_planned']:,} runs in {stage.out} "
            f"(runs.csv, summary.json with \"complete\": {json.dumps(summary['complete'])}; no "
            "worst/ or figures)")
    if error:
        print(f"error: {exc}; {kept}", file=sys.stderr)
    else:
        print(f"syntrack montecarlo: interrupted by {name}: {kept}", file=sys.stderr)
    return code


@contextmanager
def _signals_ignored():
    """Ignore SIGINT and SIGTERM for a moment (while completed work is being saved)."""
    held = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in held.items():
            signal.signal(s, handler)


def cmd_compare(args) -> int:
    from syntrack import compare

    names = compare.parse_controllers(args.controllers)
    if args.max_wheel_torque is not None:
        args.overrides = [*args.overrides, f"robot.max_wheel_torque_Nm={args.max_wheel_torque!r}"]
    scenario, label = _load(args)
    names = names or compare.default_controllers(scenario)
    out = _checked_out(args, f"{scenario.name}-compare")
    with StagedFolder(out, args.force) as stage:
        started = time.perf_counter()
        comparison = compare.run_comparison(scenario, label, names, args.runs)
        elapsed = time.perf_counter() - started
        limit = scenario.robot.max_wheel_torque_Nm
        title = f"{scenario.name}, wheel-torque limit {limit:g} N m"
        try:
            import pandas as pd

            (stage.path / "scenario.toml").write_text(scenario.to_toml())
            pd.DataFrame(comparison.table()).to_csv(stage.path / "comparison.csv", index=False)
            (stage.path / "comparison.md").write_text(compare.markdown(comparison, title))
            if not args.no_plots:
                from syntrack.plotting import save_comparison_figures

                save_comparison_figures(comparison.examples, stage.path, title=title)
        except OSError as exc:
            raise _cannot_write(out, exc) from None
        stage.publish()
    if not args.quiet:
        print(f"{title}: {len(names)} controllers x {args.runs} run(s) in {elapsed:.1f} s "
              f"-> {out}")
        print("\n".join(compare.summary_lines(comparison)))
    return EXIT_OK


def _duration(seconds: float) -> str:
    """A duration for people: 12 s, 3.4 min, 2.1 h, 5.3 days."""
    if not math.isfinite(seconds):
        return "an unknown time"
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 1.5 * size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.2g} s"


class _StudyProgress:
    """What a study prints on stderr while it runs (nothing with quiet).

    Before it starts: runs x steps = robot-steps. After the first (short) chunk: an estimate of
    the whole, said plainly when over LONG_STUDY_S with the number of runs that fit in an
    hour. Then a tqdm bar on a terminal, else a line (runs done, rate, ETA) at most every
    PROGRESS_INTERVAL_S. `clock` and `tty` are for tests.
    """

    def __init__(self, total_runs: int, n_steps: int, quiet: bool, stream=None,
                 clock=time.monotonic, tty: bool | None = None):
        self.total, self.n_steps, self.quiet = total_runs, n_steps, quiet
        self.stream = sys.stderr if stream is None else stream
        self.clock = clock
        self.tty = self.stream.isatty() if tty is None else tty
        self.done = 0
        self.bar = None
        self.started = self.last_line = self.clock()

    def _say(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def start(self, name: str, warm_up=None) -> None:
        """Print the size of the study, then run `warm_up` untimed (it loads the compiled
        loop, so that the first chunk times the simulation alone; not needed with quiet)."""
        if not self.quiet:
            self._say(f"{name}: {self.total:,} runs x {self.n_steps:,} steps = "
                      f"{self.total * self.n_steps:,} robot-steps")
            if warm_up is not None:  # after the line: a cold start compiles for a while
                warm_up()
        self.started = self.last_line = self.clock()

    def advance(self, n_runs: int) -> None:
        """Called after each chunk with the number of runs it completed."""
        first = self.done == 0
        self.done += n_runs
        if self.quiet:
            return
        now = self.clock()
        elapsed = now - self.started
        rate = self.done / elapsed if elapsed > 0 else math.inf
        remaining_s = (self.total - self.done) / rate
        if first and self.done < self.total:
            total_s = self.total / rate
            line = (f"first {self.done:,} runs in {_duration(elapsed)}: about "
                    f"{_duration(total_s)} for all {self.total:,}")
            if total_s > LONG_STUDY_S:
                fit = max(1, int(rate * LONG_STUDY_S))
                line += (f"; that is over an hour: use fewer runs (--runs {fit:,} takes about "
                         "an hour), or Ctrl-C keeps the completed runs")
            self._say(line)
            if self.tty:
                from tqdm import tqdm

                self.bar = tqdm(total=self.total, initial=self.done, unit="run",
                                file=self.stream, dynamic_ncols=True)
            self.last_line = now
            return
        if self.bar is not None:
            self.bar.update(n_runs)
        elif now - self.last_line >= PROGRESS_INTERVAL_S and self.done < self.total:
            self._say(f"  {self.done:,} of {self.total:,} runs ({100 * self.done / self.total:.0f}"
                      f" %), {rate:.4g} runs/s, ETA {_duration(remaining_s)}")
            self.last_line = now

    def close(self) -> float:
        """Close the bar; the seconds since the start."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        return self.clock() - self.started


def _cell(value) -> str:
    return f"{value:>10.4g}" if isinstance(value, (int, float)) else f"{value!s:>10}"


def _print_summary(summary: dict, elapsed: float, out: Path) -> None:
    m = summary["metrics"]
    print(f"{summary['runs']} runs in {elapsed:.1f} s -> {out}")
    print(f"  {'metric':<38} {'mean':>10} {'std':>10} {'p5':>10} {'p50':>10} {'p95':>10} "
          f"{'max':>10}")
    for name in ("steady.rmse_position_m", "steady.max_position_error_m",
                 "steady.rmse_heading_rad", "whole.max_abs_wheel_torque_Nm",
                 "whole.control_effort_N2m2s", "max_recovery_time_s"):
        st = m.get(name)
        if st is None:
            continue
        print(f"  {name:<38} " + " ".join(_cell(st.get(k, "-")) for k in
                                          ("mean", "std", "p5", "p50", "p95", "max")))
    n_runs = summary["runs"]
    d = summary["diverged"]
    print(f"  diverged: {d['count']} of {n_runs}" + (f" (seeds {d['seeds'][:5]}"
                                                    f"{' ...' if d['count'] > 5 else ''})"
                                                    if d["count"] else ""))
    if summary.get("unrecovered_slip_runs"):
        print(f"  runs with a slip not recovered from: {summary['unrecovered_slip_runs']}")
    print("  worst run: " + shlex.join(summary["worst_run"]["replay"]))


def _raise_terminated(signum, frame):
    raise Terminated()


@contextmanager
def _sigterm_raises():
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    with _sigterm_raises():
        try:
            args = parser.parse_args(argv)
            return args.handler(args)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except _INTERRUPTS as exc:
            published = getattr(exc, "published_out", None)  # see syntrack.outputs
            if published is not None:
                print(f"syntrack: interrupted by {_signal_name(exc)} as its results were put "
                      f"in place; {published} is complete", file=sys.stderr)
            else:
                print(f"syntrack: interrupted by {_signal_name(exc)}; nothing was written",
                      file=sys.stderr)
            return _exit_code(exc)


if __name__ == "__main__":
    sys.exit(main())
