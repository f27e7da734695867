"""The episode driver for plants stepped from Python (episode.py), on a plant made here: the
dynamic model of eq. (9) stepped from Python. The driver must reproduce the compiled batch loop
bit for bit on it, and end a run when the plant's step names a cause."""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import pytest

from syntrack.controllers import CascadeSynergetic
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.divergence import DivergenceCause, divergence_cause
from syntrack.episode import is_stepped
from syntrack.errors import UserError
from syntrack.models import INTEGRATORS, PLANT_DYNAMIC, DynamicPlant, step_dynamic_travel
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.robot import RobotParams
from syntrack.sensors import Sensors
from syntrack.simulate import simulate, simulate_batch
from syntrack.trajectories import FigureEight, Square


class _DynamicEpisode:
    """Eq. (9) stepped from Python, as simulate_one steps it."""

    def __init__(self, plant, dt_s, initial_state):
        self.plant, self.dt_s = plant, dt_s
        self.pp = plant.robot.pack()
        self.x, self.y, self.theta, self.v, self.omega = (float(c) for c in initial_state)
        self.wheels = (0.0, 0.0)
        self.torques = (0.0, 0.0, 0.0, 0.0)
        self.jumps, self.steps = [], 0

    @property
    def state(self):
        r, l_half = self.plant.robot.wheel_radius_m, self.plant.robot.half_track_m
        inv_r = 1.0 / r
        return (self.x, self.y, self.theta, self.v, self.omega, *self.wheels,
                (self.v + l_half * self.omega) * inv_r, (self.v - l_half * self.omega) * inv_r)

    def jump(self, dx_m, dy_m):
        self.jumps.append(self.steps)
        self.x += dx_m
        self.y += dy_m

    def apply(self, tau_r, tau_l, d1, d2):
        self.torques = (tau_r, tau_l, d1, d2)

    def step(self):
        tau_r, tau_l, d1, d2 = self.torques
        theta_before = self.theta
        self.x, self.y, self.theta, self.v, self.omega, travel = step_dynamic_travel(
            self.pp, self.x, self.y, self.theta, self.v, self.omega, tau_r + tau_l,
            tau_r - tau_l, d1, d2, self.dt_s, INTEGRATORS["rk4"])
        r, l_half = self.plant.robot.wheel_radius_m, self.plant.robot.half_track_m
        turn = l_half * (self.theta - theta_before)
        self.wheels = (self.wheels[0] + (travel + turn) * (1.0 / r),
                       self.wheels[1] + (travel - turn) * (1.0 / r))
        self.steps += 1
        if self.steps == self.plant.fail_at_step:
            return int(DivergenceCause.TIPPED_OVER)
        if self.steps == self.plant.nan_at_step:
            self.x = math.nan
        return divergence_cause(self.x, self.y, self.theta, self.v, self.omega)


@dataclass(frozen=True)
class PythonDynamicPlant:
    """A plant stepped from Python: the dynamic model, with a failure to order."""

    robot: RobotParams = field(default_factory=RobotParams)
    fail_at_step: int = -1
    nan_at_step: int = -1
    kind: int = field(default=PLANT_DYNAMIC, init=False, repr=False)
    episodes: list = field(default_factory=list, compare=False)

    def pack(self):
        return self.robot.pack()

    @contextmanager
    def start_episode(self, dt_s, initial_state):
        episode = _DynamicEpisode(self, dt_s, initial_state)
        self.episodes.append(episode)
        yield episode


def test_the_seam_tells_stepped_plants_from_compiled_ones():
    assert is_stepped(PythonDynamicPlant()) and is_stepped(MuJoCoPlant())
    assert not is_stepped(DynamicPlant())


@pytest.mark.parametrize("reference, start", [(Square(), (0.0, 0.0, 0.0)),
                                              (FigureEight(), (0.0, 2.0, 0.0))])
def test_the_driver_reproduces_the_compiled_loop_bit_for_bit(reference, start):
    """Slips, noise, sensing with odometry and delay, metrics and the log: the same numbers
    whether the plant is compiled or stepped from Python."""
    sensors = Sensors(source="estimate", encoder_ticks_per_rev=2048, encoder_noise_ticks=1.0,
                      pose_noise_m=0.01, pose_period_s=0.5, delay_steps=2)
    kw = dict(initial_state=[start, start], torque_noise=TorqueNoise(),
              slips=Slips(first_s=1.0, period_s=2.3), duration_s=8.0, steady_from_s=2.0,
              seed=[3, 4], sensors=[Sensors(), sensors])
    # libm: what a plant stepped from Python runs with ("auto" would give robot 0, which has
    # no stage, poly_trig's polynomials in the compiled loop)
    compiled = simulate_batch(reference, CascadeSynergetic(), DynamicPlant(),
                              transcendentals="libm", **kw)
    plant = PythonDynamicPlant()
    stepped = simulate_batch(reference, CascadeSynergetic(), plant, **kw)
    assert stepped.metric_rows() == compiled.metric_rows()
    np.testing.assert_array_equal(stepped.log, compiled.log)
    np.testing.assert_array_equal(stepped.recovery_s, compiled.recovery_s)
    np.testing.assert_array_equal(stepped.reference_table, compiled.reference_table)
    slip_steps = [round(t / 0.005) for t in compiled.slip_times_s]
    assert [e.jumps for e in plant.episodes] == [slip_steps, slip_steps]


def test_a_batch_does_not_mix_compiled_and_stepped_plants():
    with pytest.raises(UserError, match="must not mix compiled plants and plants stepped"):
        simulate_batch(FigureEight(), CascadeSynergetic(), [DynamicPlant(), PythonDynamicPlant()],
                       duration_s=1.0)


def test_a_cause_named_by_the_plant_ends_the_run():
    r = simulate(FigureEight(), CascadeSynergetic(), PythonDynamicPlant(fail_at_step=100),
                 initial_state=(0.0, 2.0, 0.0), duration_s=2.0)
    assert r.diverged and r.metrics.diverged_at_s == 100 * 0.005
    assert r.metrics.divergence_cause == DivergenceCause.TIPPED_OVER.message
    assert r.t_s.size == 100  # samples 0 .. 99: the state after the failed step is not logged


def test_a_non_finite_state_the_plant_does_not_name_ends_the_run():
    plant = PythonDynamicPlant(nan_at_step=50)
    r = simulate(FigureEight(), CascadeSynergetic(), plant, initial_state=(0.0, 2.0, 0.0),
                 duration_s=2.0)
    assert r.metrics.divergence_cause == DivergenceCause.NON_FINITE_STATE.message
    assert r.t_s.size == 50 and r.metrics.diverged_at_s == 50 * 0.005


def test_a_diverging_run_ends_as_in_the_compiled_loop():
    plant = PythonDynamicPlant()
    r = simulate(FigureEight(), CascadeSynergetic(k_theta=1e-300), plant,
                 initial_state=(0.0, 2.0, 0.0), duration_s=10.0)
    compiled = simulate(FigureEight(), CascadeSynergetic(k_theta=1e-300), DynamicPlant(),
                        initial_state=(0.0, 2.0, 0.0), duration_s=10.0)
    assert r.diverged and r.metrics == compiled.metrics
    assert r.t_s.size == compiled.t_s.size
