"""`syntrack compare`: controllers side by side on one scenario."""

from __future__ import annotations

import time
from pathlib import Path

from syntrack.cli.common import (
    EXIT_OK,
    add_command,
    add_executor_options,
    add_output_options,
    add_scenario_options,
    executor_and_out,
    load_scenario,
    positive_float,
    positive_int,
    staged,
    writing,
)
from syntrack.cli.compiling import compile_notice
from syntrack.cli.tune import TUNING_DESTS, add_tuning_options, command_line, progress_printer
from syntrack.counts import counted
from syntrack.errors import UserError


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


def add_parsers(sub) -> None:
    cmp = add_command(sub, "compare", cmd_compare, "controllers side by side on one scenario",
                      """Run each controller on the same scenario, seeds and torque budget; write
                      comparison.csv, comparison.md and overlaid figures, and print the table.""")
    add_scenario_options(cmp)
    cmp.add_argument("--controllers", default=None, metavar="A,B,...",
                     help=_CompareHelp())
    cmp.add_argument("--runs", type=positive_int, default=None,
                     help="seeds per controller (default 1; not with --tune)")
    cmp.add_argument("--gain", action="append", default=None, metavar="KIND.NAME=VALUE",
                     help="one gain of one compared controller (repeatable; not with --tune), "
                     "e.g. cascade-nmpc.horizon_s=1.5; the others keep their defaults")
    cmp.add_argument("--max-wheel-torque", type=positive_float, default=None, metavar="NM",
                     help="the same per-wheel torque limit [N m] for every controller")
    cmp.add_argument("--bound", type=Path, default=None, metavar="DIR",
                     help="a `syntrack bound` output folder made for this scenario and seed: "
                     "one run per controller on its realisation, and a column with each "
                     "controller's steady RMSE over the optimum's (not with --tune)")
    cmp.add_argument("--tune", action="store_true",
                     help="tune each torque controller first (the options below, as `syntrack "
                     "tune`), then compare the tuned ones on the same held-out runs")
    add_tuning_options(cmp.add_argument_group("with --tune"))
    add_executor_options(cmp, "each controller's runs (with --tune: each generation), in "
                         "slices,")
    add_output_options(cmp, "-compare (with --tune: -compare-tuned; --max-wheel-torque "
                       "counts as a --set)")


def _write_table(folder, scenario, rows: list[dict], markdown: str,
                 compute: dict | None = None, yardstick=None) -> None:
    """scenario.toml, comparison.csv (one row per controller) and comparison.md; and where
    a kind stepped from Python ran, compute.json (its solve times, compare.COMPUTE_KEYS);
    with --bound, ratio_to_bound.json (compare_bound.ratios_content)."""
    import json

    import pandas as pd

    if yardstick is not None:
        from syntrack.compare_bound import RATIOS_FILE, ratios_content

        (folder / RATIOS_FILE).write_text(json.dumps(
            ratios_content(rows, yardstick, scenario.name), indent=2) + "\n")

    (folder / "scenario.toml").write_text(scenario.to_toml())
    pd.DataFrame(rows).to_csv(folder / "comparison.csv", index=False)
    (folder / "comparison.md").write_text(markdown)
    if compute:
        from syntrack.compare import PYTHON_STEPPED

        (folder / "compute.json").write_text(json.dumps(
            {name: {**times, "runs_in": PYTHON_STEPPED} for name, times in compute.items()},
            indent=2) + "\n")


def cmd_compare(args) -> int:
    with compile_notice("compare", args.quiet):  # a cold cache compiles: said first
        return _compare(args)


def _compare(args) -> int:
    from syntrack import compare

    names = compare.parse_controllers(args.controllers)
    if args.max_wheel_torque is not None:
        args.overrides = [*args.overrides, f"robot.max_wheel_torque_Nm={args.max_wheel_torque!r}"]
    if args.tune:
        if args.runs is not None:
            raise UserError("compare --tune: --runs is not used (the tuned controllers are "
                            "compared on --holdout runs)")
        if args.gain:
            raise UserError("compare --tune: --gain is not used (every gain is tuned)")
        if args.bound is not None:
            raise UserError("compare --tune: --bound is not used (the tuned controllers are "
                            "compared on held-out runs, the bound on one realisation)")
        return cmd_compare_tuned(args, names)
    given = [f"--{d.replace('_', '-')}" for d, default in TUNING_DESTS.items()
             if getattr(args, d) != default]
    if given:
        raise UserError(f"compare: {given[0]} needs --tune")
    args.runs = 1 if args.runs is None else args.runs
    scenario, label = load_scenario(args)
    names = names or compare.default_controllers(scenario)
    gains = compare.parse_gains(args.gain, names)
    yardstick = None
    if args.bound is not None:
        from syntrack.compare_bound import read_yardstick

        yardstick = read_yardstick(args.bound, scenario)
    runner, out = executor_and_out(args, scenario, "-compare")
    with staged(args, out, runner) as stage:
        started = time.perf_counter()
        comparison = compare.run_comparison(scenario, label, names, args.runs, runner, gains,
                                            yardstick)
        elapsed = time.perf_counter() - started
        title = compare.title(scenario)
        with writing(out):
            _write_table(stage.path, scenario, comparison.table(),
                         compare.markdown(comparison, title), comparison.compute, yardstick)
            if not args.no_plots:
                from syntrack.plotting import save_comparison_figures

                save_comparison_figures(comparison.examples, stage.path, title=title,
                                        steady_from_s=scenario.metrics.steady_from_s)
        stage.publish()
    if not args.quiet:
        print(f"{title}: {counted(len(names), 'controller')} x {counted(args.runs, 'run')} in "
              f"{elapsed:.1f} s "
              f"-> {out}")
        print("\n".join(compare.summary_lines(comparison)))
    return EXIT_OK


def cmd_compare_tuned(args, names: list[str] | None) -> int:
    """compare --tune: every torque controller tuned alike, then held out together."""
    from syntrack import compare
    from syntrack.cli.tune import tune_request
    from syntrack.tuning.report import write_all

    scenario, label = load_scenario(args)
    names = compare.tunable(scenario, names or compare.default_controllers(scenario))
    if not names:
        raise UserError("compare --tune: no controller that applies torques to tune")
    runner, out = executor_and_out(args, scenario, "-compare-tuned")
    command = command_line(args, "compare") + " --tune"
    progress = _named_progress(args.quiet)
    with staged(args, out, runner) as stage:
        started = time.perf_counter()
        comparison = compare.run_tuned_comparison(scenario, label, names, tune_request(args),
                                                  progress, executor=runner)
        elapsed = time.perf_counter() - started
        title = compare.title(scenario)
        with writing(out):
            _write_table(stage.path, scenario, comparison.table(),
                         compare.tuned_markdown(comparison, title))
            for name in names:
                folder = stage.path / name
                folder.mkdir()
                write_all(comparison.tunes[name], folder, command, plots=not args.no_plots)
        stage.publish()
    if not args.quiet:
        print(f"{title}: {counted(len(names), 'controller')} tuned in {elapsed:.1f} s -> {out}")
        for row in comparison.table():
            print(f"  {row['controller']:<24} held-out p95 {row['initial.p95']:.4g} -> "
                  f"{row['tuned.p95']:.4g} (certified {row['tuned.certified_bound']})")
    return EXIT_OK


def _named_progress(quiet: bool):
    """progress(name, row): one line per generation, prefixed with the controller."""
    if quiet:
        return None
    printers = {}

    def progress(name: str, row: dict) -> None:
        printers.setdefault(name, progress_printer(False, f"{name}: "))(row)

    return progress
