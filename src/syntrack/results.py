"""Simulation results: every signal of a run, named with units, and its metrics."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from syntrack.divergence import DivergenceCause
from syntrack.metrics import WINDOWS, window_metrics
from syntrack.trajectories import (
    REF_DOMEGA,
    REF_DV,
    REF_OMEGA,
    REF_THETA,
    REF_V,
    REF_X,
    REF_Y,
)

# Columns of the per-step log that the compiled loop writes, shape (N, n_samples, N_LOG).
LOG_SIGNALS = (
    "x_m",
    "y_m",
    "theta_rad",
    "v_m_s",
    "omega_rad_s",
    "e_x_m",
    "e_y_m",
    "e_theta_rad",
    "v_cmd_m_s",
    "omega_cmd_rad_s",
    "tau_right_Nm",  # applied (after the torque limit)
    "tau_left_Nm",
    "tau_right_cmd_Nm",  # commanded by the controller at this step (before delay and limits)
    "tau_left_cmd_Nm",
    "d1_N",  # torque-noise force held over [t_k, t_k + dt)
    "d2_Nm",
    "lyapunov",  # V of eq. (17)
    "position_error_m",  # |p_r - p|, true pose
    "voltage_right_V",  # motor voltage (0 without a motor model)
    "voltage_left_V",
    "saturation_right",  # actuator flags: 1 torque limit, 2 supply voltage, 4 wheel speed
    "saturation_left",
    "x_est_m",  # the pose the controller saw (the true pose unless sensing estimates it)
    "y_est_m",
    "theta_est_rad",
    # the wheels, true values (not the encoders' readings, which sensor noise and quantisation
    # alter only inside the estimator); right = (v + l omega) / R, left = (v - l omega) / R with
    # the plant's own R and l, eqs. (5)-(6) (omega > 0 turns left: the right wheel is faster)
    "phi_right_rad",  # wheel angle: the integral of its speed from 0 at t = 0 (slips turn none)
    "phi_left_rad",
    "omega_wheel_right_rad_s",
    "omega_wheel_left_rad_s",
)
(LOG_X, LOG_Y, LOG_THETA, LOG_V, LOG_OMEGA, LOG_EX, LOG_EY, LOG_ETHETA, LOG_VC, LOG_OMEGAC,
 LOG_TAU_R, LOG_TAU_L, LOG_TAU_R_CMD, LOG_TAU_L_CMD, LOG_D1, LOG_D2, LOG_V_LYAP,
 LOG_E_POS, LOG_VOLT_R, LOG_VOLT_L, LOG_SAT_R, LOG_SAT_L, LOG_X_EST, LOG_Y_EST,
 LOG_THETA_EST, LOG_PHI_R, LOG_PHI_L, LOG_WHEEL_R, LOG_WHEEL_L) = range(len(LOG_SIGNALS))
N_LOG = len(LOG_SIGNALS)


@njit(cache=True, error_model="numpy", inline="always")
def write_log_row(out, at, stride, truth, seen, command, applied, noise, e_pos, wheels):
    """A step's log row, the one declaration of what each LOG_SIGNALS column holds: signal s
    stored at out[at + s * stride] (row k of a log (n, N_LOG) flattened: at = k * N_LOG,
    stride 1; a lane of the SIMD loop's work array: lane_block.W_LOG's rows). The values, as
    closed_loop's stages pass them: truth (x, y, theta, v, omega, ...) the true state, seen
    (x, y, theta, ...) the controller's view of it, command a closed_loop.Command, applied a
    closed_loop.Applied, noise (d1, d2), e_pos the position error, wheels None or
    write_wheel_signals' (None, a compile-time choice: the SIMD lanes write them after their
    vectorised loop, only when recorded). Straight-line stores (a loop here would keep the
    lanes' loop from vectorising)."""
    out[at + LOG_X * stride] = truth[0]
    out[at + LOG_Y * stride] = truth[1]
    out[at + LOG_THETA * stride] = truth[2]
    out[at + LOG_V * stride] = truth[3]
    out[at + LOG_OMEGA * stride] = truth[4]
    out[at + LOG_EX * stride] = command.e_x_m
    out[at + LOG_EY * stride] = command.e_y_m
    out[at + LOG_ETHETA * stride] = command.e_theta_rad
    out[at + LOG_VC * stride] = command.v_cmd_m_s
    out[at + LOG_OMEGAC * stride] = command.omega_cmd_rad_s
    out[at + LOG_TAU_R * stride] = applied.tau_right_Nm
    out[at + LOG_TAU_L * stride] = applied.tau_left_Nm
    out[at + LOG_TAU_R_CMD * stride] = command.tau_right_cmd_Nm
    out[at + LOG_TAU_L_CMD * stride] = command.tau_left_cmd_Nm
    out[at + LOG_D1 * stride] = noise[0]
    out[at + LOG_D2 * stride] = noise[1]
    out[at + LOG_V_LYAP * stride] = command.lyapunov
    out[at + LOG_E_POS * stride] = e_pos
    out[at + LOG_VOLT_R * stride] = applied.voltage_right_V
    out[at + LOG_VOLT_L * stride] = applied.voltage_left_V
    out[at + LOG_SAT_R * stride] = applied.saturation_right
    out[at + LOG_SAT_L * stride] = applied.saturation_left
    out[at + LOG_X_EST * stride] = seen[0]
    out[at + LOG_Y_EST * stride] = seen[1]
    out[at + LOG_THETA_EST * stride] = seen[2]
    if wheels is not None:
        write_wheel_signals(out, at, stride, wheels)


@njit(cache=True, error_model="numpy", inline="always")
def write_wheel_signals(out, at, stride, wheels):
    """The wheel columns of a log row (write_log_row's out, at, stride): wheels (phi_right,
    phi_left [rad], omega_wheel_right, omega_wheel_left [rad/s])."""
    out[at + LOG_PHI_R * stride] = wheels[0]
    out[at + LOG_PHI_L * stride] = wheels[1]
    out[at + LOG_WHEEL_R * stride] = wheels[2]
    out[at + LOG_WHEEL_L * stride] = wheels[3]


REFERENCE_SIGNALS = {
    "x_ref_m": REF_X,
    "y_ref_m": REF_Y,
    "theta_ref_rad": REF_THETA,
    "v_ref_m_s": REF_V,
    "omega_ref_rad_s": REF_OMEGA,
    "dv_ref_m_s2": REF_DV,
    "domega_ref_rad_s2": REF_DOMEGA,
}
SIGNALS = ("t_s", *LOG_SIGNALS[:5], *REFERENCE_SIGNALS, *LOG_SIGNALS[5:])
"""Every signal of a recorded run, in column order of `to_pandas()` and timeseries.csv."""


class RunOutcome(NamedTuple):
    """What the drivers write for N robots (the arrays a BatchResult is made of): log (N,
    n_samples, N_LOG) when recorded, else (1, 1, N_LOG) unused; acc (N, 2, N_ACC); recovery_s
    (N, n_slips); n_valid, cause (DivergenceCause codes, divergence.RUNNING while running) (N,)
    int64; diverged_at_s (N,)."""

    log: np.ndarray
    acc: np.ndarray
    recovery_s: np.ndarray
    n_valid: np.ndarray
    cause: np.ndarray
    diverged_at_s: np.ndarray

@dataclass(frozen=True)
class RunMetrics:
    """Metrics of one run: `whole` and `steady` windows, slip recoveries, divergence."""

    whole: dict[str, float]
    steady: dict[str, float]
    recovery_times_s: list[float | None]
    diverged: bool
    diverged_at_s: float | None
    divergence_cause: str | None

    @property
    def max_recovery_time_s(self) -> float | None:
        """Longest recovery; None if there were no slips or one never recovered."""
        if not self.recovery_times_s or any(r is None for r in self.recovery_times_s):
            return None
        return max(self.recovery_times_s)

    def to_dict(self) -> dict:
        """JSON-ready (NaN -> None)."""

        def clean(d):
            return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                    for k, v in d.items()}

        return {
            "whole": clean(self.whole),
            "steady": clean(self.steady),
            "recovery_times_s": self.recovery_times_s,
            "max_recovery_time_s": self.max_recovery_time_s,
            "unrecovered_slips": sum(r is None for r in self.recovery_times_s),
            "diverged": self.diverged,
            "diverged_at_s": self.diverged_at_s,
            "divergence_cause": self.divergence_cause,
        }


@dataclass(frozen=True)
class RunResult:
    """One run: signals (each shape (n_valid,)), metrics, and the settings that made it.

    A diverged run's signals stop at its last finite sample. Signals are attributes
    (`result.x_m`) and items (`result["x_m"]`).
    """

    signals: dict[str, np.ndarray]
    metrics: RunMetrics
    dt_s: float
    duration_s: float
    slip_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    steady_from_s: float = 0.0
    transcendentals: str = "libm"  # what the run's sines, cosines and hypot were: libm or poly

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["signals"][name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def diverged(self) -> bool:
        return self.metrics.diverged

    def to_pandas(self):
        """A DataFrame with one column per signal (SIGNALS order), one row per control step."""
        import pandas as pd

        return pd.DataFrame({name: self.signals[name] for name in SIGNALS})

    def write_csv(self, path) -> None:
        """Write timeseries.csv: the bytes `to_pandas().to_csv(index=False)` gives, without
        pandas, in blocks of rows (memory does not grow with the run's length)."""
        from syntrack.csv_text import write_float_columns_csv

        write_float_columns_csv(path, {name: self.signals[name] for name in SIGNALS})


@dataclass(frozen=True)
class BatchResult:
    """N runs simulated together. Arrays have a leading run axis of length N.

    log: (N, n_samples, N_LOG) or None when not recorded; acc: (N, 2, N_ACC) metric
    accumulators; recovery_s: (N, n_slips), NaN where a slip was not recovered from;
    n_valid: (N,) samples before divergence; cause: (N,) DivergenceCause codes.
    """

    t_s: np.ndarray
    reference_table: np.ndarray
    log: np.ndarray | None
    acc: np.ndarray
    recovery_s: np.ndarray
    n_valid: np.ndarray
    cause: np.ndarray
    diverged_at_s: np.ndarray
    dt_s: float
    duration_s: float
    slip_times_s: np.ndarray
    steady_from_s: float
    transcendentals: np.ndarray  # (N,) str: each robot's sin/cos/hypot, "libm" or "poly"

    def __len__(self) -> int:
        return self.acc.shape[0]

    @property
    def diverged(self) -> np.ndarray:
        return self.cause != 0

    def run_metrics(self, i: int) -> RunMetrics:
        recov = [None if math.isnan(r) else float(r) for r in self.recovery_s[i]]
        diverged = bool(self.cause[i] != 0)
        return RunMetrics(
            whole=window_metrics(self.acc[i, 0]),
            steady=window_metrics(self.acc[i, 1]),
            recovery_times_s=recov,
            diverged=diverged,
            diverged_at_s=float(self.diverged_at_s[i]) if diverged else None,
            divergence_cause=DivergenceCause(int(self.cause[i])).message,
        )

    def run(self, i: int) -> RunResult:
        """Run i on its own, signals trimmed to its valid samples (needs a recorded batch)."""
        if self.log is None:
            raise ValueError("this batch was simulated with record=False: no time series")
        n = int(self.n_valid[i])
        signals = {"t_s": self.t_s[:n]}
        for j, name in enumerate(LOG_SIGNALS):
            signals[name] = self.log[i, :n, j]
        for name, col in REFERENCE_SIGNALS.items():
            signals[name] = self.reference_table[:n, col]
        return RunResult(
            signals=signals,
            metrics=self.run_metrics(i),
            dt_s=self.dt_s,
            duration_s=self.duration_s,
            slip_times_s=self.slip_times_s,
            steady_from_s=self.steady_from_s,
            transcendentals=str(self.transcendentals[i]),
        )

    def metric_rows(self) -> list[dict]:
        """One flat dict per run: `<window>.<metric>`, slip recovery and divergence."""
        rows = []
        for i in range(len(self)):
            m = self.run_metrics(i).to_dict()
            row = {f"{w}.{k}": v for w in WINDOWS for k, v in m[w].items()}
            for key in ("max_recovery_time_s", "unrecovered_slips", "diverged", "diverged_at_s",
                        "divergence_cause"):
                row[key] = m[key]
            rows.append(row)
        return rows

    def metrics_frame(self):
        """pandas DataFrame of `metric_rows`, one row per run."""
        import pandas as pd

        return pd.DataFrame(self.metric_rows())
