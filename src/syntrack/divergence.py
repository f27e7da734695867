"""Why a run stops early: the divergence causes, their messages, and the limits past which a
run of a compiled plant counts as diverged.

Ground floor: the compiled loops (simulate.py, lanes.py, deploy/sil.py), the episode driver and
the MuJoCo plant all return these codes, and results.py reports them.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numba import njit

# A run of a compiled plant counts as diverged beyond these (DivergenceCause.SPEED, TURN_RATE,
# POSITION; their messages below say the same numbers).
MAX_SPEED_M_S = 1e3
MAX_TURN_RATE_RAD_S = 1e4
MAX_POSITION_M = 1e7


class DivergenceCause(IntEnum):
    """Why a run stopped early: the `cause` codes of a BatchResult (0: it did not).

    The compiled kernels use the plain integers (numba reads them as global constants);
    `message` is what metrics.json and the CLI say.
    """

    NONE = 0
    NON_FINITE_STATE = 1
    SPEED = 2
    TURN_RATE = 3
    POSITION = 4
    NON_FINITE_CONTROL = 5
    TIPPED_OVER = 6  # the MuJoCo plant
    LOST_CONTACT = 7  # the MuJoCo plant
    # MuJoCo's warnings, in mujoco_plant.MUJOCO_WARNINGS's order
    MUJOCO_BAD_QPOS = 8
    MUJOCO_BAD_QVEL = 9
    MUJOCO_BAD_CTRL = 10
    MUJOCO_INERTIA = 11
    MUJOCO_CONTACT_FULL = 12
    MUJOCO_CONSTRAINT_FULL = 13
    MUJOCO_BAD_QACC = 14
    MUJOCO_UNKNOWN_WARNING = 15

    @property
    def message(self) -> str | None:
        return _CAUSE_MESSAGES[self]


_CAUSE_MESSAGES = {
    DivergenceCause.NONE: None,
    DivergenceCause.NON_FINITE_STATE: "the state became non-finite",
    DivergenceCause.SPEED: "|v| exceeded 1e3 m/s",
    DivergenceCause.TURN_RATE: "|omega| exceeded 1e4 rad/s",
    DivergenceCause.POSITION: "the position left the 1e7 m box",
    DivergenceCause.NON_FINITE_CONTROL: "the controller's output became non-finite",
    DivergenceCause.TIPPED_OVER:
        "the robot tipped over (chassis more than 45 degrees from upright)",
    DivergenceCause.LOST_CONTACT:
        "a driven wheel lost contact with the ground for more than 0.2 s",
    DivergenceCause.MUJOCO_BAD_QPOS:
        "MuJoCo warned of a bad qpos (a position became non-finite or above 1e10)",
    DivergenceCause.MUJOCO_BAD_QVEL:
        "MuJoCo warned of a bad qvel (a velocity became non-finite or above 1e10)",
    DivergenceCause.MUJOCO_BAD_CTRL:
        "MuJoCo warned of a bad ctrl (a wheel torque became non-finite or above 1e10 N m)",
    DivergenceCause.MUJOCO_INERTIA:
        "MuJoCo warned that the mass matrix became singular (bad inertia)",
    DivergenceCause.MUJOCO_CONTACT_FULL: "MuJoCo warned that its contact buffer is full",
    DivergenceCause.MUJOCO_CONSTRAINT_FULL: "MuJoCo warned that its constraint buffer is full",
    DivergenceCause.MUJOCO_BAD_QACC:
        "MuJoCo warned of a bad qacc (an acceleration became non-finite or above 1e10)",
    DivergenceCause.MUJOCO_UNKNOWN_WARNING:
        "MuJoCo raised a warning of a kind syntrack does not know",
}
DIVERGENCE_CAUSES = {int(c): c.message for c in DivergenceCause}
"""code -> message, for every DivergenceCause (kept for callers that index by integer)."""


# DivergenceCause codes as plain integers: numba reads them as compile-time constants.
CAUSE_NONE = int(DivergenceCause.NONE)
CAUSE_NON_FINITE_STATE = int(DivergenceCause.NON_FINITE_STATE)
CAUSE_SPEED = int(DivergenceCause.SPEED)
CAUSE_TURN_RATE = int(DivergenceCause.TURN_RATE)
CAUSE_POSITION = int(DivergenceCause.POSITION)
CAUSE_NON_FINITE_CONTROL = int(DivergenceCause.NON_FINITE_CONTROL)
RUNNING = -1  # the cause of a robot still running at the end of a window (not a divergence)


@njit(cache=True, error_model="numpy")
def divergence_cause(x, y, theta, v, omega):
    """The cause code of a compiled plant's state (x, y [m], theta [rad], v [m/s], omega
    [rad/s]): CAUSE_NONE, or why it counts as diverged."""
    if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(theta)
            and np.isfinite(v) and np.isfinite(omega)):
        return CAUSE_NON_FINITE_STATE
    if abs(v) > MAX_SPEED_M_S:
        return CAUSE_SPEED
    if abs(omega) > MAX_TURN_RATE_RAD_S:
        return CAUSE_TURN_RATE
    if abs(x) > MAX_POSITION_M or abs(y) > MAX_POSITION_M:
        return CAUSE_POSITION
    return CAUSE_NONE
