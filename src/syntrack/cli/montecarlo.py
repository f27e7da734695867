"""`syntrack montecarlo`: N runs with sampled parameters, streamed; stopped, it keeps what is
done."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import sys
from pathlib import Path

from syntrack import probe
from syntrack.campaign.executor import ClusterFailure, SchedulerLost
from syntrack.cli import run as run_command
from syntrack.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    EXIT_USAGE,
    INTERRUPTS,
    add_command,
    add_executor_options,
    add_output_options,
    add_scenario_options,
    cannot_write,
    checked_out,
    entered,
    exit_code,
    invoked,
    load_scenario,
    out_of,
    overlay_arguments,
    positive_int,
    signal_name,
    signals_ignored,
    writing,
)
from syntrack.cli.compiling import compile_notice
from syntrack.cli.progress import ALLOWED_STUDY_S, LONG_STUDY_S, StudyProgress
from syntrack.counts import counted
from syntrack.errors import UserError
from syntrack.outputs import StagedFolder


def add_parsers(sub) -> None:
    mc = add_command(sub, "montecarlo", cmd_montecarlo,
                     "N runs with sampled parameters: robustness study",
                     """Simulate N runs of a scenario, run i with a seed derived from --seed and i
                     and with the --vary parameters sampled, and write runs.csv, summary.json,
                     distribution plots and the worst run. Interrupted (Ctrl-C, SIGTERM), or stopped
                     by a run whose sampled values are refused or by a lost --scheduler, it keeps
                     the completed runs: runs.csv and a summary.json that says "complete":
                     false.""")
    add_scenario_options(mc)
    mc.add_argument("--runs", type=positive_int, required=True, help="number of runs N")
    mc.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                    help="sample a parameter per run, repeatable: robot.mass_kg=uniform:-20%%,"
                    "+20%%, robot.chassis_inertia_kgm2=normal:10%%, initial.x_m=uniform:-1,1")
    mc.add_argument("--record-sample", type=positive_int, default=None, metavar="K",
                    help="keep K runs' trajectories (evenly spaced run indices, every 0.05 s) "
                    "in samples.csv, drawn as a fan in fan.png and by `syntrack animate`")
    mc.add_argument("--allow-long", action="store_true",
                    help=f"run a study estimated to take more than {ALLOWED_STUDY_S / 3600:g} h "
                    "(refused without it). Before it starts, a short probe of its first steps "
                    "is timed here and the estimate printed (with --quiet only when over "
                    f"{LONG_STUDY_S / 3600:g} h)")
    where = add_executor_options(mc, "the study, one Parquet shard per chunk in OUT/shards/,")
    where.add_argument("--chunk-runs", type=positive_int, default=None, metavar="K",
                       help="runs per task with --workers/--scheduler (default: about 2e7 "
                       "robot-steps, at least 1024 runs)")
    where.add_argument("--resume", action="store_true",
                       help="continue the interrupted study in --out (same scenario and "
                       "options): only its chunks without a complete shard are run")
    add_output_options(mc, "-montecarlo")


def cmd_montecarlo(args) -> int:
    """The study, streamed to runs.csv chunk by chunk.

    Stopped after at least one chunk, it keeps what is done: the folder is put in place with
    scenario.toml, runs.csv (the completed chunks) and a summary.json with "complete": false,
    the counts and the worst completed run with its replay command, but without `worst/` and
    the figures: the worst run is not replayed, so that stopping is immediate (replay it with
    the printed command). Stopped means interrupted (SIGINT or SIGTERM: exit 130 or 143,
    summary.json "interrupted") or a run that a user error refuses, such as a sampled value
    out of range (exit 2 with the one-line error, recorded in summary.json "error"), or a
    chunk that Dask gave up on because the workers running it died (WorkerDied), or a lost
    scheduler (SchedulerLost: exit 1 the same way, and `--resume` on a running scheduler
    continues the study). A second
    Ctrl-C while that is saved is ignored. A signal that arrives as the complete folder is
    being renamed into place is raised once it is there: exit 130 or 143, saying that --out
    is complete. Before any folder is made, a probe of the study's first steps is timed
    (syntrack.probe) and the estimate printed (StudyProgress.estimate): a study estimated
    over ALLOWED_STUDY_S is refused there without --allow-long.
    """
    with compile_notice("montecarlo", args.quiet):  # a cold cache compiles: said first
        return _montecarlo(args)


def _montecarlo(args) -> int:
    from syntrack.montecarlo.packing import check_first_run
    from syntrack.montecarlo.sampling import parse_variation
    from syntrack.montecarlo.study import check_runs, run_study, sampled_runs, simulate_probe
    from syntrack.montecarlo.summary import read_rows
    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)
    setup = Setup.of(scenario, label)
    variations = [parse_variation(v, scenario) for v in args.vary]
    master_seed = scenario.seed
    sampled = (sampled_runs(args.runs, args.record_sample)
               if args.record_sample is not None else None)
    sharded = args.workers is not None or args.scheduler is not None or args.resume
    if args.chunk_runs is not None and not sharded:
        raise UserError("--chunk-runs: only with --workers, --scheduler or --resume (in this "
                        "process the chunks are sized by their time)")
    check_runs(args.runs, variations)
    if sharded:
        from syntrack.campaign import chunks, executor, study

        runner = executor.executor(args.workers, args.scheduler)
        executor.require_extra(dask=not isinstance(runner, executor.InProcess))
        spec = chunks.StudySpec(scenario.model_dump(), label, tuple(variations), master_seed,
                                args.runs)
    resumed = 0
    if args.resume:
        out = _resumable(args, scenario)
        chunk_runs = study.resumed_chunk_runs(out, spec, args.chunk_runs)
        done = study.complete_chunks(out, chunks.plan(args.runs, chunk_runs), variations)
        resumed = sum(chunk.runs for chunk in done)
    else:
        out = checked_out(args, scenario, "-montecarlo")
        chunk_runs = args.chunk_runs
    check_first_run(setup, variations, master_seed)  # before anything is printed
    setup.transcendentals_used()  # "poly" where the lanes would not run: refused now too
    progress = StudyProgress(args.runs - resumed, setup.n_steps, quiet=args.quiet,
                             planned_runs=args.runs)
    if resumed and not args.quiet:
        print(f"resuming {out}: {resumed:,} of {counted(args.runs, 'run', fmt=',')} done",
              file=sys.stderr)
    progress.announce(scenario.name)
    if progress.total > 0:  # timed before any folder is made: a refused study leaves none
        robots = probe.probe_robots(setup, progress.total)
        rate = probe.measure(lambda steps: simulate_probe(setup, variations, master_seed,
                                                          robots, steps),
                             robots, setup.n_steps)
        progress.estimate(scenario.name, rate, args.allow_long,
                          "on this machine, not on the scheduler's workers"
                          if args.scheduler is not None else "here")
    # a local cluster starts in the background from here (campaign.executor.Dask)
    with StagedFolder(out, args.force or args.resume, invoked(args),
                      _an_old_study if args.resume else None) as stage, \
            entered(runner if sharded else None):
        rows_path = stage.path / "runs.csv"
        warm_up = stage.path / ".warm-up.csv"
        try:
            (stage.path / "scenario.toml").write_text(scenario.to_toml())
            if sharded:
                if args.resume:
                    study.copy_shards(out, stage.path, done)
                # run 0 alone while the workers start: the worst run replays here
                run_study(setup, 1, master_seed, variations, warm_up)
                warm_up.unlink()
            progress.start()
            try:
                if sharded:
                    study.run(spec, stage.path, runner, setup.n_steps, chunk_runs=chunk_runs,
                              progress=progress.advance)
                    study.write_rows(stage.path, spec, rows_path)
                else:
                    run_study(setup, args.runs, master_seed, variations, rows_path,
                              progress=progress.advance)
            except (UserError, ClusterFailure) as exc:  # a late run refused, a task given up
                # or the scheduler lost: keep the chunks completed before it
                with signals_ignored():
                    progress.close()
                    if sharded:
                        study.write_rows(stage.path, spec, rows_path)
                    return _keep_completed_runs(args, setup, variations, stage, master_seed,
                                                exc)
            elapsed = progress.close()
            summary, replay = _study_summary(args, setup, variations, rows_path, master_seed)
            (stage.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
            worst_setup = Setup.of(load_scenario(args, replay)[0], label)
            worst_result = worst_setup.simulate()
            run_command.write_run(worst_result, worst_setup.scenario, stage.path / "worst",
                                  plots=not args.no_plots)
            if sampled is not None:
                _write_samples(args, setup, variations, master_seed, sampled, worst_result,
                               stage.path, title=f"{scenario.name}: {counted(args.runs, 'run')}")
            if not args.no_plots:
                from syntrack.plotting import DISTRIBUTION_METRICS, save_distribution_figures

                # unrecovered_slips: which recovery times are censored (not recovered)
                shown = [*(column for column, _ in DISTRIBUTION_METRICS), "unrecovered_slips",
                         "diverged"]
                save_distribution_figures(read_rows(rows_path, shown), stage.path,
                                          title=scenario.name)  # it counts the runs
            stage.publish()
        except OSError as exc:
            raise cannot_write(out, exc) from None
        except INTERRUPTS as exc:
            with signals_ignored():  # first: a second Ctrl-C must not lose the chunks
                progress.close()
                if stage.published:  # the signal came as the complete folder was renamed
                    raise
                if sharded:
                    study.write_rows(stage.path, spec, rows_path)
                return _keep_completed_runs(args, setup, variations, stage, master_seed, exc)
    if not args.quiet:
        _print_summary(summary, elapsed, out)
    return EXIT_OK


def _resumable(args, scenario) -> Path:
    """--out of --resume: an interrupted study's folder, of this scenario, that --force could
    replace (the resumed study replaces it as a whole)."""
    from syntrack.outputs import replace_refusal

    out = out_of(args, scenario, "-montecarlo")
    if not (out / "scenario.toml").is_file():
        raise UserError(f"--resume: {out} is not a study's output folder (give its --out)")
    refusal = replace_refusal(out)
    if refusal is not None and not _an_old_study(out):
        raise UserError(f"--resume {out}: {refusal}")
    if (out / "scenario.toml").read_text() != scenario.to_toml():
        raise UserError(f"--resume {out}: its scenario.toml is not this command's scenario; "
                        "give the same scenario, --set and --seed")
    return out


_OLD_STUDY_FILE = re.compile(r"scenario\.toml|runs\.csv|summary\.json|shards|shards/study\.json|"
                             r"shards/runs-\d{10}-\d{10}\.parquet(\.partial)?")


def _an_old_study(out: Path) -> bool:
    """Whether `out` is an interrupted study written before manifests: no manifest, and only
    the files such a study leaves (its chunks must not be lost to a `rm -r`)."""
    from syntrack.outputs import MANIFEST

    if (out / MANIFEST).exists() or not (out / "shards").is_dir():
        return False
    return all(_OLD_STUDY_FILE.fullmatch(p.relative_to(out).as_posix()) and not p.is_symlink()
               for p in out.rglob("*"))


def _write_samples(args, setup, variations, master_seed: int, sampled: list[int],
                   worst_result, folder: Path, title: str) -> None:
    """samples.csv of the --record-sample runs and, with figures, fan.png."""
    from syntrack.montecarlo.study import record_samples

    record_samples(setup, variations, master_seed, sampled, folder / "samples.csv")
    if not args.no_plots:
        from syntrack.animation.fan import save_fan_figure
        from syntrack.animation.sources import Track, read_fan

        worst = Track.of("worst run", worst_result.signals, worst_result.slip_times_s)
        save_fan_figure(read_fan(folder / "samples.csv"), worst, folder / "fan.png",
                        title=f"{title}, {len(sampled)} sampled")


def _study_summary(args, setup, variations, rows_path: Path,
                   master_seed: int) -> tuple[dict, list[str]]:
    """summary.json from the written rows, with the command that replays the worst run; and
    the --set overrides of that replay."""
    from syntrack.montecarlo.packing import replay_overrides
    from syntrack.montecarlo.summary import summarize

    summary = summarize(rows_path, variations, args.runs)
    summary["seed"] = master_seed
    # what every run computed with: --vary changes nothing lanes.covered_robots looks at
    summary["transcendentals"] = setup.transcendentals_used()
    worst = summary["worst_run"]
    if worst is None:  # no run written
        return summary, []
    overrides = replay_overrides(setup, variations,
                                 [worst["values"][v.key] for v in variations], worst["seed"])
    worst["replay"] = ["syntrack", "run", args.scenario, *overlay_arguments(args),
                       *(["--no-disturbance"] if args.no_disturbance else []),
                       *[a for o in [*args.overrides, *overrides] for a in ("--set", o)]]
    return summary, overrides


def _keep_completed_runs(args, setup, variations, stage: StagedFolder, master_seed: int,
                         exc: BaseException) -> int:
    """Put the completed runs in place after an interruption, a user error, a chunk given up
    or a lost scheduler (see cmd_montecarlo); the exit code. With no run completed, nothing
    is kept: an interruption says so, an error is raised again."""
    error = isinstance(exc, UserError | ClusterFailure)
    if error:
        name, code = "error", EXIT_USAGE if isinstance(exc, UserError) else EXIT_FAILED
    else:
        name, code = signal_name(exc), exit_code(exc)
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
    for partial in ("worst", "distributions.png", "summary.json", ".warm-up.csv", "samples.csv",
                    "fan.png"):
        path = stage.path / partial
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    summary["error" if error else "interrupted"] = str(exc) if error else name
    summary["not_written"] = ["worst/", "distributions.png"]
    if args.record_sample is not None:
        summary["not_written"] += ["samples.csv", "fan.png"]
    with writing(stage.out):
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        stage.publish()
    kept = (f"kept {summary['runs']:,} of {counted(summary['runs_planned'], 'run', fmt=',')} in "
            f"{stage.out} "
            f"(runs.csv, summary.json with \"complete\": {json.dumps(summary['complete'])}; no "
            "worst/ or figures)")
    if isinstance(exc, SchedulerLost):
        kept += "; the same command with --resume continues it"
    if error:
        print(f"error: {exc}; {kept}", file=sys.stderr)
    else:
        print(f"syntrack montecarlo: interrupted by {name}: {kept}", file=sys.stderr)
    return code


def _cell(value) -> str:
    return f"{value:>10.4g}" if isinstance(value, (int, float)) else f"{value!s:>10}"


def _print_summary(summary: dict, elapsed: float, out: Path) -> None:
    m = summary["metrics"]
    print(f"{counted(summary['runs'], 'run')} in {elapsed:.1f} s -> {out}")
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
