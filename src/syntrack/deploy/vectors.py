"""Golden vectors: every control step's controller inputs and outputs from the numba kernels,
for the C library's test runner (c/tests/runner.c).

A scenario is simulated as usual; then the controller side is run again step by step on the
recorded reference and state, through the very kernels the simulator runs
(dispatch.control_step, models.wheel_torques, actuators.clip_torque), with the controller's
memory before and after each step. The replay is checked against the simulator's own log
(the errors, commands and torques must be the same bits), so the vectors are what the
simulator computed. Rows kept: the first `head` steps, then `pairs` pairs of consecutive steps
spread evenly over the rest of the run, pairs where a torque was limited and, for the integral
kinds, pairs where anti-windup held the integrators (the runner
carries its own memory through consecutive rows and loads the file's at a gap).

File format (text, one record a line): `syntrack-vectors 1`, `scenario NAME`,
`trajectory KIND AMPLITUDE FREQUENCY` (or `trajectory other`), `config MEMBER VALUE` for each
syn_config_t member (deploy/config.py), `columns ...`, then `row` lines of COLUMNS numbers
(Python's shortest round-trip repr, which strtod reads back exactly).
"""

from __future__ import annotations

import numpy as np

from syntrack.actuators import clip_torque
from syntrack.controllers.dispatch import control_step
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.controllers.synergetic_bounded import CTRL_CASCADE_SYNERGETIC_BOUNDED
from syntrack.controllers.synergetic_integral import CTRL_CASCADE_SYNERGETIC_INTEGRAL
from syntrack.deploy.config import of_setup
from syntrack.errors import UserError
from syntrack.models import wheel_torques
from syntrack.results import (
    LOG_ETHETA,
    LOG_EX,
    LOG_EY,
    LOG_OMEGA,
    LOG_OMEGAC,
    LOG_TAU_L_CMD,
    LOG_TAU_R_CMD,
    LOG_THETA,
    LOG_V,
    LOG_V_LYAP,
    LOG_VC,
    LOG_X,
    LOG_Y,
)
from syntrack.robot import P_MAX_WHEEL_TORQUE
from syntrack.trajectories import FigureEight, Square

REF = ("x_r", "y_r", "theta_r", "v_r", "omega_r", "dv_r", "domega_r")
MEAS = ("x", "y", "theta", "v", "omega")
MEMORY = ("prev_v_c", "prev_omega_c", "has_prev", "int_v", "int_omega", "shaped_v",
          "shaped_omega", "shaped_init")  # layout.py S_* order
OUT = ("e_x", "e_y", "e_theta", "v_c", "omega_c", "tau_right_cmd", "tau_left_cmd",
       "tau_right", "tau_left", "lyapunov", "saturated")
COLUMNS = ("k", *REF, *MEAS, *(f"{m}_before" for m in MEMORY), *OUT,
           *(f"{m}_after" for m in MEMORY))


def _refuse_unsupported(setup) -> None:
    sensors = setup.sensors
    if sensors.source != "true" or sensors.delay_steps != 0:
        raise UserError("sensor: the vectors take the controller's input as the true state; "
                        "use sensor.source = \"true\" and sensor.delay_steps = 0")


def replay(setup):
    """(rows, shape (n_valid, len(COLUMNS)), the scenario's config fields): the controller side
    of every step of the scenario's run, from the numba kernels."""
    _refuse_unsupported(setup)
    fields = of_setup(setup)
    # libm: the kernels replayed below, and the C library, call libm ("auto" may be poly)
    batch = setup.simulate_batch(record=True, transcendentals="libm")
    n = int(batch.n_valid[0])
    log, ref = batch.log[0], batch.reference_table
    controller = setup.controller
    kind, cp, dt_s = np.int64(controller.kind), controller.pack(), float(setup.scenario.dt_s)
    limit = float(setup.plant.pack()[P_MAX_WHEEL_TORQUE])
    cs = np.zeros(N_CTRL_STATE)
    rows = np.empty((n, len(COLUMNS)))
    for k in range(n):
        meas = log[k, [LOG_X, LOG_Y, LOG_THETA, LOG_V, LOG_OMEGA]]
        before = cs.copy()
        e_x, e_y, e_theta, v_c, omega_c, tau_v, tau_omega, lyap = control_step(
            kind, cp, cs, dt_s, *ref[k], *meas)
        tau_r_cmd, tau_l_cmd = wheel_torques(tau_v, tau_omega)
        tau_r, sat_r = clip_torque(tau_r_cmd, limit)
        tau_l, sat_l = clip_torque(tau_l_cmd, limit)
        out = (e_x, e_y, e_theta, v_c, omega_c, tau_r_cmd, tau_l_cmd, tau_r, tau_l, lyap,
               (1 if sat_r else 0) | (2 if sat_l else 0))
        logged = log[k, [LOG_EX, LOG_EY, LOG_ETHETA, LOG_VC, LOG_OMEGAC, LOG_TAU_R_CMD,
                         LOG_TAU_L_CMD, LOG_V_LYAP]]
        again = np.array([e_x, e_y, e_theta, v_c, omega_c, tau_r_cmd, tau_l_cmd, lyap])
        if not np.array_equal(again, logged):
            raise RuntimeError(f"step {k}: the replayed controller differs from the "
                               f"simulator's log ({again} against {logged})")
        rows[k] = (k, *ref[k], *meas, *before, *out, *cs)
    return rows, fields


SATURATED_PAIRS = 10  # pairs kept where a wheel's torque is limited, when any is
HELD_PAIRS = 10  # pairs kept where anti-windup held the integral kinds' integrators
INTEGRAL_KINDS = (CTRL_CASCADE_SYNERGETIC_INTEGRAL, CTRL_CASCADE_SYNERGETIC_BOUNDED)


def _spread(flags: np.ndarray, head: int, n: int, count: int) -> set[int]:
    """Up to `count` pairs (k, k + 1) spread over the steps k >= head where flags is set."""
    marked = np.flatnonzero(flags[head:n - 1]) + head
    kept = set()
    if marked.size:
        for k in marked[np.linspace(0, marked.size - 1, count).round().astype(int)]:
            kept.update((int(k), int(k) + 1))
    return kept


def select(n: int, head: int, pairs: int, saturated: np.ndarray,
           held: np.ndarray | None = None) -> np.ndarray:
    """The steps kept: 0 .. head - 1, then `pairs` pairs (k, k + 1) spread over the rest, up
    to SATURATED_PAIRS pairs spread over the steps where a torque was limited (`saturated`,
    shape (n,), the flags) and, given `held` (shape (n,), bool), up to HELD_PAIRS pairs over
    the steps where anti-windup held the integrators."""
    kept = set(range(min(head, n)))
    if n - head >= 2 and pairs > 0:
        for k in np.linspace(head, n - 2, pairs).round().astype(int):
            kept.update((int(k), int(k) + 1))
    kept |= _spread(saturated != 0, head, n, SATURATED_PAIRS)
    if held is not None:
        kept |= _spread(held, head, n, HELD_PAIRS)
    return np.array(sorted(kept))


def held_integrators(rows: np.ndarray) -> np.ndarray:
    """Shape (n,), bool: the steps whose integrators (the int_v, int_omega slots) did not move."""
    return ((rows[:, COLUMNS.index("int_v_after")] == rows[:, COLUMNS.index("int_v_before")])
            & (rows[:, COLUMNS.index("int_omega_after")]
               == rows[:, COLUMNS.index("int_omega_before")]))


def _trajectory_line(reference) -> str:
    if isinstance(reference, (Square, FigureEight)):
        return (f"trajectory {reference.kind} {reference.amplitude_m!r} "
                f"{reference.frequency_rad_s!r}")
    return "trajectory other"


def _number(value: float) -> str:
    v = float(value)
    return repr(int(v)) if v.is_integer() and abs(v) < 2**53 else repr(v)


def vectors_text(setup, name: str, command: str, head: int = 40, pairs: int = 30) -> str:
    """The golden-vector file of a scenario's run (see the module's format)."""
    rows, fields = replay(setup)
    held = held_integrators(rows) if int(setup.controller.kind) in INTEGRAL_KINDS else None
    kept = select(rows.shape[0], head, pairs, rows[:, COLUMNS.index("saturated")], held)
    lines = [
        "syntrack-vectors 1",
        f"# written by: {command}",
        f"# {rows.shape[0]} control steps simulated, {kept.size} kept",
        f"scenario {name}",
        _trajectory_line(setup.reference),
        *(f"config {member} {_number(value)}" for member, value in fields.items()),
        "columns " + " ".join(COLUMNS),
        *("row " + " ".join(_number(x) for x in rows[k]) for k in kept),
    ]
    return "\n".join(lines) + "\n"
