"""Reading logs for identification: syntrack run folders, CSV files with a column map, and
rosbag2/MCAP bags (syntrack.ros.bag_log, imported only when a bag is read: `--bag BAG`, or a
LOG that is a bag's folder). Each becomes a `RobotLog`; a run folder also gives the prior
(the controller's model of its scenario.toml).

The column map (a TOML file, `--columns MAP.toml`) names, for each RobotLog signal, the CSV
column that holds it, and optionally a factor that turns the column into the signal's unit:

    [columns]                      # required: t_s, tau_right_Nm, tau_left_Nm, v_m_s, omega_rad_s
    t_s = "stamp"                  # optional: omega_wheel_right_rad_s, omega_wheel_left_rad_s,
    tau_right_Nm = "effort_r"      #           phi_right_rad, phi_left_rad
    tau_left_Nm = "effort_l"
    v_m_s = "odom_vx"
    omega_rad_s = "odom_wz"
    [scale]                        # optional: signal = factor * column
    t_s = 1e-3                     # a column in milliseconds
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from syntrack.errors import UserError
from syntrack.robot import RobotParams
from syntrack.robot_log import OPTIONAL, REQUIRED, RobotLog

RUN_SERIES = "timeseries.csv"  # what `syntrack run` writes
RUN_SCENARIO = "scenario.toml"
BAG_METADATA = "metadata.yaml"  # what a rosbag2 bag's folder holds
MAP_TABLES = ("columns", "scale")


@dataclass(frozen=True)
class ReadLog:
    """A log as read: the RobotLog and, where the source says it (a run folder's scenario),
    the robot model the controller used, the prior (None otherwise)."""

    log: RobotLog
    prior: RobotParams | None = None


def _csv_columns(path: Path, wanted: dict[str, str]) -> dict[str, np.ndarray]:
    """{signal: column} of the CSV file at `path` for wanted {signal: column name}; a column
    the header lacks: one UserError line naming it and the file."""
    try:
        with path.open(encoding="utf-8") as f:
            header = [name.strip() for name in f.readline().rstrip("\n\r").split(",")]
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    missing = [f"{column!r} (for {signal})" for signal, column in wanted.items()
               if column not in header]
    if missing:
        raise UserError(f"{path}: no column {', '.join(missing)}; the header has "
                        f"{len(header)} columns: {', '.join(header[:12])}"
                        f"{', ...' if len(header) > 12 else ''}")
    at = {signal: header.index(column) for signal, column in wanted.items()}
    order = sorted(set(at.values()))
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, usecols=order, ndmin=2)
    except ValueError as exc:
        raise UserError(f"{path}: not a table of numbers: {exc}") from None
    return {signal: table[:, order.index(i)] for signal, i in at.items()}


def robot_of_scenario(data: dict, source: str) -> RobotParams:
    """The controller's model of a resolved scenario (its [controller.model], else [robot])."""
    model = data.get("controller", {}).get("model") or data.get("robot", {})
    try:
        return RobotParams(**model)
    except (TypeError, UserError) as exc:
        raise UserError(f"{source}: its robot model is not valid: {exc}") from None


def read_run_folder(folder: Path) -> ReadLog:
    """A `syntrack run` output folder: timeseries.csv (the applied torques, the true v and
    omega and, where logged, the wheel angles and speeds) and scenario.toml (the prior)."""
    series, scenario = folder / RUN_SERIES, folder / RUN_SCENARIO
    if not series.is_file():
        raise UserError(f"{folder}: no {RUN_SERIES} (nor {BAG_METADATA}); give a `syntrack run` "
                        "output folder, a CSV file with --columns MAP.toml, or a rosbag2 bag")
    with series.open(encoding="utf-8") as f:
        header = set(f.readline().strip().split(","))
    wanted = {name: name for name in REQUIRED}
    wanted.update({name: name for name in OPTIONAL if name in header})
    prior = None
    if scenario.is_file():
        prior = robot_of_scenario(tomllib.loads(scenario.read_text(encoding="utf-8")),
                                  str(scenario))
    return ReadLog(RobotLog(str(folder), **_csv_columns(series, wanted)), prior)


def read_column_map(path: Path) -> tuple[dict[str, str], dict[str, float]]:
    """({signal: column}, {signal: factor}) of a column map (the module docstring's format)."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UserError(f"--columns {path}: {getattr(exc, 'strerror', None) or exc}") from None
    unknown = sorted(set(data) - set(MAP_TABLES))
    if unknown:
        raise UserError(f"--columns {path}: unknown table {unknown[0]!r}; a column map has "
                        "[columns] and optionally [scale]")
    columns, scale = data.get("columns", {}), data.get("scale", {})
    for table, values, kind in (("columns", columns, str), ("scale", scale, (int, float))):
        for key, value in values.items():
            if key not in REQUIRED + OPTIONAL:
                raise UserError(f"--columns {path}: [{table}] {key}: not a signal; the signals "
                                f"are {', '.join(REQUIRED + OPTIONAL)}")
            if not isinstance(value, kind) or isinstance(value, bool):
                raise UserError(f"--columns {path}: [{table}] {key} = {value!r}: expected "
                                f"{'a column name' if kind is str else 'a number'}")
    missing = [name for name in REQUIRED if name not in columns]
    if missing:
        raise UserError(f"--columns {path}: [columns] names no column for {', '.join(missing)}")
    return dict(columns), {k: float(v) for k, v in scale.items()}


def read_mapped_csv(path: Path, column_map: Path) -> ReadLog:
    """A CSV file read through its column map."""
    columns, scale = read_column_map(column_map)
    signals = _csv_columns(path, columns)
    return ReadLog(RobotLog(str(path), **{k: v * scale.get(k, 1.0) for k, v in signals.items()}))


def read_bag_log(path: Path, topics: dict[str, object], label: str = "--bag ") -> ReadLog:
    """A rosbag2/MCAP bag through syntrack.ros.bag_log (`topics`: BagTopics' fields given);
    its errors start with `label` and the path (the option that named it)."""
    from syntrack.ros import bag_log as bag  # rosbags (the ros extra) only when a bag is read

    try:
        return ReadLog(bag.read_bag(Path(path), bag.BagTopics(**topics) if topics else None))
    except UserError as exc:
        text = str(exc).removeprefix(f"{Path(path)}: ")  # read_bag's lines name the bag
        raise UserError(f"{label}{path}: {text}") from None


def read_log(path: Path, column_map: Path | None,
             topics: dict[str, object] | None = None) -> ReadLog:
    """A LOG argument: a run folder, a rosbag2 bag's folder (its BAG_METADATA and no
    RUN_SERIES; read as read_bag_log, with `topics`), or a CSV file (which needs the column
    map)."""
    if path.is_dir():
        if (path / BAG_METADATA).is_file() and not (path / RUN_SERIES).is_file():
            return read_bag_log(path, topics or {}, label="")
        return read_run_folder(path)
    if not path.is_file():
        raise UserError(f"{path}: no such file or folder")
    if column_map is None:
        raise UserError(f"{path}: a CSV file needs --columns MAP.toml (which column holds "
                        "which signal; see docs/identification.md)")
    return read_mapped_csv(path, column_map)
