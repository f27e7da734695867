"""The controller node's control step, without ROS: the scenario's controller, run as the
simulator runs it, on the state the odometry says and the reference row of its stamp.

`ControlLaw(setup)` holds the scenario's controller in one of its implementations
(`controller_impl`): "numba", closed_loop.controlled (the compiled kernel the simulator runs,
controllers.dispatch.control_step, with the controller's memory cs carried from one step to the
next), or "c-double" / "c-float", the C library's syn_step (deploy/binding.CController,
configured by deploy/config.packed_fields, filled as deploy/sil.c_period fills it). Its
reference is the simulator's: trajectories.reference_table of the scenario's trajectory, row k
for the step k of a stamp (interface.step_of), until a received path replaces it (`follow`,
path_follow.PathFollowing: its own rows from the step it starts at; `unfollow` goes back).

`seen_of` turns an odometry message's numbers into the state the controller sees, and says what
is wrong with it (non-finite, or outside run_options.INITIAL_STATE's rules, which are where a
run counts as diverged): the node commands zero effort then, and never passes it to the law.
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

import numpy as np

from syntrack.closed_loop import Command, controlled
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.ros import interface
from syntrack.ros.path_follow import PathFollowing
from syntrack.run_options import INITIAL_STATE
from syntrack.trajectories import reference_table

# the state the controller sees, in closed_loop's order (x, y, theta, v, omega), and its rules
SEEN_RULES = tuple(INITIAL_STATE.items())


class Seen(NamedTuple):
    """What the controller sees at t_k (x, y [m], theta [rad] unwrapped, v [m/s], omega
    [rad/s]) and the problem with it: None, or one line naming the value."""

    state: tuple[float, float, float, float, float]
    problem: str | None


def seen_of(x_m: float, y_m: float, qz: float, qw: float, v_m_s: float, omega_rad_s: float,
            previous_theta_rad: float | None) -> Seen:
    """The seen state of an odometry message (the pose's x, y, its quaternion's z, w and the
    twist's linear.x, angular.z): the heading 2 atan2(z, w) unwrapped against the previous
    heading (None: the first sample), as interface.yaw_of and unwrapped say."""
    theta = float("nan")
    if np.isfinite(qz) and np.isfinite(qw):
        theta = interface.unwrapped(interface.yaw_of(qz, qw), previous_theta_rad)
    state = (float(x_m), float(y_m), float(theta), float(v_m_s), float(omega_rad_s))
    for value, (name, rule) in zip(state, SEEN_RULES, strict=True):
        problem = rule.problem(value)
        if problem is not None:
            return Seen(state, f"odometry {name}: {problem}")
    return Seen(state, None)


ZERO_COMMAND = Command(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class ControlLaw:
    """The scenario's controller (a scenario.Setup's) and its reference, stepped one control
    period at a time; `reset` clears its memory (as at the start of a run)."""

    def __init__(self, setup):
        s = setup.scenario
        self.dt_s = float(s.dt_s)
        self.n_steps = int(setup.n_steps)
        self.impl = s.controller_impl
        self.kind = int(setup.controller.kind)
        self.produces_torque = bool(setup.controller.produces_torque)
        self.cp = np.asarray(setup.controller.pack(), dtype=np.float64)
        self.cs = np.zeros(N_CTRL_STATE)
        # (n_steps + 1, N_REF): the scenario's check_memory bounds its log, which is wider
        self.reference = reference_table(setup.reference, self.dt_s, self.n_steps)
        self.scenario_reference = setup.reference
        self.path: PathFollowing | None = None
        self.c = None
        if self.impl != "numba":
            from syntrack.deploy.binding import CController
            from syntrack.deploy.config import of_setup
            from syntrack.deploy.sil import IMPLS
            self.c = CController(of_setup(setup), IMPLS[self.impl])

    def reset(self) -> None:
        """Forget the controller's memory: the numba kernel's cs zeroed, or syn_init again."""
        self.cs[:] = 0.0
        if self.c is not None:
            self.c.lib.syn_init(ctypes.byref(self.c.controller), ctypes.byref(self.c.config))

    def follow(self, path: PathFollowing) -> None:
        """Follow a received path from now on, its time 0 at the next step (`start_path`);
        the controller's memory goes on."""
        self.path = path

    def unfollow(self) -> None:
        """Back to the scenario's reference (a time jump back: a simulator's reset)."""
        self.path = None

    def start_path(self, k: int) -> None:
        """Put a newly received path's time 0 at step k (no effect once it has started)."""
        if self.path is not None and self.path.start_k is None:
            self.path.start_k = k

    def step_of(self, t_s: float) -> int | None:
        """The step of a stamp t_s [s]: interface.step_of, or None outside 0 .. n_steps (a
        time the scenario's reference does not cover) or, following a path, before it
        started (a path covers every later time: at rest after its end)."""
        k = interface.step_of(t_s, self.dt_s)
        if self.path is not None:
            start = self.path.start_k
            return k if k >= (0 if start is None else start) else None
        return k if 0 <= k <= self.n_steps else None

    def _table_row(self, k: int) -> tuple[np.ndarray, int]:
        if self.path is not None:
            self.start_path(k)
            return self.path.rows, self.path.row_of(k)
        return self.reference, k

    def step(self, k: int, seen: tuple) -> tuple[bool, Command]:
        """The controller's command at step k on the seen state (x, y, theta, v, omega): (ok,
        Command), ok False when it is not finite (the memory is then reset). A path not yet
        started starts at k."""
        table, row = self._table_row(k)
        if self.c is None:
            ok, command = controlled(self.kind, self.cp, self.cs, self.dt_s, table, row, seen)
            command = Command(*command)
        else:
            self.c.inputs[:7] = table[row]
            self.c.inputs[7:] = seen
            out = self.c.output
            ok = self.c.step_inputs() == 0
            command = Command(out.e_x_m, out.e_y_m, out.e_theta_rad, out.v_c_m_s,
                              out.omega_c_rad_s, out.lyapunov, out.tau_right_cmd_Nm,
                              out.tau_left_cmd_Nm)
            ok = ok and all(np.isfinite(command))
        if not ok:
            self.reset()
            return False, ZERO_COMMAND
        return True, command

    def reference_pose(self, k: int) -> tuple[float, float, float]:
        """(x_r, y_r, theta_r) [m, m, rad] at step k."""
        table, row = self._table_row(k)
        return float(table[row, 0]), float(table[row, 1]), float(table[row, 2])
