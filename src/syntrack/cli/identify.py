"""`syntrack identify`: the robot's model from its logs (syntrack.identify), written as a
scenario fragment with a report; or, with --excitation, a scenario to record such logs.

The fits run on numpy's and scipy's LAPACK and BLAS (least squares, Savitzky-Golay, the
output-error fit), whose OpenBLAS kernels are picked by CPU: their last bits, and then an
output-error fit's iterates, differ between machines. So the command runs in a process whose
numpy is held to the same arithmetic on every x86-64 CPU (tuning.cma_process's
`portable_numpy_env`: OpenBLAS's Prescott kernels on one thread, numpy's SIMD dispatch off);
started elsewhere, it starts itself again there and relays its output and exit code.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

from syntrack.cli.common import EXIT_OK, add_command, positive_float, positive_int, staged
from syntrack.errors import UserError
from syntrack.outputs import check_out
from syntrack.ros.interface import TOPICS, WHEEL_JOINTS, WHEEL_ORDER

IDENTIFIED = "identified.toml"


def add_parsers(sub) -> None:
    p = add_command(sub, "identify", cmd_identify,
                    "identify the robot's model from its logs; write identified.toml",
                    """Estimate the robot's eq. 9 model from logs (syntrack run folders, CSV
                    files with --columns, rosbag2/MCAP bags with --bag) and write into --out:
                    identified.toml (a scenario fragment: [robot] and [controller.model]),
                    report.md, report.json (estimates with their block-bootstrap uncertainty,
                    skids rejected, held-out prediction errors) and fit.png. With
                    --excitation SCENARIO: write a scenario whose reference excites what
                    identification needs. See docs/identification.md.""")
    p.add_argument("logs", nargs="*", type=Path, metavar="LOG",
                   help="a `syntrack run` output folder, a rosbag2 bag's folder (as --bag), "
                   "or a CSV file (with --columns)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out folder as a whole (refused without it), "
                   "if it holds only files that its manifest.json says syntrack wrote")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--no-plots", action="store_true", help="write no fit.png")
    p.add_argument("--columns", type=Path, metavar="MAP.toml", default=None,
                   help="the column map of every CSV LOG: which column holds which signal")
    p.add_argument("--bag", type=Path, action="append", default=[], metavar="BAG",
                   help="a rosbag2/MCAP bag to identify from (repeatable; the ros extra)")
    for key, what in (("odom", "the bags' nav_msgs/Odometry: v and omega"),
                      ("effort", "the bags' wheel effort commands (Float64MultiArray)"),
                      ("control", "syntrack's controller's commands: where a bag has them, "
                       "its torques in place of the efforts"),
                      ("joint_states", "the bags' sensor_msgs/JointState: the wheels, if "
                       "there")):
        p.add_argument(f"--{key.replace('_', '-')}-topic", dest=f"{key}_topic", default=None,
                       metavar="NAME", help=f"{what} (default {TOPICS[key]})")
    p.add_argument("--wheel-joints", type=_pair, default=None, metavar="LEFT,RIGHT",
                   help="the wheel joints' names in the bags' joint states (default "
                   f"{','.join(WHEEL_JOINTS)})")
    p.add_argument("--wheel-order", type=_pair, default=None, metavar="FIRST,SECOND",
                   help="the order of the two efforts in a command: left,right or right,left "
                   f"(default {','.join(WHEEL_ORDER)})")
    p.add_argument("--held-out", type=Path, action="append", default=[], metavar="LOG",
                   help="a log to predict, not fitted (repeatable; default: the last 20 %% of "
                   "each LOG is held out)")
    p.add_argument("--prior", default=None, metavar="SCENARIO",
                   help="the prior robot: a scenario's controller model (default: the first "
                   "run folder's scenario.toml, else the paper's robot)")
    p.add_argument("--friction", choices=("none", "viscous", "coulomb", "both"),
                   default="none", help="wheel friction to fit (default none)")
    p.add_argument("--window-s", type=positive_float, default=0.05, metavar="S",
                   help="the Savitzky-Golay window [s] (default 0.05)")
    p.add_argument("--skid-threshold", type=positive_float, default=None, metavar="M_S",
                   help="rim-speed residual [m/s] above which a sample is a skid (default: "
                   "automatic, 6 robust standard deviations, at least 0.02)")
    p.add_argument("--draws", type=positive_int, default=200,
                   help="bootstrap draws (default 200)")
    p.add_argument("--excitation", default=None, metavar="SCENARIO",
                   help="write a scenario whose reference excites the robot for "
                   "identification, instead of identifying")


def _pair(text: str) -> tuple[str, str]:
    """An argparse type: two comma-separated names."""
    parts = tuple(part.strip() for part in text.split(","))
    if len(parts) != 2 or not all(parts):
        raise argparse.ArgumentTypeError(f"expected two names separated by a comma, got {text!r}")
    return parts


def _bag_topics(args) -> dict:
    """The BagTopics fields given on the command line (ros.bag_log's defaults for the rest)."""
    given = {"odom": args.odom_topic, "effort": args.effort_topic,
             "control": args.control_topic, "joint_states": args.joint_states_topic,
             "wheel_joints": args.wheel_joints, "wheel_order": args.wheel_order}
    return {k: v for k, v in given.items() if v is not None}


def _prior(args, read: list):
    from syntrack.robot import RobotParams

    if args.prior is not None:
        import tomllib

        from syntrack import scenario as sc
        from syntrack.identify.readers import robot_of_scenario

        scenario, label = sc.load(args.prior)
        return (robot_of_scenario(tomllib.loads(scenario.to_toml()), label),
                f"--prior {args.prior} (its controller model)")
    for r in read:
        if r.prior is not None:
            return r.prior, f"{r.log.source}/scenario.toml (its controller model)"
    return RobotParams(), "the paper's robot (no scenario with the logs; --prior gives one)"


def _read(args):
    from syntrack.identify.readers import read_bag_log, read_log

    topics = _bag_topics(args)
    read = [read_log(path, args.columns, topics) for path in args.logs]
    read += [read_bag_log(path, topics) for path in args.bag]
    held = [read_log(path, args.columns, topics) for path in args.held_out]
    return read, held


def _excitation(args) -> int:
    out = check_out(args.out, args.force)
    from syntrack.identify.excitation import write_excitation_scenario
    with staged(args, out) as stage:
        written = write_excitation_scenario(args.excitation, stage.path)
        stage.publish()
    if not args.quiet:
        print(f"excitation scenario -> {out / Path(written).name}")
    return EXIT_OK


def in_portable_numpy() -> bool:
    """Whether this process's numpy runs the same arithmetic on every x86-64 CPU (its
    environment holds portable_numpy_env's settings, which numpy reads at import)."""
    from syntrack.tuning.cma_process import portable_numpy_env

    return all(os.environ.get(k) == v for k, v in portable_numpy_env().items())


def _rerun_portable(args) -> int:
    """The same command in a process held to portable numpy; its output relayed."""
    from syntrack.tuning.cma_process import portable_numpy_env

    argv = shlex.split(args.invoked)[1:]
    done = subprocess.run([sys.executable, "-m", "syntrack", *argv], capture_output=True,
                          text=True, env={**os.environ, **portable_numpy_env()}, check=False)
    sys.stdout.write(done.stdout)
    sys.stderr.write(done.stderr)
    return done.returncode


def cmd_identify(args) -> int:
    if not in_portable_numpy():
        return _rerun_portable(args)
    if args.excitation is not None:
        if args.logs or args.bag:
            raise UserError("identify --excitation SCENARIO takes no LOG and no --bag")
        return _excitation(args)
    if not args.logs and not args.bag:
        raise UserError("identify: give at least one LOG (a run folder or a CSV file) or --bag")
    from syntrack.identify.fields import field_notes, fragment_toml
    from syntrack.identify.pipeline import Options, identify
    from syntrack.identify.report import report_data, report_markdown

    out = check_out(args.out, args.force)
    started = time.perf_counter()
    read, held = _read(args)
    prior, prior_source = _prior(args, read)
    options = Options(window_s=args.window_s, friction=args.friction,
                      skid_threshold_m_s=args.skid_threshold, draws=args.draws)
    result = identify([r.log for r in read], prior, prior_source, [h.log for h in held],
                      options)
    data = report_data(result)
    values = {name.removeprefix("controller.model."): f["value"]
              for name, f in data["fields"].items()}
    flags = {name.removeprefix("controller.model."): f["identified"]
             for name, f in data["fields"].items()}
    header = (f"identified by `syntrack identify` from {', '.join(result.sources)}\n"
              f"prior: {prior_source}\n"
              "a scenario fragment: apply it with --overlay (or --set each key); the "
              "uncertainties are in report.json")
    with staged(args, out) as stage:
        (stage.path / IDENTIFIED).write_text(
            fragment_toml(values, flags, field_notes(result.rolling_identified), header))
        (stage.path / "report.json").write_text(json.dumps(data, indent=1) + "\n")
        (stage.path / "report.md").write_text(report_markdown(data))
        if not args.no_plots:
            from syntrack.identify.figure import save_fit_figure

            save_fit_figure(result, stage.path / "fit.png")
        stage.publish()
    if not args.quiet:
        _summary(data, out, time.perf_counter() - started)
    return EXIT_OK


def _summary(data: dict, out: Path, elapsed_s: float) -> None:
    print(f"identified from {len(data['sources'])} log(s) in {elapsed_s:.1f} s -> {out}")
    for name, c in data["combinations"].items():
        print(f"  {name:22s} {c['value']:.5g} ± {c['std']:.2g}   (prior {c['prior']:.5g})")
    s = data["samples"]
    print(f"  skids rejected: {s['rejected_as_skids']} of {s['checked_for_skids']} samples")
    p = data["prediction"].get("2s", {})
    if p and p["prior"]["v_rms_m_s"] is not None:
        print(f"  2 s open-loop RMS, prior -> identified: v {p['prior']['v_rms_m_s']:.3g} -> "
              f"{p['identified']['v_rms_m_s']:.3g} m/s, omega "
              f"{p['prior']['omega_rms_rad_s']:.3g} -> {p['identified']['omega_rms_rad_s']:.3g}"
              " rad/s")
    if not all(f["identified"] for k, f in data["fields"].items()
               if k.endswith(("wheel_radius_m", "half_track_m"))):
        print("  no wheel speeds in the logs: R and l fixed at the prior", file=sys.stderr)
