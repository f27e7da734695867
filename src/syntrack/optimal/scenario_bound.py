"""A scenario's clairvoyant optimum: its problem (problem.TrackingProblem) read off the
simulator's own packing and a controller's recorded run, the controllers it is checked
against, the solve warm-started from the best of them, and the checks.

The controllers: the scenario's own (as its [controller] table gives it) and every registered
kind that applies torques, as `compare` builds them (compare.scenario_for: the scenario's
kinematic gains, each kind's default inner gains), each run once on the scenario's seed, so
on the same torque-noise realisation and slips as the optimum (checked: their logged noise is
the same). `kinematic-ideal` is left out: it applies no torques, on another plant, so the
robot's limits do not bind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.actuators import A_MAX_WHEEL_SPEED
from syntrack.casadi_plant import FRICTION_REFUSAL
from syntrack.compare import default_controllers, scenario_for
from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.models import INTEGRATORS
from syntrack.optimal.problem import TrackingProblem, solve
from syntrack.optimal.replay import Replayed, replay
from syntrack.packed_batch import pack_batch
from syntrack.results import RunResult
from syntrack.robot import P_MAX_WHEEL_TORQUE
from syntrack.scenario import Scenario, Setup

CONSISTENCY_RTOL = 1e-6  # the replayed tracking sum against the solver's, relative
SCENARIO_CONTROLLER = "scenario"  # the label of the scenario's own controller, as given


@dataclass(frozen=True)
class ControllerRun:
    """One controller's run on the scenario: its label, kind, and its recorded result."""

    label: str
    kind: str
    result: RunResult

    @property
    def steady_rmse_m(self) -> float:
        """Its steady position RMSE, inf if it diverged."""
        if self.result.diverged:
            return math.inf
        return float(self.result.metrics.steady["rmse_position_m"])


def refusal(scenario: Scenario) -> str | None:
    """Why the optimum cannot be formulated for the scenario, or None."""
    if scenario.plant == "mujoco":
        return "the optimum is formulated on the dynamic plant (eq. 9), not MuJoCo"
    if scenario.integrator != "rk4":
        return f"integrator {scenario.integrator!r}: the optimum steps the plant by rk4 only"
    if scenario.actuator.motor:
        return "the DC motor's torque-speed line is not modelled; remove actuator.motor"
    if scenario.robot.viscous_Nm_s_rad != 0.0 or scenario.robot.coulomb_Nm != 0.0:
        return f"the robot {FRICTION_REFUSAL}"
    return None


def controller_scenarios(scenario: Scenario, label: str) -> list[tuple[str, str, Scenario]]:
    """(label, kind, the scenario with it) of every registered torque controller
    (compare.scenario_for) and of the scenario's own, if it applies torques and is none of
    them (labelled SCENARIO_CONTROLLER)."""
    entries = [(name, name, scenario_for(scenario, name, label))
               for name in default_controllers(scenario) if registry.get(name).produces_torque]
    own = Setup.of(scenario, label).controller
    if own.produces_torque and all(own != Setup.of(s, label).controller for _, _, s in entries):
        entries.insert(0, (SCENARIO_CONTROLLER, scenario.controller.kind, scenario))
    return entries


def controller_runs(scenario: Scenario, label: str) -> list[ControllerRun]:
    """Each of controller_scenarios run once, recorded, on the scenario's seed."""
    return [ControllerRun(name, kind, Setup.of(s, label).simulate())
            for name, kind, s in controller_scenarios(scenario, label)]


def tracking_problem(scenario: Scenario, label: str, example: ControllerRun,
                     regularisation: float) -> TrackingProblem:
    """The scenario's problem: the slips, the steady window, the start and the true robot
    from the simulator's own packing (packed_batch.pack_batch) of `example`'s run, the
    reference and the torque noise from its record (a torque controller's run of the scenario
    that did not diverge)."""
    setup = Setup.of(scenario_for(scenario, example.kind, label), label)
    batch = pack_batch(setup.controller, setup.plant, **setup.options(), record=False,
                       plant_rows=None, noise_rows=None)
    s = batch.settings
    n = int(s.n_steps)
    jumps = np.zeros((n + 1, 2))
    jumps[np.asarray(s.slip_steps, int)] = (s.slip_dx_m, s.slip_dy_m)
    pp, r = batch.params.pp[0], example.result
    return TrackingProblem(
        dt_s=float(s.dt_s), robot_row=pp.copy(), initial_state=batch.s_init[0].copy(),
        reference_xy_m=np.column_stack([r.x_ref_m, r.y_ref_m]),
        noise=np.column_stack([r.d1_N[:n], r.d2_Nm[:n]]), jumps_m=jumps,
        steady_step=int(s.steady_step), max_wheel_torque_Nm=float(pp[P_MAX_WHEEL_TORQUE]),
        max_wheel_speed_rad_s=float(batch.params.ap[0, A_MAX_WHEEL_SPEED]),
        regularisation=regularisation)


@dataclass(frozen=True, eq=False)
class Bound(Replayed):
    """The optimum found and its checks: problem, solution (problem.Solution), the replay
    (steady metrics and both steady sums, see replay.Replayed; states (n + 1, 5), position
    error (n + 1,) and whole-run metrics), the controllers it was checked against and the one
    it started from (warm)."""

    problem: TrackingProblem
    solution: object
    replayed_states: np.ndarray
    replayed_error_m: np.ndarray
    whole: dict
    controllers: list[ControllerRun]
    warm: ControllerRun

    @property
    def consistent(self) -> bool:
        return self.consistency <= CONSISTENCY_RTOL

    @property
    def beaten_by(self) -> list[ControllerRun]:
        """The controllers whose steady RMSE is below the optimum's (then the solve failed)."""
        return [c for c in self.controllers if c.steady_rmse_m < self.steady_rmse_m]

    def failure(self) -> str | None:
        """Why this is not a valid yardstick (one line), or None."""
        if not self.solution.success:
            return f"IPOPT did not converge ({self.solution.status})"
        if not self.consistent:
            return (f"the replay through the simulator's plant gives a steady sum of "
                    f"{self.replayed_tracking_m2:.9g} m^2, the solver {self.solver_tracking_m2:.9g}"
                    f" m^2: {self.consistency:.2g} relative, over {CONSISTENCY_RTOL:g}")
        if self.beaten_by:
            c = self.beaten_by[0]
            return (f"the solve failed: {c.label} ({c.kind}) reaches a steady RMSE of "
                    f"{c.steady_rmse_m:.6g} m, below the optimum found ({self.steady_rmse_m:.6g}"
                    " m)")
        return None


def warm_start(run: ControllerRun, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A controller's run as a warm start: its states (n + 1, 5) and applied torques (n, 2)."""
    r = run.result
    return (np.column_stack([r.x_m, r.y_m, r.theta_rad, r.v_m_s, r.omega_rad_s]),
            np.column_stack([r.tau_right_Nm[:n], r.tau_left_Nm[:n]]))


def slip_blind(casadi, b: Bound, integrator: int, tolerance: float, max_iterations: int):
    """The slip-blind optimum (slip_blind.py) of the bound's problem, from the same warm
    start, replayed: a slip_blind.SlipBlindRun."""
    from syntrack.optimal.slip_blind import replayed, solve_slip_blind

    p = b.problem
    blind = solve_slip_blind(casadi, p, *warm_start(b.warm, p.n_periods), integrator,
                             tolerance, max_iterations)
    return replayed(p, blind, integrator, b.warm.result.theta_ref_rad)


def bound(casadi, scenario: Scenario, label: str, regularisation: float, tolerance: float,
          max_iterations: int, print_level: int = 0) -> Bound:
    """Run the controllers, formulate the scenario's problem, solve it from the best
    controller's trajectory, replay the torques and check."""
    why = refusal(scenario)
    if why is not None:
        raise UserError(f"bound: {why}")
    runs = controller_runs(scenario, label)
    finite = [c for c in runs if math.isfinite(c.steady_rmse_m)]
    if not finite:
        raise UserError("bound: every controller diverged on this scenario: no warm start")
    warm = min(finite, key=lambda c: c.steady_rmse_m)
    problem = tracking_problem(scenario, label, warm, regularisation)
    n = problem.n_periods
    for c in runs:  # the same realisation for everyone, or the check means nothing
        m = min(n, len(c.result.d1_N))
        if not (np.array_equal(c.result.d1_N[:m], problem.noise[:m, 0])
                and np.array_equal(c.result.d2_Nm[:m], problem.noise[:m, 1])):
            raise RuntimeError(f"bound: {c.label}'s torque noise differs from {warm.label}'s")
    r = warm.result
    solution = solve(casadi, problem, *warm_start(warm, n), tolerance, max_iterations,
                     print_level)
    solver_tracking, _ = problem.costs(solution.states, solution.torques)
    states, e_pos, steady, whole = replay(problem, solution.torques,
                                          INTEGRATORS[scenario.integrator], r.theta_ref_rad)
    replayed = float(np.sum(e_pos[problem.steady_step:] ** 2))
    return Bound(steady=steady, solver_tracking_m2=solver_tracking,
                 replayed_tracking_m2=replayed, problem=problem, solution=solution,
                 replayed_states=states, replayed_error_m=e_pos, whole=whole, controllers=runs,
                 warm=warm)
