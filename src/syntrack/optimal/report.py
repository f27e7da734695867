"""What `syntrack bound` writes: bound.json (the optimum, the solver, the checks, the
controllers against it) and trajectory.csv (the optimum replayed, in timeseries.csv's
columns, those that apply)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from syntrack.csv_text import write_float_columns_csv
from syntrack.optimal.scenario_bound import CONSISTENCY_RTOL, Bound
from syntrack.optimal.slip_blind import LOOKAHEAD_S
from syntrack.results import REFERENCE_SIGNALS, SIGNALS
from syntrack.robot import P_HALF_TRACK, P_WHEEL_RADIUS

MEANING = ("a locally optimal, non-causal yardstick: the torques are chosen knowing the slips "
           "and the torque noise of this realisation in advance (the optimum moves before a "
           "slip), under the robot's torque and wheel-speed limits; IPOPT's local optimum "
           "from the best controller's trajectory, not a certified lower bound")
SLIP_BLIND_MEANING = ("the run cut at its slips, each segment solved as if no further slip came "
                      "(looking lookahead_s past its end) from where the simulator's plant "
                      "took the robot: no foresight of the slips, but of the torque noise; no "
                      "bound for a causal controller, the share of the gap that foresight of "
                      "the slips makes")
FORMULATION = ("min over the wheel torques held per control period of sum_{t_k >= steady_from_s}"
               " |p_r(t_k) - p(t_k)|^2 + weight * sum_k (tau_R^2 + tau_L^2) dt, subject to eq. 9 "
               "stepped by RK4 at dt_s (the true robot), the slips as pose jumps at their "
               "samples, the seed's torque noise as a known input, |tau| <= "
               "max_wheel_torque_Nm and |wheel speed| <= max_wheel_speed_rad_s; multiple "
               "shooting, IPOPT (MUMPS), exact Hessian")


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def summary(b: Bound, scenario) -> dict:
    """bound.json's content."""
    p, s = b.problem, b.solution
    tracking, effort = p.costs(b.replayed_states, s.torques)
    r, half_track = p.robot_row[P_WHEEL_RADIUS], p.robot_row[P_HALF_TRACK]
    v, omega = b.replayed_states[:, 3], b.replayed_states[:, 4]
    wheel_speed = np.maximum(np.abs(v + half_track * omega), np.abs(v - half_track * omega)) / r
    return {
        "scenario": scenario.name,
        "seed": scenario.seed,
        "steady_from_s": scenario.metrics.steady_from_s,
        "max_wheel_torque_Nm": _finite(p.max_wheel_torque_Nm),
        "max_wheel_speed_rad_s": _finite(p.max_wheel_speed_rad_s),
        "steady_rmse_m": b.steady_rmse_m,
        "meaning": MEANING,
        "formulation": FORMULATION,
        "regularisation_weight_m2_per_N2m2s": p.regularisation,
        "steady": b.steady,
        "whole": b.whole,
        "max_abs_wheel_speed_rad_s": float(wheel_speed.max()),
        "cost": {
            "solver_tracking_sum_m2": b.solver_tracking_m2,
            "replayed_tracking_sum_m2": b.replayed_tracking_m2,
            "replay_relative_difference": b.consistency,
            "replay_tolerance": CONSISTENCY_RTOL,
            "replay_consistent": b.consistent,
            "effort_N2m2s": effort,
            "objective_m2": p.objective(tracking, effort),
            "solver_objective_m2": s.objective_m2,
            "steady_samples": p.steady_count,
        },
        "solver": {
            "name": "IPOPT through CasADi, multiple shooting",
            "status": s.status,
            "success": s.success,
            "iterations": s.iterations,
            "tolerance": s.options["tol"],
            "options": s.options,
            "solve_s": s.solve_s,
            "build_s": s.build_s,
            "periods": p.n_periods,
        },
        "warm_start": b.warm.label,
        "controllers": [
            {"label": c.label, "kind": c.kind, "diverged": c.result.diverged,
             "steady_rmse_m": _finite(c.steady_rmse_m),
             "ratio_to_bound": _finite(c.steady_rmse_m / b.steady_rmse_m)}
            for c in b.controllers],
        "check_bound_below_every_controller": not b.beaten_by,
    }


def trajectory_columns(b: Bound) -> dict[str, np.ndarray]:
    """The optimum replayed, in SIGNALS order: time, state, reference, the applied torques
    (zero at the last sample, whose torques never act), the noise and the position error."""
    p, n = b.problem, b.problem.n_periods
    warm = b.warm.result
    held = np.vstack([b.solution.torques, np.zeros((1, 2))])
    noise = np.vstack([p.noise, np.zeros((1, 2))])
    columns = {"t_s": np.arange(n + 1) * p.dt_s}
    for i, name in enumerate(("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")):
        columns[name] = b.replayed_states[:, i]
    for name in REFERENCE_SIGNALS:
        columns[name] = np.asarray(warm[name], float)
    columns.update(tau_right_Nm=held[:, 0], tau_left_Nm=held[:, 1], d1_N=noise[:, 0],
                   d2_Nm=noise[:, 1], position_error_m=b.replayed_error_m)
    return {name: np.ascontiguousarray(columns[name], dtype=float)
            for name in SIGNALS if name in columns}


def recovery_markdown(table: dict, title: str) -> str:
    """recovery.json's table (recovery.recovery_table) as markdown."""
    def cell(value, digits=4):
        return "not recovered" if value is None else f"{value:.{digits}g}"

    best = table["minimum_ise"]
    lines = [f"# {title}: the recovery from one slip", "",
             f"A lateral jump of {table['jump_m']:.3g} m on a straight line at "
             f"{table['speed_m_s']:.3g} m/s (the scenario's mean reference speed), no torque "
             f"noise; ISE over the {table['horizon_s']:g} s after the jump, recovery time to "
             f"an error below {table['recovery_threshold_m']:g} m. The minimum-ISE and "
             "minimum-time rows are optima under the limits (IPOPT, local), causal: the robot "
             "is on the reference when the jump comes.", "",
             "| recovery | ISE [m^2 s] | x the minimum ISE | recovery time [s] |",
             "|---|---:|---:|---:|",
             f"| minimum ISE | {cell(best['ise_m2_s'])} | 1 | {cell(best['recovery_s'])} |",
             f"| minimum time | – | – | {cell(table['minimum_time_s'])} |"]
    for c in table["controllers"]:
        lines.append(f"| {c['label']} | {cell(c['ise_m2_s'])} | {c['ise_ratio']:.3g} | "
                     f"{cell(c['recovery_s'])} |")
    return "\n".join(lines) + "\n"


def blind_summary(blind, b: Bound) -> dict:
    """bound.json's "slip_blind" section, of a slip_blind.SlipBlindRun."""
    return {
        "meaning": SLIP_BLIND_MEANING,
        "steady_rmse_m": blind.steady_rmse_m,
        "steady": blind.steady,
        "solver_tracking_sum_m2": blind.solver_tracking_m2,
        "replayed_tracking_sum_m2": blind.replayed_tracking_m2,
        "replay_relative_difference": blind.consistency,
        "lookahead_s": LOOKAHEAD_S,
        "solve_s": blind.blind.solve_s,
        "segments": [{"first_sample": s[0], "last_sample": s[1], "status": s[2],
                      "success": s[3], "iterations": s[4]} for s in blind.blind.segments],
        "controllers": [{"label": c.label, "steady_rmse_m": _finite(c.steady_rmse_m),
                         "ratio": _finite(c.steady_rmse_m / blind.steady_rmse_m)}
                        for c in b.controllers],
    }


def write_bound(b: Bound, scenario, folder: Path, recovery: dict | None = None,
                blind=None) -> list[Path]:
    """Write scenario.toml, bound.json and trajectory.csv into folder, recovery.json and
    recovery.md when a recovery table is given, and bound.json's "slip_blind" section when a
    slip-blind run (slip_blind.SlipBlindRun) is."""
    written = [folder / "scenario.toml", folder / "bound.json", folder / "trajectory.csv"]
    written[0].write_text(scenario.to_toml())
    content = summary(b, scenario)
    if blind is not None:
        content["slip_blind"] = blind_summary(blind, b)
    written[1].write_text(json.dumps(content, indent=2) + "\n")
    write_float_columns_csv(written[2], trajectory_columns(b))
    if recovery is not None:
        written += [folder / "recovery.json", folder / "recovery.md"]
        written[3].write_text(json.dumps(recovery, indent=2) + "\n")
        written[4].write_text(recovery_markdown(recovery, scenario.name))
    return written
