"""Where a run's steady position error comes from, and which limit it spent its time at.

    .venv/bin/python scripts/error_breakdown.py --out FILE.json RUN_DIR [RUN_DIR ...]

Each RUN_DIR is a `syntrack run` output folder (its scenario.toml and timeseries.csv). The
steady window's samples (t >= metrics.steady_from_s) are grouped by the time since the latest
slip, in WINDOWS_S; for each window FILE.json gets its share of the steady mean squared
position error (the shares add up to 1) and its own RMS error [m]; and, over the whole run, the
time [s] a wheel's actuator flagged each limit (actuators.py's bits: torque, voltage, speed).
Under the folder's name:

    {"NAME": {"steady_rmse_m": ..., "windows": {"0-1": {"share": ..., "rms_m": ...}, ...},
              "limit_time_s": {"torque": ..., "voltage": ..., "speed": ..., "any": ...}}}

Samples before the first slip fall in the last window. docs/synergetic-extensions.md uses it to
show that the slips' recoveries make the steady error of mujoco-square and mujoco-eight,
whatever the inner loop (the bound of an ideal inner loop, the kinematic plant).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from syntrack import scenario as sc
from syntrack.actuators import SAT_SPEED, SAT_TORQUE, SAT_VOLTAGE
from syntrack.outputs import write_json_whole

WINDOWS_S = ((0.0, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, math.inf))  # seconds after a slip


def window_name(lo: float, hi: float) -> str:
    return f"{lo:g}-{hi:g}" if hi < math.inf else f"{lo:g}-"


def breakdown(run_dir: Path) -> dict:
    """The steady RMSE [m] of one run folder, its split by time since a slip, its time at limits."""
    scenario, label = sc.load(str(run_dir / "scenario.toml"), [])
    setup = sc.Setup.of(scenario, label)
    slip_t = setup.slips.steps(scenario.dt_s, setup.n_steps) * scenario.dt_s
    data = np.genfromtxt(run_dir / "timeseries.csv", delimiter=",", names=True,
                         usecols=("t_s", "position_error_m", "saturation_right",
                                  "saturation_left"))
    t, e2 = data["t_s"], data["position_error_m"] ** 2
    steady = t >= scenario.metrics.steady_from_s
    latest = np.searchsorted(slip_t, t + 1e-9, side="right") - 1  # index of the latest slip
    since = np.where(latest >= 0, t - slip_t[np.maximum(latest, 0)], math.inf)
    total = e2[steady].sum()
    windows = {}
    for lo, hi in WINDOWS_S:
        inside = steady & (since >= lo) & (since < hi)
        windows[window_name(lo, hi)] = {
            "share": float(e2[inside].sum() / total),
            "rms_m": float(math.sqrt(e2[inside].mean())) if inside.any() else 0.0,
        }
    # sample k holds over [t_k, t_k+1), as in metrics.accumulate: the last sample holds for 0 s
    flags = (data["saturation_right"].astype(int) | data["saturation_left"].astype(int))[:-1]
    limits = {name: float(scenario.dt_s * np.count_nonzero(flags & bit)) for name, bit in
              (("torque", SAT_TORQUE), ("voltage", SAT_VOLTAGE), ("speed", SAT_SPEED))}
    limits["any"] = float(scenario.dt_s * np.count_nonzero(flags))
    return {"steady_rmse_m": float(math.sqrt(e2[steady].mean())), "windows": windows,
            "limit_time_s": limits}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="syntrack run output folders")
    ap.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    args = ap.parse_args(argv)
    missing = [str(d) for d in args.runs if not (d / "timeseries.csv").is_file()]
    if missing:
        print(f"error_breakdown: no timeseries.csv in {', '.join(missing)}", file=sys.stderr)
        return 2
    result = {d.name: breakdown(d) for d in args.runs}
    write_json_whole(args.out, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
