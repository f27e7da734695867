"""Monte Carlo robustness studies: N runs of a scenario with sampled parameters.

Run i uses the seed `run_seed(S, i)` for its torque noise, and its sampled values come from a
separate stream of the same seed, so a run is reproduced by `syntrack run SCENARIO --seed
SEED --set KEY=VALUE ...` with the values of its row of runs.csv (`replay_overrides`).

Sampling specs (`--vary KEY=SPEC`):
  uniform:LOW,HIGH     absolute bounds, or relative to the nominal value with %:
                       uniform:-20%,+20%
  normal:SIGMA         nominal + SIGMA * N(0, 1); SIGMA absolute or a % of the nominal
Only the plant's `robot.*` are varied for the plant; the controller keeps its model.

Dependent values. A study resolves the scenario once: the values the scenario derives from
others (the controller's model follows [robot] where [controller.model] is silent; shaping
bounds not given in [shaping] come from the believed robot's torque budget) are fixed at the
nominal scenario, and each run changes only its sampled keys. That is the study's meaning
(the controller and its command bounds are designed once, before the robot is built; a run
samples the error of that design) and it leaves rows as they were. A replay is a fresh
scenario that would re-derive those values from the sampled ones, so `replay_overrides` pins
each of them to the study's value: the model of every varied `robot.*` key, and every shaping
bound when shaping is on. The replay is then the row's run, bit for bit.

Rows are simulated chunk by chunk in the compiled loop on all cores, metrics only, and each
chunk is appended to runs.csv in one write (a file only ever holds whole chunks, also when
interrupted); memory does not grow with N. A chunk's rows are columns computed together
(`batch_columns`, no object per run) and written by the compiled formatter
(`columns_text`, the one that writes rows, also for a campaign's workers). The summary is
computed from the written rows, read back without pandas.

Censored recovery times: unrecovered slips are censored values (syntrack.censoring): counted
(`not_recovered`), ranked above every recovered run, and a statistic that depends on them
reads "not recovered". Runs without slips have no recovery time and are left out; diverged
runs are left out of every statistic.
"""

from __future__ import annotations

import dataclasses
import difflib
import io
import itertools
import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from syntrack.censoring import censored_stats
from syntrack.censoring import stats as _stats
from syntrack.constraints import RULE, ruled_fields
from syntrack.csv_text import TextColumn, table_csv_bytes
from syntrack.disturbances import D_FORCE_MEAN, D_HALF_WIDTH, D_TORQUE_MEAN, TorqueNoise
from syntrack.divergence import DIVERGENCE_CAUSES
from syntrack.errors import UserError
from syntrack.metrics import METRIC_NAMES, WINDOWS, window_metric_table
from syntrack.models import COMPILED_PLANTS
from syntrack.pcg64 import SAMPLING_SPAWN_KEY
from syntrack.results import BatchResult
from syntrack.robot import P_CHASSIS_MASS, RobotParams, pack_columns
from syntrack.scenario import SHAPING_BOUNDS, RobotSpec, Scenario, Setup
from syntrack.seed_sequence import first_doubles, generate_states, int_words, pcg64_states
from syntrack.simulate import INITIAL_STATE, available_memory_bytes, check_initial_state

_ROBOT_KEYS = tuple(k for k in RobotSpec.model_fields if k != "max_wheel_torque_Nm")
_NOISE_KEYS = ("force_mean_N", "torque_mean_Nm", "half_width")


def variable_keys(scenario: Scenario) -> tuple[str, ...]:
    """The dotted keys --vary accepts for this scenario (the controller's depend on its kind)."""
    controller = scenario.controller
    gains = tuple(f"controller.{k}" for k, f in type(controller).model_fields.items()
                  if f.annotation is float)
    model = (tuple(f"controller.model.{k}" for k in _ROBOT_KEYS)
             if hasattr(controller, "model") else ())
    # the kinematic plant ignores masses and inertias: only its wheel geometry matters
    kinematic = scenario.plant == "kinematic"
    robot = ("wheel_radius_m", "half_track_m") if kinematic else _ROBOT_KEYS
    # nor does it apply torques, so torque noise has nothing to act on
    noise = () if kinematic else tuple(f"disturbance.torque_noise.{k}" for k in _NOISE_KEYS)
    return (
        *(f"robot.{k}" for k in robot), *model, *gains, *noise,
        "initial.x_m", "initial.y_m", "initial.theta_rad", "initial.v_m_s", "initial.omega_rad_s",
    )


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


@dataclass(frozen=True)
class Variation:
    """One --vary: `key` sampled by `kind` ("uniform" | "normal") with absolute parameters."""

    key: str
    kind: str
    low: float = 0.0  # uniform bounds (absolute)
    high: float = 0.0
    sigma: float = 0.0  # normal standard deviation (absolute)
    nominal: float = 0.0
    text: str = ""

    def sample(self, rng: np.random.Generator) -> float:
        if self.kind == "uniform":
            return float(rng.uniform(self.low, self.high))
        return float(self.nominal + self.sigma * rng.standard_normal())


def nominal_value(scenario: Scenario, key: str) -> float:
    """The scenario's value for a dotted key (controller.model.* fall back to robot.*)."""
    if key.startswith("controller.model."):
        override = getattr(scenario.controller.model, key.rsplit(".", 1)[1])
        if override is not None:
            return float(override)
        key = "robot." + key.rsplit(".", 1)[1]
    obj = scenario
    for part in key.split("."):
        obj = getattr(obj, part)
    return float(obj)


def _amount(text: str, nominal: float, where: str) -> tuple[float, bool]:
    """(value, relative): a number, or a percentage of |nominal| (signed, relative=True)."""
    text = text.strip()
    if m := re.fullmatch(rf"({_NUMBER})%", text):
        if nominal == 0.0:
            raise UserError(f"{where}: a relative spread ({text}) of a nominal value of 0")
        value = float(m.group(1)) / 100.0 * abs(nominal)
        if not math.isfinite(value):
            raise UserError(f"{where}: {text!r} is not a finite percentage")
        return value, True
    if re.fullmatch(_NUMBER, text):
        value = float(text)
        if not math.isfinite(value):  # 1e999 overflows to inf
            raise UserError(f"{where}: {text!r} is not a finite number")
        return value, False
    raise UserError(f"{where}: {text!r} is not a number or a percentage")


def parse_variation(assignment: str, scenario: Scenario) -> Variation:
    """Parse `KEY=SPEC` against the scenario's nominal values."""
    key, sep, spec = assignment.partition("=")
    key, spec = key.strip(), spec.strip()
    where = f"--vary {assignment}"
    if not sep or not key or not spec:
        raise UserError(f"{where}: expected KEY=SPEC, e.g. robot.mass_kg=uniform:-20%,+20%")
    keys = variable_keys(scenario)
    if key not in keys:
        close = difflib.get_close_matches(key, keys, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise UserError(f"{where}: {key!r} cannot be varied{hint}")
    if key.startswith("disturbance.torque_noise.") and not (
            scenario.disturbance.torque_noise.enabled):
        raise UserError(f"{where}: disturbance.torque_noise.enabled is false, so varying "
                        f"{key} would change nothing")
    nominal = nominal_value(scenario, key)
    kind, _, args = spec.partition(":")
    if kind == "uniform":
        parts = args.split(",")
        if len(parts) != 2:
            raise UserError(f"{where}: expected uniform:LOW,HIGH (e.g. uniform:-20%,+20%)")
        (lo, rel_lo), (hi, rel_hi) = (_amount(p, nominal, where) for p in parts)
        if rel_lo != rel_hi:
            raise UserError(f"{where}: give both bounds as percentages or both as values")
        if rel_lo:
            lo, hi = nominal + lo, nominal + hi
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise UserError(f"{where}: the bounds {lo:g}, {hi:g} are not finite")
        if not lo < hi:
            raise UserError(f"{where}: the low bound {lo:g} is not below the high bound {hi:g}")
        return Variation(key, "uniform", low=lo, high=hi, nominal=nominal, text=assignment)
    if kind == "normal":
        if not args:
            raise UserError(f"{where}: expected normal:SIGMA (e.g. normal:10%)")
        sigma, _ = _amount(args, nominal, where)
        if not sigma > 0:
            raise UserError(f"{where}: the standard deviation must be positive")
        return Variation(key, "normal", sigma=sigma, nominal=nominal, text=assignment)
    raise UserError(f"{where}: unknown distribution {kind!r} (uniform or normal)")


def run_seed(master_seed: int, i: int) -> int:
    """Seed of run i of a study seeded with master_seed (an integer < 2^63)."""
    state = np.random.SeedSequence([master_seed, i]).generate_state(2, np.uint32)
    return int(state[0]) << 31 | int(state[1]) >> 1


def sample_values(seed: int, variations: list[Variation]) -> list[float]:
    """The sampled values of a run, from a stream of its seed separate from its noise."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
        seed, spawn_key=(SAMPLING_SPAWN_KEY,))))
    return [v.sample(rng) for v in variations]


def run_seeds(master_seed: int, runs) -> list[int]:
    """run_seed(master_seed, i) of each run index i, computed together (seed_sequence)."""
    master = int_words(master_seed)
    state = generate_states([master + int_words(i) for i in runs], 2).astype(np.uint64)
    return ((state[:, 0] << np.uint64(31)) | (state[:, 1] >> np.uint64(1))).tolist()


def sampled_rows(seeds: list[int], variations: list[Variation]) -> list[list[float]]:
    """sample_values(seed, variations) of each seed. Uniform specs alone are drawn for all
    seeds at once (each takes one draw, low + (high - low) u, as numpy's Generator.uniform);
    a normal spec (numpy's ziggurat) takes the per-run path."""
    if not variations:
        return [[] for _ in seeds]
    if any(v.kind != "uniform" for v in variations):
        return [sample_values(s, variations) for s in seeds]
    u = first_doubles(pcg64_states(seeds, SAMPLING_SPAWN_KEY), len(variations))
    low = np.array([v.low for v in variations])
    high = np.array([v.high for v in variations])
    return (low + (high - low) * u).tolist()


_NOISE_COLUMNS = {"force_mean_N": D_FORCE_MEAN, "torque_mean_Nm": D_TORQUE_MEAN,
                  "half_width": D_HALF_WIDTH}
_INITIAL_ORDER = ("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")


def _rules(component) -> dict:
    return {f.name: f.metadata[RULE] for f in ruled_fields(component)}


def pack_runs(setup: Setup, variations: list[Variation], values: list[list[float]]):
    """simulate_batch's options for these runs' sampled values, packed straight into arrays
    (no object per run): plant_rows for `robot.*`, noise_rows for
    `disturbance.torque_noise.*`, initial_state for `initial.*`; None where a varied key
    needs the per-run path (run_components): a `controller.*` key, a plant stepped from
    Python or the C controller, or a robot key the odometry would see (a controller without
    a model). Also (first_bad): the index of the first run whose values break a rule, or
    None. Each row is bit for bit what run_components' objects pack to (tested per key)."""
    by_kind: dict[str, dict[str, np.ndarray]] = {"robot": {}, "noise": {}, "initial": {}}
    columns = np.array(values, dtype=float).reshape(len(values), len(variations))
    for j, v in enumerate(variations):
        name = v.key.rsplit(".", 1)[1]
        if v.key.startswith("robot."):
            by_kind["robot"][name] = columns[:, j]
        elif v.key.startswith("disturbance.torque_noise."):
            by_kind["noise"][name] = columns[:, j]
        elif v.key.startswith("initial."):
            by_kind["initial"][name] = columns[:, j]
        else:
            return None
    if by_kind["robot"] and (setup.plant.kind not in COMPILED_PLANTS
                             or getattr(setup.controller, "model", None) is None):
        return None
    if setup.scenario.controller_impl != "numba":
        return None
    n = columns.shape[0]
    ok = np.ones(n, dtype=bool)
    options = {}
    if by_kind["robot"]:
        rules = _rules(RobotParams)
        for name, col in by_kind["robot"].items():
            ok &= rules[name].holds(col)
        pp = pack_columns(setup.plant.robot, by_kind["robot"])
        ok &= pp[:, P_CHASSIS_MASS] > 0
        options["plant_rows"] = pp
    if by_kind["noise"]:
        rules = _rules(TorqueNoise)
        dp = np.tile(setup.torque_noise.pack(), (n, 1))
        for name, col in by_kind["noise"].items():
            ok &= rules[name].holds(col)
            dp[:, _NOISE_COLUMNS[name]] = col
        options["noise_rows"] = dp
    if by_kind["initial"]:
        initial = np.tile(np.array(setup.initial_state, dtype=float), (n, 1))
        for name, col in by_kind["initial"].items():
            initial[:, _INITIAL_ORDER.index(name)] = col
        for j, rule in enumerate(INITIAL_STATE.values()):
            ok &= rule.holds(initial[:, j])
        options["initial_state"] = initial
    return options, (None if ok.all() else int(np.argmin(ok)))


def run_components(setup: Setup, variations: list[Variation], values: list[float]):
    """(controller, plant, torque_noise, initial_state) of one run with its sampled values."""
    robot = setup.plant.robot
    model = setup.controller.model if hasattr(setup.controller, "model") else None
    ctrl_changes, robot_changes, model_changes, noise_changes = {}, {}, {}, {}
    initial = list(setup.initial_state)
    order = ("x_m", "y_m", "theta_rad", "v_m_s", "omega_rad_s")
    for v, value in zip(variations, values, strict=True):
        name = v.key.rsplit(".", 1)[1]
        if v.key.startswith("robot."):
            robot_changes[name] = value
        elif v.key.startswith("controller.model."):
            model_changes[name] = value
        elif v.key.startswith("controller."):
            ctrl_changes[name] = value
        elif v.key.startswith("disturbance.torque_noise."):
            noise_changes[name] = value
        else:
            initial[order.index(name)] = value
    if robot_changes:
        robot = dataclasses.replace(robot, **robot_changes)
    controller = setup.controller
    if model_changes:
        if model is None:
            raise UserError("controller.model: this controller has no model to vary")
        ctrl_changes["model"] = dataclasses.replace(model, **model_changes)
    if ctrl_changes:
        controller = dataclasses.replace(controller, **ctrl_changes)
    plant = dataclasses.replace(setup.plant, robot=robot) if robot_changes else setup.plant
    noise = (dataclasses.replace(setup.torque_noise, **noise_changes) if noise_changes
             else setup.torque_noise)
    if tuple(initial) != setup.initial_state:  # checked here, so the error names the run
        check_initial_state(np.array([initial]))
    return controller, plant, noise, tuple(initial)




def replay_overrides(setup: Setup, variations: list[Variation], values: list[float],
                     seed: int) -> list[str]:
    """--set assignments that make `syntrack run` repeat one run exactly.

    Besides the seed and the sampled values, every value the study resolved from the nominal
    scenario is pinned (see the module docstring): the controller's model of each varied
    `robot.*` key, and the resolved shaping bounds when shaping is on.
    """
    out = [f"seed={seed}"]
    model = getattr(setup.controller, "model", None)
    for v, value in zip(variations, values, strict=True):
        out.append(f"{v.key}={float(value)!r}")
        if v.key.startswith("robot.") and model is not None:
            name = v.key.rsplit(".", 1)[1]
            pinned = f"controller.model.{name}"
            if not any(w.key == pinned for w in variations):
                out.append(f"{pinned}={float(getattr(model, name))!r}")
    shaping = setup.scenario.shaping
    if shaping.enabled:
        out += [f"shaping.{k}={float(getattr(shaping, k))!r}" for k in SHAPING_BOUNDS]
    return out


# --- running a study -----------------------------------------------------------------------

FIRST_CHUNK_RUNS = 32  # short, so that the first progress comes early
MIN_CHUNK_RUNS, MAX_CHUNK_RUNS = 64, 4096
CHUNK_TARGET_S = 4.0  # later chunks are sized to take about this long
RESULT_COLUMNS = (
    *(f"{w}.{k}" for w in WINDOWS for k in METRIC_NAMES),
    "max_recovery_time_s", "unrecovered_slips", "diverged", "diverged_at_s", "divergence_cause",
)
"""runs.csv columns after run, seed and the varied keys (those of BatchResult.metric_rows)."""


def columns(variations: list[Variation]) -> list[str]:
    """The header of runs.csv for these variations."""
    return ["run", "seed", *(v.key for v in variations), *RESULT_COLUMNS]


# what the summary's exact percentiles and the distribution figure hold at once, per run: a
# metric column and the recovery times with their censoring flags, or the figure's six columns
SUMMARY_BYTES_PER_RUN = 48


def check_runs(n_runs, variations: list[Variation]) -> None:
    """Refuse a study whose --runs or --vary cannot be run (before any work)."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise UserError(f"--runs: expected an integer >= 1, got {n_runs!r}")
    need, have = SUMMARY_BYTES_PER_RUN * n_runs, available_memory_bytes()
    if need > 0.8 * have:  # refused before the study, not an out-of-memory after it
        raise UserError(f"--runs {n_runs}: the summary's exact statistics need "
                        f"{need / 2**30:.1f} GiB, more than the {have / 2**30:.1f} GiB of memory "
                        f"available; use fewer runs")
    keys = [v.key for v in variations]
    for key in keys:
        if keys.count(key) > 1:
            raise UserError(f"--vary {key}: given more than once")


def _named_components(setup: Setup, variations: list[Variation], i: int, seed: int,
                      values: list[float]):
    """run_components of run i, its error naming the run, its seed and its sampled values."""
    try:
        return run_components(setup, variations, values)
    except UserError as exc:
        sampled = dict(zip([v.key for v in variations], values, strict=True))
        raise UserError(f"--vary: run {i} (seed {seed}) sampled {sampled}: {exc}") from None


def check_first_run(setup: Setup, variations: list[Variation], master_seed: int) -> None:
    """Build run 0's components, simulating nothing: a sample that breaks a rule there is
    refused before a study says anything."""
    seed = run_seed(master_seed, 0)
    _named_components(setup, variations, 0, seed, sample_values(seed, variations))


_INT_COLUMNS = ("run", "seed", "unrecovered_slips")
_TEXT_COLUMNS = ("diverged", "divergence_cause")  # bools and texts (None: an empty field)
_CAUSE_TEXTS = tuple(DIVERGENCE_CAUSES.get(code) for code in range(max(DIVERGENCE_CAUSES) + 1))


def batch_columns(runs, seeds: list[int], values: list[list[float]],
                  batch: BatchResult) -> list:
    """The runs.csv columns of a batch (in the order of `columns(variations)`), each of shape
    (N,) and computed together: run, seed, unrecovered_slips int64; the sampled values, the
    metrics (NaN where a window has no value or it is not finite), max_recovery_time_s (NaN
    without slips or with one not recovered from) and diverged_at_s (NaN if it did not)
    float64; diverged bool; divergence_cause a TextColumn (None: it did not diverge)."""
    n = len(batch)
    metrics = window_metric_table(batch.acc).reshape(n, len(WINDOWS) * len(METRIC_NAMES))
    metrics[~np.isfinite(metrics)] = np.nan
    recovery = batch.recovery_s
    unrecovered = np.isnan(recovery).sum(axis=1)
    max_recovery = np.full(n, np.nan)
    recovered = (unrecovered == 0) & (recovery.shape[1] > 0)
    if recovered.any():
        max_recovery[recovered] = recovery[recovered].max(axis=1)
    diverged = batch.cause != 0
    sampled = np.array(values, dtype=float).reshape(n, len(values[0]) if n else 0)
    return [np.asarray(list(runs), dtype=np.int64), np.array(seeds, dtype=np.int64),
            *sampled.T, *metrics.T, max_recovery, unrecovered.astype(np.int64), diverged,
            np.where(diverged, batch.diverged_at_s, np.nan),
            TextColumn(batch.cause.astype(np.int64), _CAUSE_TEXTS)]


def _is_float_column(name: str) -> bool:
    return name not in _INT_COLUMNS and name not in _TEXT_COLUMNS


def column_rows(names: list[str], table: list) -> list[list]:
    """Rows of the columns of `batch_columns` (names: their header), as Python values: ints,
    floats (None for NaN), bools, and None or a string for divergence_cause."""
    cells = []
    for name, column in zip(names, table, strict=True):
        if isinstance(column, TextColumn):
            cells.append([column.cells[c] for c in column.codes.tolist()])
        elif _is_float_column(name):
            cells.append([None if x != x else x for x in column.tolist()])
        else:
            cells.append(column.tolist())
    return [list(row) for row in zip(*cells, strict=True)]


def rows_columns(rows: list[list]) -> list:
    """The columns of rows of `column_rows` (the inverse): what `columns_text` writes."""
    n_values = (len(rows[0]) if rows else 2 + len(RESULT_COLUMNS)) - 2 - len(RESULT_COLUMNS)
    names = ["run", "seed", *([""] * n_values), *RESULT_COLUMNS]
    table = []
    for j, name in enumerate(names):
        cells = [row[j] for row in rows]
        if name == "divergence_cause":
            texts = tuple(dict.fromkeys(cells))
            code = {text: k for k, text in enumerate(texts)}
            table.append(TextColumn(np.array([code[c] for c in cells], dtype=np.int64), texts))
        elif name == "diverged":
            table.append(np.array(cells, dtype=bool))
        elif _is_float_column(name):
            table.append(np.array([math.nan if x is None else x for x in cells], dtype=float))
        else:
            table.append(np.array(cells, dtype=np.int64))
    return table


def columns_text(table: list) -> str:
    """runs.csv lines of columns of `batch_columns` (csv.writer's text of the rows' values:
    None and NaN empty, floats by repr, ints, True/False, the cause's text): the one
    function that writes rows, in this process and in a campaign's workers (`csv_lines`)."""
    table = [TextColumn(c.codes, tuple("" if t is None else t for t in c.cells))
             if isinstance(c, TextColumn) else c for c in table]
    return table_csv_bytes(table).decode()


def chunk_columns(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                  stop: int) -> list:
    """The runs.csv columns (`batch_columns`) of runs start..stop-1, simulated together."""
    seeds, values, batch = _simulate_runs(setup, variations, master_seed, range(start, stop),
                                          record=False)
    return batch_columns(range(start, stop), seeds, values, batch)


def chunk_values(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                 stop: int) -> list[list]:
    """The rows of runs start..stop-1 (simulated together), one list per run in the order of
    `columns(variations)`: Python ints, floats (None where there is no value), bools and None
    or a string for divergence_cause."""
    return column_rows(columns(variations),
                       chunk_columns(setup, variations, master_seed, start, stop))


def csv_lines(rows: list[list]) -> str:
    """runs.csv lines of rows of `chunk_values` (None empty, floats by repr)."""
    return columns_text(rows_columns(rows)) if rows else ""


def csv_header(variations: list[Variation]) -> str:
    """The header line of runs.csv."""
    return ",".join(columns(variations)) + "\n"


def _chunk_text(setup: Setup, variations: list[Variation], master_seed: int, start: int,
                stop: int) -> str:
    """The runs.csv lines of runs start..stop-1 (simulated together), without header."""
    return columns_text(chunk_columns(setup, variations, master_seed, start, stop))


def _simulate_runs(setup: Setup, variations: list[Variation], master_seed: int, runs,
                   record: bool):
    """(seeds, sampled values, BatchResult) of the given run indices, simulated together."""
    runs = list(runs)
    seeds = run_seeds(master_seed, runs)
    values = sampled_rows(seeds, variations)
    packed = pack_runs(setup, variations, values)
    # a sample that breaks a rule: the per-run path below raises, naming the first such run
    if packed is not None and packed[1] is None:
        return seeds, values, setup.simulate_batch(record=record, seed=seeds, **packed[0])
    parts = [_named_components(setup, variations, i, seed, vals)
             for i, seed, vals in zip(runs, seeds, values, strict=True)]
    controllers, plants, noises, initials = (list(c) for c in zip(*parts, strict=True))
    batch = setup.simulate_batch(
        record=record, seed=seeds, initial_state=np.array(initials),
        controller=controllers, plant=plants, torque_noise=noises,
    )
    return seeds, values, batch


def _append_whole(file: io.RawIOBase, data: bytes) -> None:
    """Append data to an unbuffered file; if anything interrupts, cut the file back, so it
    never holds part of it."""
    committed = file.tell()
    try:
        view = memoryview(data)
        while view:
            view = view[file.write(view):]
    except BaseException:
        file.truncate(committed)
        file.seek(committed)
        raise


def _next_chunk(runs: int, elapsed_s: float) -> int:
    """Runs of the next chunk: about CHUNK_TARGET_S at the last chunk's rate."""
    if elapsed_s <= 0.0:
        return MAX_CHUNK_RUNS
    return int(min(MAX_CHUNK_RUNS, max(MIN_CHUNK_RUNS, runs * CHUNK_TARGET_S / elapsed_s)))


def run_study(setup: Setup, n_runs: int, master_seed: int, variations: list[Variation],
              rows_path: Path, progress: Callable[[int], None] | None = None, *,
              first_chunk_runs: int = FIRST_CHUNK_RUNS, chunk_runs: int | None = None) -> None:
    """Simulate n_runs of the scenario, metrics only, streaming runs.csv rows to rows_path.

    The file (created or replaced) gets its header, then each chunk's rows in run order in
    one write. The first chunk has `first_chunk_runs` runs; later ones `chunk_runs`, or by
    default a size that takes about CHUNK_TARGET_S (MIN_CHUNK_RUNS to MAX_CHUNK_RUNS).
    Chunking never changes a row. `progress(n)` is called after each chunk is written. If
    anything raises, the file holds exactly the completed chunks and the exception goes on.
    """
    check_runs(n_runs, variations)
    header = csv_header(variations)
    with open(rows_path, "wb", buffering=0) as file:
        _append_whole(file, header.encode())
        start, size = 0, max(1, first_chunk_runs)
        while start < n_runs:
            stop = min(n_runs, start + size)
            started = time.perf_counter()
            text = _chunk_text(setup, variations, master_seed, start, stop)
            _append_whole(file, text.encode())
            elapsed = time.perf_counter() - started
            if progress is not None:
                progress(stop - start)
            size = chunk_runs if chunk_runs is not None else _next_chunk(stop - start, elapsed)
            start = stop


def simulate_probe(setup: Setup, variations: list[Variation], master_seed: int, robots: int,
                   steps: int) -> None:
    """The first `steps` steps of run 0, as `robots` robots in one batch, metrics only,
    thrown away: what probe.measure times. Run 0 is the one check_first_run accepted, so the
    probe refuses nothing the study would not refuse as it does."""
    s = setup.scenario
    short = dataclasses.replace(setup, n_steps=steps, scenario=s.model_copy(update={
        "duration_s": steps * s.dt_s,
        "metrics": s.metrics.model_copy(update={"steady_from_s": 0.0})}))
    _simulate_runs(short, variations, master_seed, [0] * robots, record=False)


# --- sampled trajectories (--record-sample K) -----------------------------------------------

SAMPLE_PERIOD_S = 0.05  # samples.csv keeps a row per run every this many seconds (20 Hz)
RECORD_CHUNK_RUNS = 16  # recorded runs simulated together (each holds its whole time series)
SAMPLE_COLUMNS = ("run", "seed", "t_s", "x_m", "y_m", "theta_rad", "x_ref_m", "y_ref_m",
                  "position_error_m")


def sampled_runs(n_runs: int, k: int) -> list[int]:
    """The runs that --record-sample K keeps: K evenly spaced run indices, floor(j N / K) for
    j = 0 .. K-1 (run 0 first), so that they do not depend on the results."""
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= n_runs:
        raise UserError(f"--record-sample: expected an integer from 1 to --runs ({n_runs}), "
                        f"got {k!r}")
    return [j * n_runs // k for j in range(k)]


def record_samples(setup: Setup, variations: list[Variation], master_seed: int,
                   runs: list[int], path: Path) -> None:
    """Simulate the given runs again, recorded (the same runs as their rows of runs.csv: a
    run does not depend on its batch), and write their trajectories to `path` (samples.csv):
    SAMPLE_COLUMNS, one row per run every round(SAMPLE_PERIOD_S / dt) steps, up to where a
    diverged run stopped. Memory: RECORD_CHUNK_RUNS time series at a time."""
    import pandas as pd

    stride = max(1, round(SAMPLE_PERIOD_S / setup.scenario.dt_s))
    header = True
    with open(path, "w", newline="") as file:
        for start in range(0, len(runs), RECORD_CHUNK_RUNS):
            chunk = runs[start:start + RECORD_CHUNK_RUNS]
            seeds, _, batch = _simulate_runs(setup, variations, master_seed, chunk, record=True)
            frames = []
            for j, (i, seed) in enumerate(zip(chunk, seeds, strict=True)):
                run = batch.run(j)
                rows = slice(None, None, stride)
                columns = {name: run[name][rows] for name in SAMPLE_COLUMNS[2:]}
                n = len(columns["t_s"])
                frames.append(pd.DataFrame({"run": np.full(n, i), "seed": np.full(n, seed),
                                            **columns}))
            pd.concat(frames).to_csv(file, index=False, header=header)
            header = False


# --- reading and summarizing the rows ------------------------------------------------------

READ_CHUNK_ROWS = 100_000
SUMMARY_BUDGET_BYTES = 128 * 2**20  # metric columns held at once while summarizing
MAX_LISTED_SEEDS = 1000


def _complete_rows(rows_path: Path) -> int:
    """Rows of the file that end with a newline (a torn last line is left out)."""
    lines = 0
    with open(rows_path, "rb") as f:
        while block := f.read(1 << 24):
            lines += block.count(b"\n")
    return max(0, lines - 1)


def _chunks(rows_path: Path, columns: list[str] | None, n_rows: int):
    import pandas as pd

    if n_rows == 0:
        yield pd.read_csv(rows_path, usecols=columns, nrows=0)
        return
    # every float read back as written (pandas 3 parses exactly by default, and deprecates
    # the option; pandas 2's default parser can miss the last bit)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    yield from pd.read_csv(rows_path, usecols=columns, nrows=n_rows, chunksize=READ_CHUNK_ROWS,
                           **exact)


def _column_chunks(rows_path: Path, names: list[str], n_rows: int):
    """The named columns of the first n_rows rows of runs.csv, READ_CHUNK_ROWS rows at a
    time, without pandas (its import is most of a summary's time): dicts of arrays, run,
    seed and unrecovered_slips int64, diverged bool, every other float64 (NaN where empty,
    read back exactly: numpy parses with Python's correctly rounded float)."""
    with open(rows_path, newline="") as file:
        header = file.readline().rstrip("\n").split(",")
        where = [header.index(name) for name in names]
        last = len(header) - 1  # divergence_cause, the only field that may be quoted, is last
        left = n_rows
        while left > 0:
            lines = list(itertools.islice(file, min(left, READ_CHUNK_ROWS)))
            if not lines:  # fewer rows than counted: the file changed under us
                break
            left -= len(lines)
            fields = [line.rstrip("\n").split(",", last) for line in lines]
            chunk = {}
            for name, j in zip(names, where, strict=True):
                cells = [f[j] for f in fields]
                if name == "diverged":
                    chunk[name] = np.array(cells) == "True"
                elif name in _INT_COLUMNS:
                    chunk[name] = np.array(cells, dtype=np.int64)
                else:
                    chunk[name] = np.array([c or "nan" for c in cells], dtype=float)
            yield chunk


def read_rows(rows_path: Path, columns: list[str] | None = None):
    """runs.csv (its complete rows) as a pandas DataFrame, floats exactly as written."""
    import pandas as pd

    return pd.concat(list(_chunks(Path(rows_path), columns, _complete_rows(rows_path))),
                     ignore_index=True)


def _worst_in(chunk, best_rmse: float | None) -> int | None:
    """Index in chunk of its first diverged run, else of its largest steady position RMSE if
    that beats best_rmse (None: anything does); None otherwise."""
    diverged = chunk["diverged"]
    if diverged.any():
        return int(np.argmax(diverged))
    rmse = np.nan_to_num(chunk["steady.rmse_position_m"], nan=-math.inf)
    k = int(np.argmax(rmse))
    return k if best_rmse is None or rmse[k] > best_rmse else None


def summarize(rows_path: Path, variations: list[Variation], n_planned: int) -> dict:
    """The study's summary from the rows written to rows_path (complete or not).

    mean, std, p5, p50, p95, max of each metric over the runs that did not diverge
    (`max_recovery_time_s` with censoring, see the module docstring); diverged runs counted,
    the first MAX_LISTED_SEEDS of their seeds listed; the worst run (the first diverged, else
    the largest steady position RMSE) with its seed and sampled values. Memory: the file is
    read in chunks; at most SUMMARY_BUDGET_BYTES of metric values (or one column) are held.
    """
    rows_path = Path(rows_path)
    keys = [v.key for v in variations]
    n_rows = _complete_rows(rows_path)
    first = ["run", "seed", *keys, "diverged", "unrecovered_slips", "max_recovery_time_s",
             "steady.rmse_position_m"]
    # the metrics a pass holds (of at most n_rows runs); the first pass also reads `first`
    names = [f"{w}.{k}" for w in WINDOWS for k in METRIC_NAMES]
    per_pass = max(1, SUMMARY_BUDGET_BYTES // (8 * max(1, n_rows)))
    groups = [names[g:g + per_pass] for g in range(0, len(names), per_pass)]
    values: dict[str, list[np.ndarray]] = {name: [] for name in groups[0]}
    ok_parts, recovery_parts, censored_parts = [], [], []
    n_runs = n_diverged = n_unrecovered = 0
    seeds: list[int] = []
    worst, worst_rmse, worst_diverged = None, -math.inf, False
    for chunk in _column_chunks(rows_path, list(dict.fromkeys([*first, *groups[0]])), n_rows):
        n_runs += len(chunk["run"])
        diverged = chunk["diverged"]
        ok = ~diverged
        ok_parts.append(ok)
        for name in groups[0]:
            values[name].append(chunk[name][ok])
        n_diverged += int(diverged.sum())
        seeds += [int(s) for s in chunk["seed"][diverged][:MAX_LISTED_SEEDS - len(seeds)]]
        unrecovered = chunk["unrecovered_slips"][ok] > 0
        n_unrecovered += int(unrecovered.sum())
        times = chunk["max_recovery_time_s"][ok]
        has_slips = unrecovered | ~np.isnan(times)
        recovery_parts.append(times[has_slips])
        censored_parts.append(unrecovered[has_slips])
        if not worst_diverged:
            k = _worst_in(chunk, worst_rmse if worst is not None else None)
            if k is not None:
                worst_diverged = bool(diverged[k])
                worst_rmse = float(chunk["steady.rmse_position_m"][k])
                worst = {"run": int(chunk["run"][k]), "seed": int(chunk["seed"][k]),
                         "values": {key: float(chunk[key][k]) for key in keys}}
    ok = np.concatenate(ok_parts) if ok_parts else np.zeros(0, dtype=bool)
    stats = {}
    for g, group in enumerate(groups):
        if g > 0:
            values = {name: [] for name in group}
            offset = 0
            for chunk in _column_chunks(rows_path, group, n_rows):
                mask = ok[offset:offset + len(chunk[group[0]])]
                offset += len(mask)
                for name in group:
                    values[name].append(chunk[name][mask])
        for name in group:
            stats[name] = _stats(np.concatenate(values[name]) if values[name] else np.zeros(0))
            del values[name]
    stats["max_recovery_time_s"] = censored_stats(
        np.concatenate(recovery_parts) if recovery_parts else np.zeros(0),
        np.concatenate(censored_parts) if censored_parts else np.zeros(0, dtype=bool))
    return {
        "runs": n_runs,
        "runs_planned": n_planned,
        "complete": n_runs == n_planned,
        "varied": [v.text for v in variations],
        "metrics": stats,
        "diverged": {"count": n_diverged, "seeds": seeds},
        "unrecovered_slip_runs": n_unrecovered,
        "worst_run": worst,
    }
