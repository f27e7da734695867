"""Logs made by simulation, with what a real robot's sensors would add: for tests, the
benchmark and trying `syntrack identify` without a robot.

The wheel columns (WHEEL_COLUMNS, as timeseries.csv names them) are derived from the true
v, omega and the plant's R and l (eq. 6's inverse; the angles integrated by the trapezoid
rule) where the run's signals do not hold them already. Sensor noise (Gaussian, fixed seed)
goes on what a robot measures: v, omega and the wheel speeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from syntrack.robot import RobotParams
from syntrack.robot_log import RobotLog

WHEEL_COLUMNS = ("phi_right_rad", "phi_left_rad", "omega_wheel_right_rad_s",
                 "omega_wheel_left_rad_s")


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the noise on v [m/s], omega [rad/s] and each wheel speed
    [rad/s]; seed: the generator's."""

    v_m_s: float = 0.0
    omega_rad_s: float = 0.0
    wheel_rad_s: float = 0.0
    seed: int = 0


def wheel_columns(t_s, v_m_s, omega_rad_s, robot: RobotParams) -> dict[str, np.ndarray]:
    """{WHEEL_COLUMNS name: (n,)} of a rolling robot with these true speeds."""
    r, half = robot.wheel_radius_m, robot.half_track_m
    right = (v_m_s + half * omega_rad_s) / r
    left = (v_m_s - half * omega_rad_s) / r
    dt = np.diff(t_s)

    def angle(rate):
        return np.concatenate([[0.0], np.cumsum(0.5 * dt * (rate[:-1] + rate[1:]))])

    return {"phi_right_rad": angle(right), "phi_left_rad": angle(left),
            "omega_wheel_right_rad_s": right, "omega_wheel_left_rad_s": left}


def with_wheels(signals: dict, robot: RobotParams) -> dict[str, np.ndarray]:
    """The run's signals with the wheel columns added where it lacks them."""
    out = dict(signals)
    if not all(name in signals for name in WHEEL_COLUMNS):
        out.update(wheel_columns(signals["t_s"], signals["v_m_s"], signals["omega_rad_s"],
                                 robot))
    return out


def log_of(signals: dict, robot: RobotParams, source: str,
           noise: SensorNoise = SensorNoise()) -> RobotLog:
    """The RobotLog of a run's signals (wheel speeds added as `with_wheels`), with noise."""
    s = with_wheels(signals, robot)
    rng = np.random.default_rng(noise.seed)
    n = s["t_s"].shape[0]

    def noisy(name, sd):
        return s[name] + (rng.normal(0.0, sd, n) if sd > 0 else 0.0)

    return RobotLog(source, t_s=s["t_s"], tau_right_Nm=s["tau_right_Nm"],
                    tau_left_Nm=s["tau_left_Nm"], v_m_s=noisy("v_m_s", noise.v_m_s),
                    omega_rad_s=noisy("omega_rad_s", noise.omega_rad_s),
                    omega_wheel_right_rad_s=noisy("omega_wheel_right_rad_s", noise.wheel_rad_s),
                    omega_wheel_left_rad_s=noisy("omega_wheel_left_rad_s", noise.wheel_rad_s))


def write_run_folder(folder: Path, scenario, signals: dict, robot: RobotParams) -> Path:
    """A folder as `syntrack run` writes it, as far as identification reads it:
    scenario.toml and timeseries.csv (the run's columns, then the wheel columns)."""
    from syntrack.csv_text import write_float_columns_csv
    from syntrack.results import SIGNALS

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scenario.toml").write_text(scenario.to_toml())
    s = with_wheels(signals, robot)
    names = [*SIGNALS, *(n for n in WHEEL_COLUMNS if n not in SIGNALS)]
    write_float_columns_csv(folder / "timeseries.csv",
                            {n: np.asarray(s[n], dtype=float) for n in names})
    return folder


def simulated(source: str, overrides: list[str], seeds: list[int]):
    """(scenario, the plant's RobotParams, [signals of each seed's run]) of a scenario."""
    from syntrack import scenario as sc
    from syntrack.scenario import Setup

    scenario, label = sc.load(source, overrides)
    batch = Setup.of(scenario, label).simulate_batch(record=True, seed=list(seeds))
    robot = RobotParams(**scenario.robot.model_dump())
    return scenario, robot, [batch.run(i).signals for i in range(len(seeds))]
