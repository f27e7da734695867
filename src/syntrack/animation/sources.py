"""What an animation shows, read from an output folder or simulated from a scenario.

- a `run` folder (scenario.toml, timeseries.csv): its run;
- a `compare` folder (scenario.toml, comparison.csv): compare saves no time series, so each
  controller's first run (seed `run_seed(S, 0)`, the run its figures show) is simulated again
  from the folder's scenario through `syntrack.compare.scenario_for`: the same run, bit for bit;
- a `montecarlo` folder (scenario.toml, runs.csv, worst/): the worst run, over the fan of the
  runs kept by `--record-sample` (samples.csv) when there are any;
- a scenario name or TOML file: simulated first, with --set/--seed/--no-disturbance.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from syntrack.errors import UserError

TIMESERIES = "timeseries.csv"
SAMPLES = "samples.csv"
_COLUMNS = ("t_s", "x_m", "y_m", "theta_rad", "x_ref_m", "y_ref_m", "position_error_m",
            "tau_right_Nm", "tau_left_Nm", "saturation_right", "saturation_left")


@dataclass(frozen=True)
class Track:
    """One robot's run: signals of shape (n,) on the control grid t_s [s]; `saturated_right`
    and `saturated_left` are True where that wheel's actuator is at a limit (torque, voltage
    or wheel speed)."""

    label: str
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    x_ref_m: np.ndarray
    y_ref_m: np.ndarray
    position_error_m: np.ndarray
    tau_right_Nm: np.ndarray
    tau_left_Nm: np.ndarray
    saturated_right: np.ndarray
    saturated_left: np.ndarray
    slip_times_s: np.ndarray

    @classmethod
    def of(cls, label: str, signals, slip_times_s) -> Track:
        """From a mapping of signal name -> array (a RunResult or timeseries.csv's columns)."""
        arrays = {name: np.asarray(signals[name], dtype=float) for name in _COLUMNS}
        right, left = arrays.pop("saturation_right") != 0, arrays.pop("saturation_left") != 0
        end = arrays["t_s"][-1] if arrays["t_s"].size else 0.0
        slips = np.asarray(slip_times_s, dtype=float)
        return cls(label=label, saturated_right=right, saturated_left=left,
                   slip_times_s=slips[slips <= end], **arrays)

    @property
    def end_s(self) -> float:
        return float(self.t_s[-1])

    def index_at(self, times_s) -> np.ndarray:
        """Index of the last sample at or before each time (held between samples, so that a
        slip stays a jump)."""
        return sample_index(self.t_s, times_s)


def sample_index(t_s: np.ndarray, times_s) -> np.ndarray:
    """Index of the last t_s <= each time (clipped to the valid range), int64."""
    t = np.asarray(times_s, dtype=float)
    slack = 1e-9 * max(1.0, float(t_s[-1]))  # a frame time computed as 0.16 * 25 is 4.0 s
    return np.clip(np.searchsorted(t_s, t + slack, side="right") - 1, 0, len(t_s) - 1)


@dataclass(frozen=True)
class Fan:
    """Sampled runs of a Monte Carlo study, decimated: runs (K,), t_s (n,), the reference
    x_ref_m, y_ref_m (n,), and x_m, y_m, position_error_m of shape (K, n), NaN after a run
    that diverged stopped."""

    runs: np.ndarray
    t_s: np.ndarray
    x_ref_m: np.ndarray
    y_ref_m: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    position_error_m: np.ndarray


@dataclass(frozen=True)
class Source:
    """What to animate: the tracks (one, or one per compared controller), the robot's size,
    the torque limit, the Monte Carlo fan if any, and where the animation goes by default
    (a path without suffix)."""

    kind: str  # "run" | "compare" | "montecarlo" | "scenario"
    title: str
    tracks: list[Track]
    half_track_m: float
    wheel_radius_m: float
    max_wheel_torque_Nm: float
    default_out: Path
    fan: Fan | None = None

    @property
    def end_s(self) -> float:
        """The last time every track has (a diverged one stops early)."""
        return min(track.end_s for track in self.tracks)


def load_source(source: str, overrides: list[str] | tuple = ()) -> Source:
    """The folder or scenario named by `source`; `overrides` (--set ...) only for a scenario."""
    path = Path(source)
    if path.is_dir():
        if overrides:
            raise UserError(f"{source}: --set, --seed and --no-disturbance apply to a scenario, "
                            "not to an output folder")
        return load_folder(path)
    check_not_a_missing_folder(source)
    from syntrack import scenario as sc

    return simulated(*sc.load(source, list(overrides)))  # a missing file or name: UserError


def check_not_a_missing_folder(source: str) -> None:
    """A name that can only be a folder (it ends in / or has a / and no .toml) but is none."""
    path = Path(source)
    if not path.exists() and (source.endswith("/") or ("/" in source and path.suffix == "")):
        raise UserError(f"{source}: no such folder")


def load_folder(path: Path) -> Source:
    """A run, compare or montecarlo output folder."""
    if (path / "comparison.csv").is_file():
        return _compare_source(path)
    if (path / "runs.csv").is_file():
        return _montecarlo_source(path)
    if (path / TIMESERIES).is_file():
        return _run_source(path, "run", path / "animation")
    raise UserError(f"{path}: not a run, compare or montecarlo folder (no {TIMESERIES}, "
                    "comparison.csv or runs.csv in it)")


def simulated(scenario, label: str, default_out: Path | None = None) -> Source:
    """A scenario, simulated now (`default_out`: its movie's path less the extension; default
    runs/NAME, the CLI's is `cli.common.out_name`'s)."""
    from syntrack.scenario import Setup

    return from_result(scenario, Setup.of(scenario, label).simulate(), "scenario",
                       default_out or Path("runs") / scenario.name)


def from_result(scenario, result, kind: str, default_out: Path) -> Source:
    """The Source of a RunResult of `scenario` (what `syntrack run --animate` animates)."""
    track = Track.of(_run_label(scenario), result.signals, result.slip_times_s)
    return _source(kind, scenario, [track], default_out)


def _scenario_of(folder: Path):
    from syntrack import scenario as sc

    toml = folder / "scenario.toml"
    if not toml.is_file():
        raise UserError(f"{folder}: no scenario.toml (not a syntrack output folder)")
    return sc.load(str(toml))


def _slip_times_s(scenario) -> np.ndarray:
    from syntrack.disturbances import Slips

    n_steps = round(scenario.duration_s / scenario.dt_s)
    return Slips(**scenario.disturbance.slip.model_dump()).steps(scenario.dt_s, n_steps) * \
        scenario.dt_s


def _run_label(scenario) -> str:
    return scenario.controller.kind


def _source(kind: str, scenario, tracks: list[Track], default_out: Path, fan=None,
            title: str | None = None) -> Source:
    r = scenario.robot
    return Source(kind=kind, title=title or scenario.name, tracks=tracks,
                  half_track_m=r.half_track_m, wheel_radius_m=r.wheel_radius_m,
                  max_wheel_torque_Nm=r.max_wheel_torque_Nm, default_out=default_out, fan=fan)


def read_track(folder: Path, label: str, slip_times_s) -> Track:
    """The Track of a run folder's timeseries.csv."""
    import pandas as pd

    path = folder / TIMESERIES
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    missing = [c for c in _COLUMNS if c not in frame.columns]
    if missing:
        raise UserError(f"{path}: no column {missing[0]!r} (not a syntrack time series)")
    if len(frame) < 2:
        raise UserError(f"{path}: fewer than two samples; nothing to animate")
    return Track.of(label, {c: frame[c].to_numpy() for c in _COLUMNS}, slip_times_s)


def _run_source(folder: Path, kind: str, default_out: Path, title: str | None = None) -> Source:
    scenario, _ = _scenario_of(folder)
    track = read_track(folder, _run_label(scenario), _slip_times_s(scenario))
    return _source(kind, scenario, [track], default_out, title=title)


def _compare_source(folder: Path) -> Source:
    import pandas as pd

    from syntrack import compare
    from syntrack.montecarlo.sampling import run_seed
    from syntrack.scenario import Setup

    scenario, label = _scenario_of(folder)
    names = [str(n) for n in pd.read_csv(folder / "comparison.csv")["controller"]]
    tracks = []
    for name in names:
        setup = Setup.of(compare.scenario_for(scenario, name, label), label)
        result = setup.simulate_batch(record=True, seed=run_seed(scenario.seed, 0)).run(0)
        tracks.append(Track.of(name, result.signals, result.slip_times_s))
    return _source("compare", scenario, tracks, folder / "animation",
                   title=compare.title(scenario))


def _montecarlo_source(folder: Path) -> Source:
    worst = folder / "worst"
    if not (worst / TIMESERIES).is_file():
        raise UserError(f"{folder}: no worst/{TIMESERIES} (an incomplete study, or one run "
                        "with --no-plots before worst/ was written?)")
    fan = read_fan(folder / SAMPLES) if (folder / SAMPLES).is_file() else None
    scenario, _ = _scenario_of(folder)
    summary = folder / "summary.json"
    n = json.loads(summary.read_text())["runs"] if summary.is_file() else "the"
    title = f"{scenario.name}: worst of {n} runs" + (
        f", {len(fan.runs)} sampled" if fan is not None else "")
    source = _run_source(worst, "montecarlo", folder / "animation", title=title)
    worst_track = dataclasses.replace(source.tracks[0], label="worst run")
    return dataclasses.replace(source, tracks=[worst_track], fan=fan)


def read_fan(path: Path) -> Fan:
    """samples.csv (long: a row per run and sample time, see montecarlo.record_samples) as a
    Fan on the time grid of its longest run."""
    import pandas as pd

    try:
        frame = pd.read_csv(path, usecols=["run", "t_s", "x_m", "y_m", "x_ref_m", "y_ref_m",
                                           "position_error_m"])
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    if frame.empty:
        raise UserError(f"{path}: no sampled run in it")
    runs = np.unique(frame["run"].to_numpy())
    groups = [frame[frame["run"] == r] for r in runs]
    longest = max(groups, key=len)
    t_s = longest["t_s"].to_numpy(dtype=float)
    shape = (len(runs), len(t_s))
    x, y, e = (np.full(shape, math.nan) for _ in range(3))
    for k, g in enumerate(groups):
        n = len(g)
        x[k, :n] = g["x_m"].to_numpy(dtype=float)
        y[k, :n] = g["y_m"].to_numpy(dtype=float)
        e[k, :n] = g["position_error_m"].to_numpy(dtype=float)
    return Fan(runs=runs, t_s=t_s, x_ref_m=longest["x_ref_m"].to_numpy(dtype=float),
               y_ref_m=longest["y_ref_m"].to_numpy(dtype=float), x_m=x, y_m=y,
               position_error_m=e)
