"""`syntrack tune`: robust gain tuning by CMA-ES over batches of simulations."""

from __future__ import annotations

import shlex
import sys

from syntrack.campaign.executor import SchedulerLost
from syntrack.cli.common import (
    EXIT_FAILED,
    EXIT_INFEASIBLE,
    EXIT_OK,
    INTERRUPTS,
    add_command,
    add_executor_options,
    add_output_options,
    add_scenario_options,
    executor_and_out,
    exit_code,
    integer_at_least,
    load_scenario,
    positive_int,
    scenario_arguments,
    signal_name,
    staged,
    writing,
)
from syntrack.cli.progress import duration_text
from syntrack.counts import counted

STATS = ("mean", "p50", "p95", "max")  # tuning.objective.STATS (not imported at start-up)
TUNING_DESTS = {"objective": "steady.rmse_position_m", "stat": "p95", "constraints": [],
                "varies": [], "runs_per_candidate": 32, "generations": 60, "candidates": None,
                "holdout": 1000}  # the options add_tuning_options adds, with their defaults


def add_tuning_options(p) -> None:
    """The options `tune` and `compare --tune` share."""
    p.add_argument("--objective", default=TUNING_DESTS["objective"], metavar="METRIC",
                   help="metric to minimise, a metrics.json name (default "
                   "steady.rmse_position_m)")
    p.add_argument("--stat", default=TUNING_DESTS["stat"], choices=STATS,
                   help="statistic of the metric over a candidate's runs (default p95)")
    p.add_argument("--constraint", dest="constraints", action="append", default=[],
                   metavar="METRIC<=BOUND", help="required in every run, repeatable, e.g. "
                   "steady.max_abs_wheel_torque_Nm<=10")
    p.add_argument("--vary", dest="varies", action="append", default=[], metavar="KEY=SPEC",
                   help="sampled per run as in montecarlo, e.g. robot.mass_kg=uniform:-20%%,"
                   "+20%%")
    p.add_argument("--runs-per-candidate", type=positive_int,
                   default=TUNING_DESTS["runs_per_candidate"], metavar="N",
                   help="runs (seeds and samples) per candidate, common to a generation "
                   "(default 32)")
    p.add_argument("--generations", type=positive_int, default=TUNING_DESTS["generations"],
                   metavar="N",
                   help="at most this many CMA-ES generations (default 60)")
    p.add_argument("--candidates", type=integer_at_least(2), default=None, metavar="N",
                   help="candidates per generation (default pycma's 4 + 3 ln(gains))")
    p.add_argument("--holdout", type=positive_int, default=TUNING_DESTS["holdout"], metavar="N",
                   help="fresh held-out runs comparing the initial and tuned gains "
                   "(default 1000)")


def add_parsers(sub) -> None:
    p = add_command(sub, "tune", cmd_tune,
                    "tune a controller's gains by CMA-ES over batches of runs",
                    """Tune the scenario's controller gains with CMA-ES on a statistic of a metric
                    over runs with common random numbers; check initial against tuned on held-out
                    runs (and on each --check scenario); write tuned.toml, history.csv,
                    candidates.csv, convergence.png, report.md, report.json. Exit 4 when no
                    candidate meets the constraints: the best goes to best-infeasible.toml, not
                    tuned.toml, and the first lines say which constraint it missed, by how much.""")
    add_scenario_options(p)
    p.add_argument("--gains", default=None, metavar="A,B,...",
                   help="gains to tune (default: all of the controller's gains)")
    p.add_argument("--range", dest="ranges", action="append", default=[],
                   metavar="GAIN=LOW,HIGH", help="search range of a gain, inside the "
                   "registry's (repeatable; default: the registry's, an unbounded side start "
                   "x/÷ 30)")
    add_tuning_options(p)
    p.add_argument("--vary-from", default=None, metavar="DIR/report.json",
                   help="also vary, per run, each controller.model field that `syntrack "
                   "identify` identified: normal about its value with its std, truncated to "
                   "the field's valid range (with --overlay DIR/identified.toml for the "
                   "identified robot)")
    p.add_argument("--check", dest="checks", action="append", default=[],
                   metavar="'SCENARIO [--set KEY=VALUE ...]'",
                   help="repeat the held-out runs on this scenario (a built-in name or a TOML "
                   "file, with its own --set overrides, quoted as one argument; the tune's "
                   "--set, --seed and --no-disturbance do not apply to it) for the initial and "
                   "the tuned gains, side by side in the report; repeatable")
    add_executor_options(p, "each generation's candidates x runs, in slices,")
    add_output_options(p, "-tune")


def tune_request(args, gains: str | None = None, ranges: tuple = ()):
    from syntrack.tuning.pipeline import TuneRequest

    return TuneRequest(gains=gains, ranges=tuple(ranges), metric=args.objective,
                       stat=args.stat, constraints=tuple(args.constraints),
                       varies=tuple(args.varies), runs_per_candidate=args.runs_per_candidate,
                       generations=args.generations, candidates=args.candidates,
                       holdout=args.holdout, checks=tuple(getattr(args, "checks", ())),
                       vary_from=getattr(args, "vary_from", None))


def command_line(args, name: str = "tune") -> str:
    """The command as given, rebuilt from the parsed options (for the report)."""
    words = ["syntrack", name, *scenario_arguments(args)]
    for flag, value in (("--controllers", getattr(args, "controllers", None)),
                        ("--gains", getattr(args, "gains", None)),
                        ("--vary-from", getattr(args, "vary_from", None)),
                        ("--objective", args.objective), ("--stat", args.stat)):
        if value is not None:
            words += [flag, value]
    for flag, values in (("--range", getattr(args, "ranges", [])),
                         ("--constraint", args.constraints), ("--vary", args.varies),
                         ("--check", getattr(args, "checks", []))):
        for value in values:
            words += [flag, value]
    words += ["--runs-per-candidate", str(args.runs_per_candidate),
              "--generations", str(args.generations), "--holdout", str(args.holdout)]
    if args.candidates is not None:
        words += ["--candidates", str(args.candidates)]
    return shlex.join(words)


def progress_printer(quiet: bool, prefix: str = ""):
    """One line a generation on stderr, numbered from 0 as history.csv and convergence.png."""
    if quiet:
        return None

    def show(row: dict) -> None:
        print(f"{prefix}generation {row['generation']}: best {row['best']:.4g}, median "
              f"{row['median']:.4g}, sigma {row['sigma']:.3g} ({row['feasible']} feasible)",
              file=sys.stderr, flush=True)

    return show


def header_lines(prepared) -> list[str]:
    """What the tune will do, before it starts: the gains and their ranges, the objective,
    the constraints, the batch of each generation, the hold-out."""
    from syntrack.tuning.search import popsize_default

    p, r = prepared, prepared.request
    n_candidates = r.candidates or popsize_default(len(p.space.gains))
    constraints = ", ".join(c.text for c in p.objective.constraints) or "none"
    lines = [f"syntrack tune {p.scenario.name}: {p.space.kind}, "
             f"{counted(len(p.space.gains), 'gain')} in their search ranges"]
    lines += [f"  {g.name} in [{g.low:.4g}, {g.high:.4g}]{' ' + g.unit if g.unit else ''} "
              f"({g.scale} scale), from {g.start:.4g}" for g in p.space.gains]
    lines += [f"  objective: {p.objective.stat} of {p.objective.metric} over a candidate's runs;"
              f" constraints: {constraints}",
              f"  {counted(n_candidates, 'candidate')} x {counted(r.runs_per_candidate, 'run')} "
              f"per generation, at most {counted(r.generations, 'generation')} (numbered from 0,"
              " as in history.csv)"]
    lines += [f"  varied per run: {v.text}" for v in p.variations]
    lines += [f"  note: {note}" for note in p.notes]
    checks = f", and on each of {counted(len(p.checks), '--check scenario')}" if p.checks else ""
    lines.append(f"  then held out: {counted(r.holdout, 'fresh run')} (seed {p.scenario.seed}) "
                 f"for the initial and the tuned gains{checks}")
    return lines


def holdout_announcer(quiet: bool, holdout: int):
    """holding_out(estimate_s) of pipeline.tune: one line on stderr as the held-out runs
    start, with how long they should take at the search's rate."""
    if quiet:
        return None

    def holding_out(estimate_s: float | None) -> None:
        about = ("" if estimate_s is None else
                 f", about {duration_text(estimate_s)} at the search's rate")
        print(f"held-out runs: {counted(holdout, 'run')} for each gain set{about}",
              file=sys.stderr, flush=True)

    return holding_out


def cmd_tune(args) -> int:
    from syntrack.tuning import pipeline, report, verdict

    scenario, label = load_scenario(args)
    prepared = pipeline.prepare(scenario, label, tune_request(args, args.gains, args.ranges))
    runner, out = executor_and_out(args, scenario, "-tune")
    command = command_line(args)
    if not args.quiet:
        print("\n".join(header_lines(prepared)), file=sys.stderr, flush=True)
    with staged(args, out, runner) as stage:
        # a lost scheduler stops the search as Ctrl-C does; the rest then runs here
        tuned = pipeline.tune(prepared, progress_printer(args.quiet),
                              (*INTERRUPTS, SchedulerLost), runner,
                              holdout_announcer(args.quiet, args.holdout))
        with writing(out):
            report.write_all(tuned, stage.path, command, plots=not args.no_plots)
        stage.publish()
    s, h = tuned.search, tuned.held_out
    if isinstance(s.interrupted, SchedulerLost):
        print(f"error: {s.interrupted} after {counted(len(s.history), 'generation')}; the best "
              f"so far is in {out} (its final choice and held-out runs ran in this process)",
              file=sys.stderr)
        return EXIT_FAILED
    if getattr(runner, "lost", False) and s.interrupted is None:
        print(f"note: {runner.lost_error} after the search; its final choice, held-out runs "
              "and checks ran in this process (the same results)", file=sys.stderr)
    if s.interrupted is not None:
        print(f"syntrack tune: interrupted by {signal_name(s.interrupted)} after "
              f"{counted(len(s.history), 'generation')}; the best so far is in {out}",
              file=sys.stderr)
        return exit_code(s.interrupted)
    first = verdict.headline(tuned)
    code = EXIT_OK if tuned.feasible else EXIT_INFEASIBLE
    if args.quiet and code == EXIT_OK:
        return code
    for line in first:
        print(line)
    stat, metric = prepared.objective.stat, prepared.objective.metric
    label = verdict.gains_label(tuned)
    print(f"{scenario.name}: {counted(len(s.history), 'generation')} ({s.stop_reason}) in "
          f"{s.search_s:.1f} s -> {out}")
    print(f"  {label}: " + ", ".join(f"{k} = {v:.4g}" for k, v in s.tuned.gains.items()))
    print(f"  held out ({counted(h.runs, 'run')}): {stat} {metric} "
          f"{h.summaries['initial'][stat]:.4g} -> {h.summaries['tuned'][stat]:.4g}")
    for text, c in tuned.checks.items():
        i, t = c.summaries["initial"], c.summaries["tuned"]
        print(f"  --check {text} ({counted(c.runs, 'run')}): {stat} {metric} {i[stat]:.4g} -> "
              f"{t[stat]:.4g}, diverged {i['diverged']} -> {t['diverged']}")
    if tuned.feasible:
        print(f"  {h.certificates['tuned'].sentence()}")
    return code
