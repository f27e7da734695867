"""`syntrack run`: one scenario, its metrics, time series and figures."""

from __future__ import annotations

import gc
import json
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from syntrack.cli.common import (
    EXIT_DIVERGED,
    EXIT_OK,
    add_command,
    add_output_options,
    add_scenario_options,
    checked_out,
    load_scenario,
    staged,
    writing,
)
from syntrack.cli.compiling import SIDE_COMPILE, compile_notice


def add_parsers(sub) -> None:
    run = add_command(sub, "run", cmd_run,
                      "simulate one scenario; write metrics, time series, figures",
                      """Simulate one scenario and write scenario.toml (resolved), metrics.json,
                      timeseries.csv and figures into --out.""")
    add_scenario_options(run)
    add_output_options(run)
    run.add_argument("--animate", nargs="?", const="auto", choices=("auto", "mp4", "gif"),
                     default=None, help="also write animation.mp4 (or .gif: without ffmpeg, or "
                     "--animate gif) into --out, as `syntrack animate` does with its defaults")


def write_run(result, scenario, out: Path, plots: bool) -> list[Path]:
    """Write scenario.toml, metrics.json, timeseries.csv and (optionally) figures into out."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "scenario.toml", out / "metrics.json", out / "timeseries.csv"]
    written[0].write_text(scenario.to_toml())
    metrics = {"scenario": scenario.name, "steady_from_s": scenario.metrics.steady_from_s,
               "transcendentals": result.transcendentals, **result.metrics.to_dict()}
    written[1].write_text(json.dumps(metrics, indent=2) + "\n")
    result.write_csv(written[2])
    if plots:
        from syntrack.plotting import save_figures, wheels_of
        from syntrack.plotting.profile import save_scenario_profile

        written += save_figures(result, out, title=scenario.name, wheels=wheels_of(scenario))
        written += save_scenario_profile(scenario, out)
    return written


@contextmanager
def collector_paused():
    """Python's cyclic garbage collector off inside, as it was after; yields `resume`, which
    turns it back on early (if it was on). The imports, numba's first call and matplotlib
    create some 200 000 long-lived objects, and the collector's passes over them cost ~0.1 s
    of a run (measured with gc.callbacks), while a run makes few reference cycles (its
    figures: a few megabytes, freed once the collector is on again)."""
    was_on = gc.isenabled()
    gc.disable()

    def resume() -> None:
        if was_on:
            gc.enable()

    try:
        yield resume
    finally:
        resume()


def cmd_run(args) -> int:
    with (collector_paused() as resume_collector,
          compile_notice("run", args.quiet, beside=SIDE_COMPILE) as compiled):
        return _run(args, resume_collector, compiled)


def _run(args, resume_collector, compiled) -> int:
    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)
    setup = Setup.of(scenario, label)
    out = checked_out(args, scenario)
    movie_format = None
    if args.animate is not None:  # refused before the run if it cannot be written
        from syntrack.animation.writer import resolve_format

        movie_format, note = resolve_format(None if args.animate == "auto" else args.animate,
                                            None)
        if note and not args.quiet:
            print(f"syntrack run --animate: {note}", file=sys.stderr)
    with staged(args, out) as stage:
        started, compiled_before_s = time.perf_counter(), compiled.seconds
        result = setup.simulate()
        compile_s = compiled.seconds - compiled_before_s  # a cold cache's: not the simulation's
        elapsed = time.perf_counter() - started - compile_s
        compiled.wait_beside()  # the CSV writers, compiled beside the loop on a cold cache
        with writing(out):
            write_run(result, scenario, stage.path, plots=not args.no_plots)
            if movie_format is not None:
                resume_collector()  # the movie draws thousands of frames: collect as it goes
                from syntrack.animation.movie import MovieOptions, make_movie
                from syntrack.animation.sources import from_result

                source = from_result(scenario, result, "run", stage.path / "animation")
                make_movie(source, stage.path / f"animation.{movie_format}", movie_format,
                           MovieOptions())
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
        compiled_text = f" (and {compile_s:.1f} s compiling, once)" if compile_s > 0 else ""
        print(f"{scenario.name}: {scenario.duration_s:g} s simulated in {elapsed * 1e3:.0f} ms"
              f"{compiled_text} -> {out}")
        print(f"  position RMSE   whole {w['rmse_position_m']:.4g} m   steady (t >= "
              f"{scenario.metrics.steady_from_s:g} s) {s['rmse_position_m']:.4g} m")
        print(f"  max position error (steady) {s['max_position_error_m']:.4g} m   heading RMSE "
              f"(steady) {s['rmse_heading_rad']:.4g} rad")
        print(f"  max |wheel torque| {w['max_abs_wheel_torque_Nm']:.4g} N m   effort "
              f"{w['control_effort_N2m2s']:.4g} N^2 m^2 s   slowest slip recovery {rec_text}")
    return EXIT_OK
