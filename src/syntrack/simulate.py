"""The fixed-step, batched, compiled closed-loop simulator.

Per control step k (t_k = k dt, k = 0 .. n_steps):
  1. a slip scheduled at k jumps the pose (before anything sees it);
  2. the controller side runs (closed_loop.control_period): the torque noise for
     [t_k, t_k+1) is drawn from the robot's torque-noise stream, the sensors (with noise from
     their own stream) give the controller its view of the state, the controller commands,
     the delay line and the actuators turn the command into applied wheel torques, the
     sample is logged and the metrics accumulated;
  3. the plant advances one step (RK4 or explicit Euler) with torques and noise held, and the
     wheels turn by the distance travelled and the heading change.
A robot whose state turns non-finite or absurd is stopped and flagged with the time and cause
(divergence.DivergenceCause).

The plant seam: compiled plants (models.COMPILED_PLANTS, stepped by models.step_compiled_plant)
run in this compiled batch loop; plants stepped from Python (a `start_episode` method: MuJoCo,
later a hardware bridge) run in the one episode driver of episode.py, on the same records
(closed_loop.LoopParams, LoopSettings, results.RunOutcome) and the same controller side.

Robots of a batch run in parallel (numba prange) and independently: run i of a batch is the
same run alone, bit for bit. The loop runs window by window (trajectories.windows), each
window's reference evaluated alone, so a run with metrics only takes the same memory whatever
its duration; the windows depend on the number of steps alone, never on the batch.
The whole loop is compiled and cached on disk (numba cache=True), so a second process does
not compile again. The options are checked by the rules declared here (DURATION_S ..
INITIAL_STATE), which the scenario schema applies too: a file and a Python caller get the same
message for the same bad value.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence

import numpy as np

from syntrack import lanes
from syntrack.actuators import A_MAX_WHEEL_SPEED, A_MOTOR, Actuator
from syntrack.closed_loop import LoopParams, LoopSettings
from syntrack.constraints import NON_NEGATIVE, POSITIVE, Number, OneOf
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.divergence import (
    MAX_POSITION_M,
    MAX_SPEED_M_S,
    MAX_TURN_RATE_RAD_S,
    RUNNING,
)
from syntrack.episode import is_stepped, run_episodes
from syntrack.errors import UserError
from syntrack.metrics import N_ACC
from syntrack.models import COMPILED_PLANTS, INTEGRATORS, PLANT_KINEMATIC
from syntrack.pcg64 import N_STREAMS, SPAWN_KEYS
from syntrack.results import N_LOG, SIGNALS, BatchResult, RunOutcome, RunResult
from syntrack.scalar_loop import simulate_windows
from syntrack.seed_sequence import pcg64_states
from syntrack.sensors import SEN_DELAY, SEN_ESTIMATE, Sensors
from syntrack.trajectories import (
    N_REF,
    Reference,
    reference_table,
)

MAX_STEPS = 1e12  # about two days of one robot at this loop's speed
# A start heading beyond this is a mistake: it only loses precision (measured on paper-eight:
# the rounding of theta spoils the tracking from 1e14 rad, and the run diverges from 1e17 rad)
MAX_HEADING_RAD = 1e6

# The rules on simulate_batch's options, shared with the scenario schema (constraints.py).
DURATION_S = POSITIVE.within(1e-6, 1e9, "s")  # 1e9 s: about 32 years
DT_S = POSITIVE.within(1e-9, 1e4, "s")
SEED = Number(ge=0, integer=True)
INTEGRATOR = OneOf(tuple(INTEGRATORS))
# which implementation of the controller runs: the compiled kernels, or the C library in the
# loop (software in the loop, deploy/sil.py), double or float build
CONTROLLER_IMPL = OneOf(("numba", "c-double", "c-float"))
# the sines, cosines and hypot of a run: "poly", poly_trig's polynomials (within 1 ulp of libm
# per call; the effect on a run is bounded in tests/test_lanes.py), which only the SIMD lane
# loop runs (lanes.py); "libm", the reference, everywhere; "auto", poly for the robots the lanes
# run and libm for the others (what each robot used is BatchResult.transcendentals, (N,))
TRANSCENDENTALS = OneOf(("auto", "libm", "poly"))
STEADY_FROM_S = NON_NEGATIVE.within(0, 1e9, "s")
RECOVERY_THRESHOLD_M = POSITIVE.within(1e-9, 1e7, "m")
_DIVERGES = "where a run counts as diverged"
INITIAL_STATE = {  # (x, y, theta, v, omega): a start that would count as diverged is refused
    "x_m": Number(ge=-MAX_POSITION_M, le=MAX_POSITION_M, note=_DIVERGES),
    "y_m": Number(ge=-MAX_POSITION_M, le=MAX_POSITION_M, note=_DIVERGES),
    "theta_rad": Number(ge=-MAX_HEADING_RAD, le=MAX_HEADING_RAD,
                        note="a heading far from (-pi, pi] only loses precision"),
    "v_m_s": Number(ge=-MAX_SPEED_M_S, le=MAX_SPEED_M_S, note=_DIVERGES),
    "omega_rad_s": Number(ge=-MAX_TURN_RATE_RAD_S, le=MAX_TURN_RATE_RAD_S, note=_DIVERGES),
}


def step_count(duration_s: float, dt_s: float) -> int:
    """Number of steps of dt_s in duration_s; refuses a duration that is not a whole number."""
    duration_s = DURATION_S.check("duration_s", duration_s)
    dt_s = DT_S.check("dt_s", dt_s)
    if dt_s > duration_s:
        raise UserError(f"dt_s: {dt_s} s is longer than duration_s = {duration_s} s")
    steps = duration_s / dt_s
    if not steps <= MAX_STEPS:  # also inf, when dt_s is subnormal
        raise UserError(f"duration_s/dt_s: {steps:.3g} steps, more than the {MAX_STEPS:.0e} a "
                        f"run may have")
    n = round(steps)
    if abs(n * dt_s - duration_s) > 1e-9 * duration_s:
        raise UserError(
            f"duration_s: {duration_s} s is not a whole number of steps of dt_s = {dt_s} s "
            f"({duration_s / dt_s:.4g} steps)"
        )
    return n


def check_metrics(duration_s: float, steady_from_s: float, recovery_threshold_m: float) -> None:
    """Refuse a steady window that starts at or after the end, or a bad recovery threshold."""
    steady_from_s = STEADY_FROM_S.check("metrics.steady_from_s", steady_from_s)
    RECOVERY_THRESHOLD_M.check("metrics.recovery_threshold_m", recovery_threshold_m)
    if steady_from_s >= duration_s:
        raise UserError(
            f"metrics.steady_from_s: {steady_from_s} s is not before the end of the run "
            f"(duration_s = {duration_s} s)"
        )


def refuse_no_ops(controller, plant, torque_noise: TorqueNoise) -> None:
    """Refuse combinations that would silently do nothing, naming both keys."""
    kinematic = plant.kind == PLANT_KINEMATIC
    if not kinematic and not controller.produces_torque:
        raise UserError('controller.kind: the kinematic controller makes no torques; use '
                        'plant = "kinematic"')
    if kinematic and controller.produces_torque:
        raise UserError('controller.kind: a torque controller has no effect on plant = '
                        '"kinematic", which follows the velocity command and never applies '
                        'torques; use controller.kind = "kinematic" or plant = "dynamic"')
    if kinematic and torque_noise.enabled:
        raise UserError('disturbance.torque_noise.enabled: torque noise has no effect on '
                        'plant = "kinematic", which never applies torques; set it to false')


def check_initial_state(s: np.ndarray) -> None:
    """Refuse a start, shape (N, 5), that breaks a rule of INITIAL_STATE (naming the key)."""
    for j, (name, rule) in enumerate(INITIAL_STATE.items()):
        bad = ~rule.holds(s[:, j])
        if bad.any():
            rule.check(f"initial.{name}", float(s[np.argmax(bad), j]))


def available_memory_bytes() -> int:
    """Memory available to this process now (MemAvailable), or total RAM if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


# Writing one recorded run out (`syntrack run`): a column of every signal, and the copies the
# CSV writer and the figures make (about 14 columns; plotting clears each figure once saved);
# and what the writers and matplotlib take whatever the length. Measured as the peak RSS of a
# fresh process (tests/test_soak.py, glibc's mmap threshold fixed): 640 B per sample and 8 MiB
# (32.7 MiB at 40 001 samples, 79.5 MiB at 120 001).
WRITTEN_COLUMNS = len(SIGNALS) + 14
WRITE_BASE_BYTES = 8 * 2**20


def memory_needed_bytes(n_robots: int, n_samples: int) -> int:
    """Peak memory [bytes] of n_robots recorded runs of n_samples each, one of them then written
    out: every robot's log (N_LOG signals), the reference table and time grid they share, and
    the written run's columns."""
    per_sample = 8 * (n_robots * N_LOG + N_REF + 1 + WRITTEN_COLUMNS)
    return per_sample * n_samples + WRITE_BASE_BYTES


def check_memory(n_robots: int, n_samples: int) -> None:
    """Refuse recorded time series that would not fit in memory once written out."""
    need = memory_needed_bytes(n_robots, n_samples)
    have = available_memory_bytes()
    if need > 0.8 * have:
        raise UserError(
            f"duration_s/dt_s: the time series of {n_robots} run(s) of {n_samples} samples "
            f"(what `run` writes, and `montecarlo` for its worst run) needs "
            f"{need / 2**30:.1f} GiB, more than the {have / 2**30:.1f} GiB of memory available"
        )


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


def _odometry_geometry(controller, plant) -> tuple[float, float]:
    """(R, l) the odometry believes: the controller's model, else the plant's robot."""
    robot = getattr(controller, "model", None) or plant.robot
    return robot.wheel_radius_m, robot.half_track_m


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


def simulate_batch(
    reference: Reference,
    controller,
    plant,
    *,
    initial_state=(0.0, 0.0, 0.0, 0.0, 0.0),
    torque_noise: TorqueNoise | Sequence[TorqueNoise] | None = None,
    slips: Slips | None = None,
    seed: int | Sequence[int] = 0,
    duration_s: float = 100.0,
    dt_s: float = 0.005,
    integrator: str = "rk4",
    record: bool = True,
    steady_from_s: float = 0.0,
    recovery_threshold_m: float = 0.05,
    actuator: Actuator | Sequence[Actuator] | None = None,
    sensors: Sensors | Sequence[Sensors] | None = None,
    controller_impl: str = "numba",
    plant_rows: np.ndarray | None = None,
    noise_rows: np.ndarray | None = None,
    transcendentals: str = "auto",
) -> BatchResult:
    """Simulate a batch of N closed-loop runs on one reference.

    `controller`, `plant`, `torque_noise`, `actuator`, `sensors` and `seed` are one object
    (shared) or a sequence of N; `initial_state` has shape (5,) / (3,) or (N, 5) / (N, 3)
    (x [m], y [m], theta [rad], v [m/s], omega [rad/s]). All controllers share one kind, all
    plants one kind. With record=False only metrics are kept, memory does not grow with the
    duration, and the result's t_s and reference_table are empty. Combinations that would
    silently do nothing are refused (refuse_no_ops). A plant stepped from Python (MuJoCo) runs
    its robots one after the other, in the episode driver (episode.py); so does every plant
    with controller_impl "c-double" or "c-float", the C library in the loop (deploy/sil.py).

    plant_rows, noise_rows: N runs already packed, (N, width) float64, in place of each run's
    plant.pack() / torque_noise.pack() (Monte Carlo packs its sampled columns so, without an
    object per run: montecarlo.pack_runs); the objects given then only say the kinds and
    options. Only for compiled plants and the numba controller.
    transcendentals: "auto" (poly_trig's polynomials for the robots the SIMD lane loop runs,
    lanes.covered_robots, and libm for the others: a batch mixing both runs the two groups
    apart, so each robot's result is the one it has alone), "libm" (the reference), or "poly"
    (refused unless the lanes run every robot). The result's `transcendentals`, (N,), says what
    each robot used.
    """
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

    controllers = batches["controller"] * (n if len(batches["controller"]) == 1 else 1)
    sensor_rows = _rows(
        list(zip(batches["sensors"] * (n if len(batches["sensors"]) == 1 else 1), controllers,
                 batches["plant"] * (n if len(batches["plant"]) == 1 else 1), strict=True)),
        n, lambda scp: scp[0].pack(dt_s, *_odometry_geometry(scp[1], scp[2])),
        key=lambda scp: tuple(map(id, scp)))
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
    outside_loop = stepped or controller_impl != "numba"
    stages = robot_stages(params.sp, params.ap)
    if transcendentals == "auto" and not outside_loop:
        in_lanes = lanes.covered_robots(int(plant0.kind), int(ctrl0.kind),
                                        INTEGRATORS[integrator], params.cp, stages)
        if in_lanes.any() and not in_lanes.all():
            # each robot's arithmetic is its own (poly where the lanes could run it alone),
            # whatever else is in its batch: the two groups run apart, one after the other,
            # each copied into the whole batch's arrays as it ends
            groups = (np.flatnonzero(in_lanes), np.flatnonzero(~in_lanes))
            if record:
                check_memory(n + max(map(len, groups)), n_steps + 1)
            merged = None
            for idx in groups:
                group = {name: _pick(items, idx) for name, items in batches.items()}
                part = simulate_batch(
                    reference, initial_state=s_init[idx], slips=slips, duration_s=duration_s,
                    dt_s=dt_s, integrator=integrator, record=record, steady_from_s=steady_from_s,
                    recovery_threshold_m=recovery_threshold_m, controller_impl=controller_impl,
                    plant_rows=None if plant_rows is None else plant_rows[idx],
                    noise_rows=None if noise_rows is None else noise_rows[idx],
                    transcendentals=transcendentals, **group)
                merged = _merged_into(merged, n, idx, part)
            return merged
    lanes_run = not outside_loop and lanes.covers(int(plant0.kind), int(ctrl0.kind),
                                                  INTEGRATORS[integrator], params.cp,
                                                  bool(stages.any()))

    log = np.full((n, n_steps + 1, N_LOG) if record else (1, 1, N_LOG), np.nan)
    acc = np.zeros((n, 2, N_ACC))
    recovery = np.full((n, slip_steps.shape[0]), np.nan)
    n_valid = np.zeros(n, dtype=np.int64)
    cause = np.full(n, RUNNING, dtype=np.int64)
    diverged_at = np.zeros(n)
    settings = LoopSettings(
        slip_steps=slip_steps, slip_dx_m=float(slips.dx_m), slip_dy_m=float(slips.dy_m),
        dt_s=float(dt_s), n_steps=np.int64(n_steps),
        integrator=np.int64(INTEGRATORS[integrator]), steady_step=np.int64(steady_step),
        recovery_threshold_m=float(recovery_threshold_m), record=bool(record),
    )
    outcome = RunOutcome(log=log, acc=acc, recovery_s=recovery, n_valid=n_valid, cause=cause,
                         diverged_at_s=diverged_at)
    used = _transcendentals_used(transcendentals, lanes_run)
    if controller_impl != "numba":  # the C library in the loop, in the episode driver
        from syntrack.deploy.sil import run_c_episodes

        ref_table = reference_table(reference, dt_s, n_steps)
        run_c_episodes(controller_impl, batches["plant"] * (n if len(batches["plant"]) == 1
                                                            else 1), ref_table,
                       np.int64(ctrl0.kind), params, rng, s_init, settings, outcome)
    elif stepped:  # one robot after the other, in the episode driver
        ref_table = reference_table(reference, dt_s, n_steps)
        run_episodes(batches["plant"] * (n if len(batches["plant"]) == 1 else 1), ref_table,
                     np.int64(ctrl0.kind), params, rng, s_init, settings, outcome)
    else:
        ref_table = simulate_windows(reference, np.int64(plant0.kind), np.int64(ctrl0.kind),
                                      params, rng, s_init, settings, outcome,
                                      bool(stages.any()), lanes_run, used)
    t_s = np.arange(n_steps + 1) * dt_s if record else np.zeros(0)
    return BatchResult(
        t_s=t_s,
        reference_table=ref_table,
        log=log if record else None,
        acc=acc,
        recovery_s=recovery,
        n_valid=n_valid,
        cause=cause,
        diverged_at_s=diverged_at,
        dt_s=float(dt_s),
        duration_s=float(duration_s),
        slip_times_s=slip_steps * dt_s,
        steady_from_s=float(steady_from_s),
        transcendentals=np.full(n, used),
    )


def _pick(items: list, idx: np.ndarray) -> list:
    """The items of robots idx of a batch given one item (shared) or one per robot."""
    return [items[i % len(items)] for i in idx]


def _merged_into(merged: BatchResult | None, n: int, idx: np.ndarray,
                 part: BatchResult) -> BatchResult:
    """`part`, the BatchResult of robots idx of a batch of n, copied into `merged` (made from
    the first part: its per-robot arrays of n robots, the batch's own fields)."""
    names = ("acc", "recovery_s", "n_valid", "cause", "diverged_at_s", "transcendentals",
             *(("log",) if part.log is not None else ()))
    if merged is None:
        merged = dataclasses.replace(part, **{
            name: np.empty((n, *getattr(part, name).shape[1:]), dtype=getattr(part, name).dtype)
            for name in names})
    for name in names:
        getattr(merged, name)[idx] = getattr(part, name)
    return merged


def robot_stages(sp: np.ndarray, ap: np.ndarray) -> np.ndarray:
    """(N,) bool: whether each robot (its sensor rows sp, actuator rows ap) uses the sensors'
    estimate, a delay, or an actuator beyond the torque limit (the stages
    closed_loop.control_period_at leaves out when none does)."""
    return ((sp[:, SEN_ESTIMATE] != 0.0) | (sp[:, SEN_DELAY] != 0.0)
            | (ap[:, A_MOTOR] != 0.0) | (ap[:, A_MAX_WHEEL_SPEED] < math.inf))


def _transcendentals_used(asked: str, lanes_run: bool) -> str:
    """"libm" or "poly": what a batch computes with, given whether the lane loop runs it.
    "poly" where it does not is refused (it would silently be libm); "auto" is poly where
    it does."""
    if asked == "libm":
        return "libm"
    if lanes_run:
        return "poly"
    if asked == "poly":
        raise UserError('transcendentals: "poly" runs only in the SIMD lane loop (dynamic plant, '
                        'rk4, cascade-synergetic with analytic rates, no shaping, sensor, delay '
                        'or actuator model), and not every robot of this batch runs there; use '
                        '"libm" or "auto"')
    return "libm"


def transcendentals_used(asked: str, controller, plant, *, integrator: str = "rk4",
                         controller_impl: str = "numba", actuator: Actuator | None = None,
                         sensors: Sensors | None = None, dt_s: float = 0.005) -> str:
    """What a run of these components computes its sines, cosines and hypot with, "libm" or
    "poly", decided before it runs (as simulate_batch decides it); "poly" where the SIMD
    lanes would not run is refused."""
    TRANSCENDENTALS.check("transcendentals", asked)
    actuator = Actuator() if actuator is None else actuator
    sensors = Sensors() if sensors is None else sensors
    stages = robot_stages(sensors.pack(dt_s, *_odometry_geometry(controller, plant))[None, :],
                          actuator.pack()[None, :])
    lanes_run = (not is_stepped(plant) and controller_impl == "numba"
                 and lanes.covers(int(plant.kind), int(controller.kind),
                                  INTEGRATORS[integrator], controller.pack()[None, :],
                                  bool(stages[0])))
    return _transcendentals_used(asked, lanes_run)


def simulate(reference: Reference, controller, plant, **options) -> RunResult:
    """Simulate one run (see `simulate_batch` for the options); the result of run 0."""
    return simulate_batch(reference, controller, plant, record=True, **options).run(0)

