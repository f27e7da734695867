"""The optimum that does not see the slips coming: the run cut at its slips into segments,
each solved as if no further slip would come (problem.TrackingProblem from the state the
simulator's plant reached, the jump applied at its start), its torques kept up to the next
slip.

Each segment's problem looks LOOKAHEAD_S past its end (on the reference, with the noise, but
without the next jump), so that it plans as a controller that expects no slip would, rather
than letting go of the robot at its last sample. Nothing before the steady window counts, so
the first segment starts at the last slip at or before the window's first sample (or at 0);
until then the robot follows the warm start's torques (the best controller's run). It still
knows the torque noise in advance; the slips it learns only when they happen. So it sits
between the clairvoyant optimum and the causal controllers: neither a lower bound for them nor
an optimum of any causal policy, but the share of the gap that foresight of the slips makes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from syntrack.optimal.problem import TrackingProblem, solve
from syntrack.optimal.replay import Replayed, replay, replay_states

LOOKAHEAD_S = 2.0  # [s] past a segment's end, planned as if no slip came


@dataclass(frozen=True, eq=False)
class SlipBlind:
    """torques (n, 2) of the whole run; states (n + 1, 5), each segment's solution from its
    start to the next slip (the jump applied there); the
    segments (first sample, last sample kept, IPOPT status, success, iterations); solve_s,
    their solve times summed."""

    torques: np.ndarray
    states: np.ndarray
    segments: list[tuple[int, int, str, bool, int]]
    solve_s: float

    @property
    def success(self) -> bool:
        return all(s[3] for s in self.segments)


@dataclass(frozen=True, eq=False)
class SlipBlindRun(Replayed):
    """A SlipBlind replayed through the simulator's plant (replay.replay) on the whole
    problem (replay.Replayed: the solver's states are the segments' solutions)."""

    blind: SlipBlind


def replayed(p: TrackingProblem, blind: SlipBlind, integrator: int,
             reference_theta_rad: np.ndarray) -> SlipBlindRun:
    """The SlipBlindRun of `blind` on p."""
    _, e_pos, steady, _ = replay(p, blind.torques, integrator, reference_theta_rad)
    chained, _ = p.costs(blind.states, blind.torques)
    return SlipBlindRun(steady=steady, solver_tracking_m2=chained,
                        replayed_tracking_m2=float(np.sum(e_pos[p.steady_step:] ** 2)),
                        blind=blind)


def segment_problem(p: TrackingProblem, first: int, last: int, start_state) -> TrackingProblem:
    """Samples first .. last of p as their own problem from start_state (before the jump at
    `first`, which it applies), with no jump after it, counted from the steady window's start
    (first <= p.steady_step <= last, or first >= p.steady_step)."""
    jumps = np.zeros((last - first + 1, 2))
    jumps[0] = p.jumps_m[first]
    steady = p.steady_step - first
    return TrackingProblem(
        dt_s=p.dt_s, robot_row=p.robot_row, initial_state=np.asarray(start_state, float),
        reference_xy_m=p.reference_xy_m[first:last + 1], noise=p.noise[first:last],
        jumps_m=jumps, steady_step=max(0, steady),
        max_wheel_torque_Nm=p.max_wheel_torque_Nm,
        max_wheel_speed_rad_s=p.max_wheel_speed_rad_s, regularisation=p.regularisation)


def solve_slip_blind(casadi, p: TrackingProblem, warm_states: np.ndarray,
                     warm_torques: np.ndarray, integrator: int, tolerance: float,
                     max_iterations: int, lookahead_s: float = LOOKAHEAD_S) -> SlipBlind:
    """Solve p segment by segment (see the module docstring), each from the state the
    simulator's plant (replay.replay_states, `integrator` a models.INTEGRATORS code) reaches
    with the torques kept so far; warm starts: the slices of warm_states (n + 1, 5) and
    warm_torques (n, 2), e.g. a controller's run."""
    n = p.n_periods
    slips = [int(k) for k in np.flatnonzero(np.any(p.jumps_m != 0.0, axis=1)) if 0 < k < n]
    start = max([0, *(k for k in slips if k <= p.steady_step)])
    bounds = [start, *(k for k in slips if k > start), n]
    lookahead = round(lookahead_s / p.dt_s)
    torques, states = np.zeros((n, 2)), np.zeros((n + 1, 5))
    torques[:start] = warm_torques[:start]
    replay_states(p.robot_row, np.asarray(p.initial_state, float),
                  np.ascontiguousarray(torques[:start]), np.ascontiguousarray(p.noise[:start]),
                  np.ascontiguousarray(p.jumps_m[:start + 1]), p.dt_s, np.int64(integrator),
                  states[:start + 1])  # every slip up to `start` applied
    state = states[start].copy()
    state[:2] -= p.jumps_m[start]  # before the jump at `start`: the segment applies it
    segments, solve_s = [], 0.0
    for first, kept in zip(bounds[:-1], bounds[1:], strict=True):
        last = min(n, kept + lookahead)
        part = segment_problem(p, first, last, state)
        solution = solve(casadi, part, warm_states[first:last + 1], warm_torques[first:last],
                         tolerance, max_iterations)
        torques[first:kept] = solution.torques[:kept - first]
        states[first:kept + 1] = solution.states[:kept - first + 1]
        # the next segment starts where the simulator's plant takes the robot, not the solver
        state = _stepped(p, first, kept, state, torques, integrator)[-1]
        segments.append((first, kept, solution.status, solution.success, solution.iterations))
        solve_s += solution.solve_s
    return SlipBlind(torques, states, segments, solve_s)


def _stepped(p: TrackingProblem, first: int, last: int, start_state, torques: np.ndarray,
             integrator: int) -> np.ndarray:
    """The states (last - first + 1, 5) that torques[first:last] give through the
    simulator's plant from start_state at `first` (before its jump, which is applied), with
    no jump after it."""
    part = segment_problem(p, first, last, start_state)
    out = np.empty((last - first + 1, 5))
    replay_states(part.robot_row, part.initial_state, np.ascontiguousarray(torques[first:last]),
                  np.ascontiguousarray(part.noise), part.jumps_m, part.dt_s,
                  np.int64(integrator), out)
    return out
