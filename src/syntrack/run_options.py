"""The rules on simulate_batch's options (DURATION_S .. INITIAL_STATE), which the scenario schema
applies too, so that a file and a Python caller get the same message for the same bad value;
and the checks made of them: step_count, check_metrics, refuse_no_ops, check_initial_state.
"""

from __future__ import annotations

import numpy as np

from syntrack.constraints import NON_NEGATIVE, POSITIVE, Number, OneOf
from syntrack.disturbances import TorqueNoise
from syntrack.divergence import MAX_POSITION_M, MAX_SPEED_M_S, MAX_TURN_RATE_RAD_S
from syntrack.errors import UserError
from syntrack.models import INTEGRATORS, PLANT_KINEMATIC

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
