"""Identification from end to end: logs in, an `Identification` out (what report.py, the
fragment and the figure are written from). The steps, each its own module:

1. signals.prepare: interval terms, smoothed (Savitzky-Golay);
2. rolling.fit_rolling: R and l, skids rejected;
3. excitation_check: refuse data too poor to identify from;
4. dynamics: the four combinations, the environment's constants, optional friction;
5. bootstrap: the uncertainty of everything, by blocks over time;
6. output_error: the cross-check;
7. prediction: open-loop errors on held-out data, prior against identified.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from syntrack.errors import UserError
from syntrack.identify import bootstrap, dynamics, rolling
from syntrack.identify.excitation_check import check_excitation, excitation
from syntrack.identify.fields import (
    FROM_DYNAMICS,
    FROM_ROLLING,
    combined_friction,
    friction_fields,
    identified_robot,
    robot_fields,
)
from syntrack.identify.output_error import output_error_fit
from syntrack.identify.prediction import WheelFriction, prediction_errors
from syntrack.identify.signals import Series, prepare
from syntrack.robot import RobotParams
from syntrack.robot_log import RobotLog

HORIZONS_S = (0.5, 2.0)
HELD_OUT_FRACTION = 0.2  # of each log's end, held out when no --held-out log is given


@dataclass(frozen=True)
class Options:
    """window_s: the Savitzky-Golay window [s]; friction: dynamics.FRICTIONS; skid threshold
    [m/s] (None: automatic, rolling.py); the bootstrap's draws and block length [s]."""

    window_s: float = 0.05
    friction: str = "none"
    skid_threshold_m_s: float | None = None
    draws: int = bootstrap.DEFAULT_DRAWS
    block_s: float = bootstrap.DEFAULT_BLOCK_S
    instruments: bool = True


@dataclass(frozen=True)
class Identification:
    """Everything identification found. estimates / stds: {quantity: value} (quantities: R,
    l, the combinations, the v channel's R m_c d, the environment, friction, the fields);
    robot: the identified RobotParams (its wheel friction too, where fitted); prior: the
    prior; predictions: {horizon: {model: errors}}; samples: counts; fit_series /
    held_series: what was fitted and predicted; coefficients / frictions: {model: its forward
    coefficients / its prediction.WheelFriction or None}, what the predictions simulated."""

    prior: RobotParams
    prior_source: str
    robot: RobotParams
    rolling_identified: bool
    estimates: dict
    stds: dict
    output_error: dict | None
    predictions: dict
    held_out: str
    samples: dict
    excitation: dict
    options: Options
    sources: list
    fit_series: list = field(repr=False)
    held_series: list = field(repr=False)
    held_oks: list = field(repr=False)
    coefficients: dict = field(repr=False)
    frictions: dict = field(repr=False)


def split_log(log: RobotLog, fraction: float) -> tuple[RobotLog, RobotLog]:
    """(the first 1 - fraction of `log`, the rest), one sample shared."""
    cut = int(round(log.n_samples * (1.0 - fraction)))
    names = ("t_s", "tau_right_Nm", "tau_left_Nm", "v_m_s", "omega_rad_s",
             "omega_wheel_right_rad_s", "omega_wheel_left_rad_s", "phi_right_rad",
             "phi_left_rad")

    def part(sl, label):
        return RobotLog(f"{log.source} ({label})", **{
            n: None if getattr(log, n) is None else getattr(log, n)[sl] for n in names})

    return part(slice(0, cut + 1), "fitted part"), part(slice(cut, None), "held-out end")


def _interval_ok(series: Series, sample_ok: np.ndarray) -> np.ndarray:
    return series.interval_ok & sample_ok[:-1] & sample_ok[1:]


def _refit_factory(prior: RobotParams, fit_rolling: bool, friction: str, geometry):
    def refit(summed: dict) -> dict:
        radius, half = (rolling.geometry_of(summed["rolling"]) if fit_rolling else geometry)
        est = dynamics.estimate_of(dynamics.solve(summed["v"]), dynamics.solve(summed["w"]),
                                   friction)
        values = {"wheel_radius_m": radius, "half_track_m": half, **est.combinations(),
                  **est.environment(radius, half)}
        values.update({k: v for k, v in vars(est).items()
                       if k.startswith(("viscous", "coulomb")) and v is not None})
        fields = robot_fields(prior, radius, half, est.combinations())
        values.update({name: fields[name] for name in FROM_DYNAMICS})
        return values

    return refit


def identify(logs: list, prior: RobotParams, prior_source: str,
             held_out: list | None = None, options: Options = Options()) -> Identification:
    """Identify the robot from `logs` (RobotLog), predictions on `held_out` (RobotLog; None:
    the last HELD_OUT_FRACTION of each log, then not fitted)."""
    if held_out:
        fit_logs, held_logs = list(logs), list(held_out)
        held_text = f"the held-out log(s) {', '.join(h.source for h in held_out)}, not fitted"
    else:
        pairs = [split_log(log, HELD_OUT_FRACTION) for log in logs]
        fit_logs, held_logs = [p[0] for p in pairs], [p[1] for p in pairs]
        held_text = (f"the last {HELD_OUT_FRACTION:.0%} of each log, not fitted (give "
                     "--held-out LOG to fit every log whole)")
    if options.friction not in dynamics.FRICTIONS:
        raise UserError(f"--friction {options.friction}: expected one of "
                        f"{', '.join(dynamics.FRICTIONS)}")
    series = [prepare(log, options.window_s) for log in fit_logs]
    if options.friction != "none" and not all(s.has_wheels for s in series):
        raise UserError(f"--friction {options.friction}: needs wheel speeds in every log")
    roll = rolling.fit_rolling(series, prior.wheel_radius_m, prior.half_track_m,
                               options.skid_threshold_m_s)
    oks = [_interval_ok(s, m) for s, m in zip(series, roll.sample_ok, strict=True)]
    ch_v, ch_w = dynamics.channels(options.friction)
    lags = [2 * s.half_window + 1 if options.instruments else 0 for s in series]
    parts = list(zip(series, oks, lags, strict=True))
    stats_v = [dynamics.channel_stats(s, ch_v, ok, g) for s, ok, g in parts]
    stats_w = [dynamics.channel_stats(s, ch_w, ok, g) for s, ok, g in parts]
    sum_v, sum_w = sum(x.sum(axis=0) for x in stats_v), sum(x.sum(axis=0) for x in stats_w)
    sources = ", ".join(log.source for log in logs)
    pooled = {name: np.concatenate([s.terms[name][ok] for s, ok in zip(series, oks, strict=True)])
              for name in ("v_omega_m_rad_s2", "tau_v_Nm", "tau_omega_Nm")}
    pooled["omega_rad_s"] = np.concatenate([s.rolling["omega_rad_s"][:-1][ok]
                                            for s, ok in zip(series, oks, strict=True)])
    measures = excitation(pooled)
    check_excitation(measures, {"v": dynamics.condition(sum_v),
                                "omega": dynamics.condition(sum_w)}, sources)
    refit = _refit_factory(prior, roll.identified, options.friction,
                           (roll.wheel_radius_m, roll.half_track_m))
    summed = {"v": sum_v, "w": sum_w,
              "rolling": sum((st.sum(axis=0) for st in roll.stats), np.zeros(4))}
    estimates = refit(summed)
    if not roll.identified:
        estimates["wheel_radius_m"], estimates["half_track_m"] = (roll.wheel_radius_m,
                                                                  roll.half_track_m)
    blocks = bootstrap.cut_blocks(
        {"v": stats_v, "w": stats_w, "rolling": [st[:-1] for st in roll.stats]},
        [s.dt_s for s in series], options.block_s)
    draws = bootstrap.resampled(blocks, refit, options.draws)
    stds = bootstrap.spread(draws, estimates)
    friction, friction_stds = combined_friction(estimates, stds, draws)
    estimates.update(friction)
    stds.update(friction_stds)
    if not roll.identified:
        for name in FROM_ROLLING:
            stds[name] = None
    robot = identified_robot(prior, {**robot_fields(prior, estimates["wheel_radius_m"],
                                                    estimates["half_track_m"],
                                                    {k: estimates[k]
                                                     for k in dynamics.COMBINATIONS}),
                                     **friction_fields(estimates)})
    est = dynamics.estimate_of(dynamics.solve(sum_v), dynamics.solve(sum_w), options.friction)
    cross = output_error_fit(est, series, oks, WheelFriction.of_robot(robot))
    output = None if cross is None else cross.combinations()
    held_series = [prepare(log, options.window_s) for log in held_logs]
    held_roll = rolling.fit_rolling(held_series, estimates["wheel_radius_m"],
                                    estimates["half_track_m"], roll.skid_threshold_m_s)
    held_oks = [s.interval_ok & m[:-1] & m[1:]
                for s, m in zip(held_series, held_roll.sample_ok, strict=True)]
    environment = {k: estimates[k] for k in dynamics.ENVIRONMENT}
    models = {"prior": (prior, environment), "identified": (robot, environment),
              "identified_without_environment": (robot, None)}
    coefficients, frictions = {}, {}
    for name, (model, env) in models.items():
        implied = dynamics.estimate_of_robot(model)
        if env is not None:
            implied = dynamics.with_environment(implied, model.wheel_radius_m,
                                                model.half_track_m, env)
        coefficients[name] = dynamics.forward_coefficients(implied)
        frictions[name] = WheelFriction.of_robot(model)
    predictions = {f"{h:g}s": {model: prediction_errors(coef, held_series, held_oks, h,
                                                        frictions[model])
                               for model, coef in coefficients.items()} for h in HORIZONS_S}
    n_fitted = int(sum(ok.sum() for ok in oks))
    samples = {"fitted_intervals": n_fitted, "checked_for_skids": roll.n_checked,
               "rejected_as_skids": roll.n_rejected,
               "fraction_rejected": roll.n_rejected / roll.n_checked if roll.n_checked else 0.0,
               "skid_threshold_m_s": roll.skid_threshold_m_s,
               "bootstrap_blocks": len(blocks.spans)}
    return Identification(prior, prior_source, robot, roll.identified, estimates, stds, output,
                          predictions, held_text, samples, measures, options,
                          [log.source for log in logs], series, held_series, held_oks,
                          coefficients, frictions)
