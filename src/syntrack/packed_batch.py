"""A batch of runs validated and packed (PackedBatch), ready for a back-end: pack_batch checks
simulate_batch's inputs, broadcasts the shared ones to the batch's N robots, and packs every
robot's rows (closed_loop.LoopParams), the batch's settings (closed_loop.LoopSettings), its
PCG64 streams and its starts. Objects a batch shares are packed and checked once.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from syntrack.actuators import A_MAX_WHEEL_SPEED, A_MOTOR, Actuator
from syntrack.closed_loop import LoopParams, LoopSettings
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.divergence import RUNNING
from syntrack.episode import is_stepped
from syntrack.errors import UserError
from syntrack.memory_budget import check_memory
from syntrack.metrics import N_ACC
from syntrack.models import COMPILED_PLANTS, INTEGRATORS
from syntrack.pcg64 import N_STREAMS, SPAWN_KEYS
from syntrack.results import N_LOG, BatchResult, RunOutcome
from syntrack.run_options import (
    CONTROLLER_IMPL,
    INITIAL_STATE,
    INTEGRATOR,
    SEED,
    TRANSCENDENTALS,
    check_initial_state,
    check_metrics,
    refuse_no_ops,
    step_count,
)
from syntrack.seed_sequence import pcg64_states
from syntrack.sensors import SEN_DELAY, SEN_ESTIMATE, Sensors


@dataclasses.dataclass(frozen=True, eq=False)  # its arrays have no one truth value
class PackedBatch:
    """N runs on one reference, checked and packed: what a back-end runs.

    params: every robot's rows, (N, width) each; settings: what the robots share (the slips,
    the time grid, the integrator's code, record); rng: the PCG64 streams, (N, N_STREAMS, 4)
    uint64; s_init: the starts, (N, 5) (x [m], y [m], theta [rad], v [m/s], omega [rad/s]);
    plants: each robot's plant object (the episode drivers step them), shared ones repeated;
    plant_kind, ctrl_kind: the batch's one plant and controller kind; stepped: whether the
    plants are stepped from Python (episode.is_stepped). The options as simulate_batch was
    given them: dt_s, duration_s, steady_from_s [s], integrator (a name of
    models.INTEGRATORS), controller_impl, transcendentals (as asked).
    """

    n: int
    params: LoopParams
    settings: LoopSettings
    rng: np.ndarray
    s_init: np.ndarray
    plants: list
    plant_kind: int
    ctrl_kind: int
    stepped: bool
    dt_s: float
    duration_s: float
    steady_from_s: float
    integrator: str
    controller_impl: str
    transcendentals: str

    def robots(self, idx: np.ndarray) -> PackedBatch:
        """The batch of robots idx (indices into this one), their rows as packed here."""
        return dataclasses.replace(
            self, n=len(idx), params=LoopParams(*(rows[idx] for rows in self.params)),
            rng=self.rng[idx], s_init=self.s_init[idx], plants=[self.plants[i] for i in idx])

    def new_outcome(self) -> RunOutcome:
        """What a back-end writes, not written yet: the log (N, n_steps + 1, N_LOG) when
        recorded (else one row), the accumulators (N, 2, N_ACC), the recovery times
        (N, n_slips) NaN, n_valid, cause RUNNING and diverged_at_s (N,)."""
        n, n_steps, record = self.n, int(self.settings.n_steps), self.settings.record
        return RunOutcome(
            log=np.full((n, n_steps + 1, N_LOG) if record else (1, 1, N_LOG), np.nan),
            acc=np.zeros((n, 2, N_ACC)),
            recovery_s=np.full((n, self.settings.slip_steps.shape[0]), np.nan),
            n_valid=np.zeros(n, dtype=np.int64), cause=np.full(n, RUNNING, dtype=np.int64),
            diverged_at_s=np.zeros(n))

    def result(self, outcome: RunOutcome, ref_table: np.ndarray, used: str) -> BatchResult:
        """The batch's BatchResult from its written outcome, the reference table it ran on
        (empty when not recorded) and what it computed with, "libm" or "poly"."""
        n_steps, record = int(self.settings.n_steps), self.settings.record
        return BatchResult(
            t_s=np.arange(n_steps + 1) * self.dt_s if record else np.zeros(0),
            reference_table=ref_table,
            log=outcome.log if record else None,
            acc=outcome.acc,
            recovery_s=outcome.recovery_s,
            n_valid=outcome.n_valid,
            cause=outcome.cause,
            diverged_at_s=outcome.diverged_at_s,
            dt_s=float(self.dt_s),
            duration_s=float(self.duration_s),
            slip_times_s=self.settings.slip_steps * self.dt_s,
            steady_from_s=float(self.steady_from_s),
            transcendentals=np.full(self.n, used),
        )


def robot_stages(sp: np.ndarray, ap: np.ndarray) -> np.ndarray:
    """(N,) bool: whether each robot (its sensor rows sp, actuator rows ap) uses the sensors'
    estimate, a delay, or an actuator beyond the torque limit (the stages
    closed_loop.control_period_at leaves out when none does)."""
    return ((sp[:, SEN_ESTIMATE] != 0.0) | (sp[:, SEN_DELAY] != 0.0)
            | (ap[:, A_MOTOR] != 0.0) | (ap[:, A_MAX_WHEEL_SPEED] < math.inf))


def sensor_row(sensors: Sensors, controller, plant, dt_s: float) -> np.ndarray:
    """The sensors' packed row for a robot, with the (R, l) its odometry believes: the
    controller's model, else the plant's robot."""
    robot = getattr(controller, "model", None) or plant.robot
    return sensors.pack(dt_s, robot.wheel_radius_m, robot.half_track_m)


def pack_batch(controller, plant, *, initial_state, torque_noise, slips, seed, duration_s,
               dt_s, integrator, record, steady_from_s, recovery_threshold_m, actuator,
               sensors, controller_impl, plant_rows, noise_rows,
               transcendentals) -> PackedBatch:
    """simulate_batch's inputs (its arguments, defaults applied) checked in its order, each
    mistake a UserError naming its key, and packed."""
    INTEGRATOR.check("integrator", integrator)
    CONTROLLER_IMPL.check("controller_impl", controller_impl)
    TRANSCENDENTALS.check("transcendentals", transcendentals)
    n_steps = step_count(duration_s, dt_s)
    check_metrics(duration_s, steady_from_s, recovery_threshold_m)
    noise = TorqueNoise(enabled=False) if torque_noise is None else torque_noise
    batches = {
        "controller": _batch("controller", controller),
        "plant": _batch("plant", plant),
        "torque_noise": _batch("torque_noise", noise),
        "seed": _batch("seed", seed),
        "actuator": _batch("actuator", Actuator() if actuator is None else actuator),
        "sensors": _batch("sensors", Sensors() if sensors is None else sensors),
    }
    n = _broadcast(batches)
    for name in ("controller", "plant"):
        kinds = {item.kind for item in batches[name]}
        if len(kinds) != 1:
            raise UserError(f"{name}: a batch must use one {name} kind")
    ctrl0, plant0 = batches["controller"][0], batches["plant"][0]
    stepped = is_stepped(plant0)  # the plant seam: compiled, or stepped from Python
    if any(is_stepped(p) != stepped for p in batches["plant"]):
        raise UserError("plant: a batch must not mix compiled plants and plants stepped from "
                        "Python")
    if not stepped and plant0.kind not in COMPILED_PLANTS:
        raise UserError(f"plant: kind {plant0.kind} is neither a compiled plant "
                        f"(models.COMPILED_PLANTS) nor stepped from Python (start_episode)")
    if (plant_rows is not None or noise_rows is not None) and (
            stepped or controller_impl != "numba"):
        raise UserError("plant_rows/noise_rows: only for compiled plants and controller_impl "
                        "'numba'")
    for ctrl in _distinct(batches["controller"])[0]:
        ctrl.shaping.check_step(dt_s)
    for noise_i in _distinct(batches["torque_noise"])[0]:
        refuse_no_ops(ctrl0, plant0, noise_i)
    seeds = [SEED.check("seed", s) for s in batches["seed"]]
    rng = np.broadcast_to(_rng_rows(seeds), (n, N_STREAMS, 4)).copy()
    s_init = _initial_rows(initial_state, n)

    if record:
        check_memory(n, n_steps + 1)
    slips = Slips(enabled=False) if slips is None else slips
    slip_steps = slips.steps(dt_s, n_steps)
    steady_step = math.ceil(steady_from_s / dt_s - 1e-9)

    each = {name: batches[name] * (n if len(batches[name]) == 1 else 1)  # N items
            for name in ("sensors", "controller", "plant")}
    sensor_rows = _rows(
        list(zip(each["sensors"], each["controller"], each["plant"], strict=True)), n,
        lambda scp: sensor_row(*scp, dt_s), key=lambda scp: tuple(map(id, scp)))
    pp = _rows(batches["plant"], n, lambda p: p.pack())
    dp = _rows(batches["torque_noise"], n, lambda d: d.pack())
    _packed_rows(plant_rows, "plant_rows", n, pp.shape[1])
    _packed_rows(noise_rows, "noise_rows", n, dp.shape[1])
    params = LoopParams(
        pp=pp if plant_rows is None else np.ascontiguousarray(plant_rows),
        cp=_rows(batches["controller"], n, lambda c: c.pack()),
        dp=dp if noise_rows is None else np.ascontiguousarray(noise_rows), sp=sensor_rows,
        ap=_rows(batches["actuator"], n, lambda a: a.pack()),
    )
    settings = LoopSettings(
        slip_steps=slip_steps, slip_dx_m=float(slips.dx_m), slip_dy_m=float(slips.dy_m),
        dt_s=float(dt_s), n_steps=np.int64(n_steps),
        integrator=np.int64(INTEGRATORS[integrator]), steady_step=np.int64(steady_step),
        recovery_threshold_m=float(recovery_threshold_m), record=bool(record),
    )
    return PackedBatch(
        n=n, params=params, settings=settings, rng=rng, s_init=s_init, plants=each["plant"],
        plant_kind=plant0.kind, ctrl_kind=ctrl0.kind, stepped=stepped, dt_s=dt_s,
        duration_s=duration_s, steady_from_s=steady_from_s, integrator=integrator,
        controller_impl=controller_impl, transcendentals=transcendentals)


def _batch(name: str, value) -> list:
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if not items:
        raise UserError(f"{name}: empty batch")
    return items


def _broadcast(items: dict[str, list]) -> int:
    n = max(len(v) for v in items.values())
    for name, v in items.items():
        if len(v) not in (1, n):
            raise UserError(f"{name}: batch of {len(v)}, but another input has {n}")
    return n


def _distinct(items: list, key=id) -> tuple[list, list[int]]:
    """(the distinct items, by identity (key), in first-seen order; each item's index among
    them): a batch that shares one object packs and checks it once."""
    index_of: dict = {}
    distinct, index = [], []
    for item in items:
        j = index_of.setdefault(key(item), len(distinct))
        if j == len(distinct):
            distinct.append(item)
        index.append(j)
    return distinct, index


def _rows(items: list, n: int, pack, key=id) -> np.ndarray:
    distinct, index = _distinct(items, key)
    rows = np.stack([pack(item) for item in distinct])[index]
    return np.broadcast_to(rows, (n, rows.shape[1])).copy()


def _packed_rows(rows: np.ndarray | None, name: str, n: int, width: int) -> None:
    """Refuse given rows (plant_rows, noise_rows) that are not (n, width) floats."""
    if rows is not None and (rows.dtype.kind != "f" or rows.shape != (n, width)):
        raise UserError(f"{name}: expected shape ({n}, {width}) floats, got {rows.shape} "
                        f"{rows.dtype}")


def _rng_rows(seeds: list[int]) -> np.ndarray:
    """Every robot's PCG64 streams, (N, N_STREAMS, 4) uint64: row j of robot i is
    pcg64.pcg64_state(seeds[i], j), computed for all seeds at once (seed_sequence)."""
    distinct, index = np.unique(np.array(seeds, dtype=object), return_inverse=True)
    rng = np.stack([pcg64_states([int(s) for s in distinct], key) for key in SPAWN_KEYS],
                   axis=1)
    return rng[index.reshape(-1)]


def _check_initial_values(initial_state) -> None:
    """Each value of a start given as Python objects, by its key's rule (a float array, the
    fast path, is checked by check_initial_state)."""
    try:
        rows = np.asarray(initial_state, dtype=object)
    except ValueError:  # ragged
        return
    if rows.ndim in (1, 2) and rows.shape[-1] in (3, 5):
        for row in rows.reshape(-1, rows.shape[-1]):
            for (name, rule), value in zip(INITIAL_STATE.items(), row, strict=False):
                rule.check(f"initial.{name}", value)


def _initial_rows(initial_state, n: int) -> np.ndarray:
    if not (isinstance(initial_state, np.ndarray) and initial_state.dtype.kind == "f"):
        _check_initial_values(initial_state)
    try:
        s = np.asarray(initial_state, dtype=float)
    except (TypeError, ValueError):
        s = np.zeros((0, 0))  # the shape check below says what is wrong
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] not in (3, 5):
        raise UserError(
            f"initial_state: expected (x, y, theta[, v, omega]) per run, got shape {s.shape}"
        )
    if s.shape[1] == 3:
        s = np.concatenate([s, np.zeros((s.shape[0], 2))], axis=1)
    check_initial_state(s)
    if s.shape[0] not in (1, n):
        raise UserError(f"initial_state: batch of {s.shape[0]}, but another input has {n}")
    return np.broadcast_to(s, (n, 5)).copy()
