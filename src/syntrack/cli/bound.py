"""`syntrack bound`: a scenario's clairvoyant optimum under the robot's limits (the optimal
extra: CasADi and IPOPT), against every torque controller on the same realisation."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from syntrack.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    add_command,
    add_scenario_options,
    checked_out,
    load_scenario,
    positive_float,
    positive_int,
    staged,
    writing,
)
from syntrack.cli.compiling import compile_notice
from syntrack.errors import UserError
from syntrack.optimal import DEFAULT_MAX_ITERATIONS, DEFAULT_REGULARISATION, DEFAULT_TOLERANCE


def add_parsers(sub) -> None:
    p = add_command(sub, "bound", cmd_bound,
                    "the clairvoyant optimum of a scenario's run (the optimal extra)",
                    """Solve the scenario's run as an optimal-control problem (CasADi, IPOPT):
                    the wheel torques that minimise the steady position error, knowing the
                    slips and the torque noise in advance, under the torque and wheel-speed
                    limits; check it against every torque controller on the same realisation
                    and replay it through the simulator's plant. Writes scenario.toml,
                    bound.json and trajectory.csv into --out. A locally optimal, non-causal
                    yardstick, not a certified lower bound.""")
    add_scenario_options(p)
    p.add_argument("--tol", type=positive_float, default=DEFAULT_TOLERANCE,
                   help="IPOPT's convergence tolerance (default %(default)g)")
    p.add_argument("--max-iter", type=positive_int, default=DEFAULT_MAX_ITERATIONS,
                   help="IPOPT's iteration limit (default %(default)d)")
    p.add_argument("--regularisation", type=float,
                   default=DEFAULT_REGULARISATION, metavar="WEIGHT",
                   help="the effort's weight in the objective, m^2 per N^2 m^2 s (default "
                   "%(default)g)")
    p.add_argument("--slip-blind", action="store_true",
                   help="also solve the run cut at its slips, each segment as if no further "
                   "slip came (the optimum without foresight of the slips): in bound.json")
    p.add_argument("--recovery", action="store_true",
                   help="also bound the recovery from one slip alone (minimum ISE, minimum "
                   "time) against each controller's: recovery.json, recovery.md")
    p.add_argument("--recovery-horizon", type=positive_float, default=None, metavar="S",
                   help="with --recovery: the ISE's window after the jump [s] (default 4)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default runs/NAME-bound, NAME as `syntrack run` makes "
                   "it)")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out folder as a whole (only one syntrack wrote)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")


def failed(scenario, why: str) -> int:
    """Say why the solve is no valid yardstick (one line) and that nothing was written."""
    print(f"syntrack bound: {scenario.name}: {why}; nothing was written", file=sys.stderr)
    return EXIT_FAILED


def blind_failure(blind) -> str | None:
    """Why a slip-blind solve is not valid (one line), or None."""
    from syntrack.optimal.scenario_bound import CONSISTENCY_RTOL

    failed = [s for s in blind.blind.segments if not s[3]]
    if failed:
        return (f"the slip-blind segment from sample {failed[0][0]} did not converge "
                f"({failed[0][2]})")
    if blind.consistency > CONSISTENCY_RTOL:
        return (f"the slip-blind replay differs from its solutions by {blind.consistency:.2g} "
                f"relative, over {CONSISTENCY_RTOL:g}")
    return None


def cmd_bound(args) -> int:
    from syntrack.casadi_plant import import_casadi
    from syntrack.optimal import EXTRA_MISSING

    casadi = import_casadi(EXTRA_MISSING)  # the extra first: one line, exit 2, before any work
    with compile_notice("bound", args.quiet):
        return _bound(args, casadi)


def _bound(args, casadi) -> int:
    from syntrack.optimal.report import write_bound
    from syntrack.optimal.scenario_bound import bound

    if not (math.isfinite(args.regularisation) and args.regularisation >= 0):
        raise UserError(f"bound: --regularisation: expected a finite number >= 0, got "
                        f"{args.regularisation!r}")
    if args.recovery_horizon is not None and not args.recovery:
        raise UserError("bound: --recovery-horizon needs --recovery")
    scenario, label = load_scenario(args)
    if args.recovery:
        from syntrack.optimal.recovery import check_recovery

        check_recovery(scenario, label)
    out = checked_out(args, scenario, "-bound")
    with staged(args, out) as stage:
        b = bound(casadi, scenario, label, args.regularisation, args.tol, args.max_iter)
        failure = b.failure()
        if failure is not None:
            return failed(scenario, failure)
        blind = None
        if args.slip_blind:
            from syntrack.models import INTEGRATORS
            from syntrack.optimal.scenario_bound import slip_blind

            blind = slip_blind(casadi, b, INTEGRATORS[scenario.integrator], args.tol,
                               args.max_iter)
            failure = blind_failure(blind)
            if failure is not None:
                return failed(scenario, failure)
        recovery = None
        if args.recovery:
            from syntrack.optimal.recovery import (
                DEFAULT_HORIZON_S,
                recovery_failure,
                recovery_table,
            )
            from syntrack.optimal.scenario_bound import controller_scenarios

            recovery = recovery_table(
                casadi, scenario, label,
                {name: s for name, _, s in controller_scenarios(scenario, label)},
                args.recovery_horizon or DEFAULT_HORIZON_S, args.regularisation, args.tol,
                args.max_iter)
            failure = recovery_failure(recovery)
            if failure is not None:
                return failed(scenario, failure)
        with writing(out):
            write_bound(b, scenario, stage.path, recovery, blind)
        stage.publish()
    if not args.quiet:
        s = b.solution
        print(f"{scenario.name}: optimum steady RMSE {b.steady_rmse_m:.4g} m (IPOPT "
              f"{s.status}, tol {args.tol:g}, {s.iterations} iterations, {s.solve_s:.1f} s "
              f"solving) -> {out}")
        print(f"  replayed through the simulator's plant: steady sum {b.replayed_tracking_m2:.9g}"
              f" m^2 against the solver's {b.solver_tracking_m2:.9g} m^2 "
              f"({b.consistency:.1e} relative)")
        for c in sorted(b.controllers, key=lambda c: c.steady_rmse_m):
            print(f"  {c.label:<28} steady RMSE {c.steady_rmse_m:.4g} m  "
                  f"({c.steady_rmse_m / b.steady_rmse_m:.2f}x the optimum)")
        if blind is not None:
            print(f"  slip-blind optimum (no foresight of the slips): steady RMSE "
                  f"{blind.steady_rmse_m:.4g} m, {len(blind.blind.segments)} segments, "
                  f"{blind.blind.solve_s:.1f} s solving")
            for c in b.controllers:
                if c.steady_rmse_m < blind.steady_rmse_m:
                    print(f"  note: {c.label} is below the slip-blind optimum (it is no bound)")
        if recovery is not None:
            from syntrack.optimal.report import recovery_markdown

            print("\n".join(recovery_markdown(recovery, scenario.name).splitlines()[4:]))
        print("  a locally optimal, non-causal yardstick (it sees the slips coming), not a "
              "certified lower bound")
    return EXIT_OK
