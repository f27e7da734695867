"""`syntrack export-c` (syntrack_config.h for the C library) and `syntrack export-vectors`
(golden vectors from the numba kernels, for the C library's tests)."""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
from pathlib import Path

from syntrack.cli.common import (
    EXIT_OK,
    add_command,
    add_scenario_options,
    cannot_write,
    load_scenario,
    scenario_arguments,
)
from syntrack.deploy.reference_table import MAX_TABLE_BYTES, TABLE_HEADER
from syntrack.errors import UserError

CONFIG_HEADER = "syntrack_config.h"


def add_parsers(sub) -> None:
    c = add_command(sub, "export-c", cmd_export_c, "write syntrack_config.h for the C library",
                    """Write syntrack_config.h: a syn_config_t initialiser with the scenario's
                    controller, gains, model, shaping and torque limit (docs/deploy.md). A scenario
                    with [sensor] or [actuator] settings (the estimate, a delay, the motor, a
                    wheel-speed limit: not in the C library) or without a torque limit is refused
                    unless the flag below says so.""")
    _add_scenario_and_target(c, "folder to write syntrack_config.h in",
                             "replace an existing syntrack_config.h")
    c.add_argument("--controller-only", action="store_true",
                   help="export the controller without the scenario's [sensor] and [actuator] "
                   "stages, which the C library does not have (a note on stderr names them)")
    c.add_argument("--allow-unlimited-torque", action="store_true",
                   help="export robot.max_wheel_torque_Nm = inf as INFINITY (no torque limit)")
    c.add_argument("--reference-table", action=argparse.BooleanOptionalAction, default=None,
                   help="also write syntrack_reference.h, the reference sampled at the control "
                   "rate (syntrack_table.h's lookup; docs/paths.md); default: for a path "
                   "reference only")
    c.add_argument("--max-table-bytes", type=_count, default=MAX_TABLE_BYTES,
                   help="refuse a reference table larger than this in a double build (default "
                   f"{MAX_TABLE_BYTES}: 256 KiB, room beside a firmware in a microcontroller's "
                   "flash)")

    v = add_command(sub, "export-vectors", cmd_export_vectors,
                    "write golden vectors for the C library's tests",
                    """Simulate the scenario and write, for the control steps kept, the controller's
                    inputs, memory and outputs from the numba kernels (c/tests/runner.c replays
                    them).""")
    _add_scenario_and_target(v, "the file to write", "replace an existing file")
    v.add_argument("--head", type=_count, default=40,
                   help="the first steps kept, all of them (default 40)")
    v.add_argument("--pairs", type=_count, default=30,
                   help="pairs of consecutive steps kept over the rest of the run (default 30)")


def _add_scenario_and_target(p, out_help: str, force_help: str) -> None:
    """The scenario options, then --out (required) and --force for what the command writes."""
    add_scenario_options(p)
    p.add_argument("--out", type=Path, required=True, help=out_help)
    p.add_argument("--force", action="store_true", help=force_help)


def _count(text: str) -> int:
    from syntrack.cli.common import integer_at_least

    return integer_at_least(0)(text)


def _write(path: Path, text: str, force: bool) -> None:
    """Write text to path whole (a temporary file renamed into place), refusing to replace an
    existing file without force."""
    if path.exists() and not force:
        raise UserError(f"--out {path}: exists; --force replaces it")
    if path.is_dir():
        raise UserError(f"--out {path}: is a folder")
    if not path.parent.is_dir():
        raise UserError(f"--out {path}: the folder {path.parent} does not exist")
    partial = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        partial.write_text(text)
        os.replace(partial, path)
    except OSError as exc:
        partial.unlink(missing_ok=True)
        raise cannot_write(path, exc) from None


def _setup(args):
    from syntrack.scenario import Setup

    scenario, label = load_scenario(args)
    return Setup.of(scenario, label)


def cmd_export_c(args) -> int:
    from syntrack.cli.common import version
    from syntrack.deploy.config import not_in_c_library
    from syntrack.deploy.header import config_header

    if args.out.exists() and not args.out.is_dir():
        raise UserError(f"--out {args.out}: is not a folder")
    setup = _setup(args)
    left_out = not_in_c_library(setup.scenario)
    if left_out and not args.controller_only:
        raise UserError(f"{', '.join(left_out)}: the C library has no such stage (it is the "
                        "controller, shaping and the torque limit); --controller-only exports "
                        "the controller without it")
    unlimited = math.isinf(setup.plant.robot.max_wheel_torque_Nm)
    if unlimited and setup.controller.produces_torque and not args.allow_unlimited_torque:
        raise UserError("robot.max_wheel_torque_Nm = inf: the exported controller would "
                        "command any torque; set the motors' limit (--set "
                        "robot.max_wheel_torque_Nm=10), or --allow-unlimited-torque")
    table = _reference_table(setup, args)
    text = config_header(setup, args.scenario, version())
    args.out.mkdir(parents=True, exist_ok=True)
    _write(args.out / CONFIG_HEADER, text, args.force)
    if table is not None:
        from syntrack.deploy.reference_table import describe, table_header

        source = f"{args.scenario} (scenario {setup.scenario.name!r})"
        _write(args.out / TABLE_HEADER, table_header(table, source, version()), args.force)
        print(f"note: {describe(table)}", file=sys.stderr)
    if left_out:
        print(f"note: {CONFIG_HEADER} leaves out {', '.join(left_out)} (--controller-only: "
              "not in the C library)", file=sys.stderr)
    return EXIT_OK


def _reference_table(setup, args):
    """The scenario's sampled reference (deploy/reference_table.py) when it is to be written,
    refused above --max-table-bytes; None when it is not written."""
    from syntrack.deploy.reference_table import table_of
    from syntrack.paths.reference import PathReference

    wanted = args.reference_table
    if wanted is None:
        wanted = isinstance(setup.reference, PathReference)
    if not wanted:
        return None
    table = table_of(setup.reference, float(setup.scenario.dt_s), int(setup.n_steps))
    size = table.size_bytes("double")
    if size > args.max_table_bytes:
        what = {"loop": "the first lap and one steady lap", "rest": "the path to its end",
                "stop": "the run"}[table.end]
        raise UserError(f"{TABLE_HEADER}: {size} bytes ({table.n_samples} samples of {what} "
                        f"at dt_s = {table.dt_s:g} s) is over --max-table-bytes "
                        f"{args.max_table_bytes}; the table is at the control rate, so only a "
                        "shorter run, path or lap makes it smaller (or raise the limit)")
    return table


def cmd_export_vectors(args) -> int:
    from syntrack.deploy.vectors import vectors_text

    setup = _setup(args)
    command = shlex.join(["syntrack", "export-vectors", *scenario_arguments(args),
                          "--head", str(args.head), "--pairs", str(args.pairs)])
    text = vectors_text(setup, Path(args.scenario).stem, command, args.head, args.pairs)
    _write(args.out, text, args.force)
    return EXIT_OK
