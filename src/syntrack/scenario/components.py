"""Building components from a valid scenario, every one by field name: `Setup.of(scenario)`
constructs (and so checks) the reference, the controller, the plant, the actuator, the sensors
and the disturbances, and runs the checks across them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from syntrack.actuators import Actuator
from syntrack.batch_routes import transcendentals_used
from syntrack.controllers import registry
from syntrack.controllers.shaping import Shaping
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.errors import UserError
from syntrack.memory_budget import check_memory
from syntrack.models import DynamicPlant, KinematicPlant
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.results import BatchResult, RunResult
from syntrack.robot import RobotParams
from syntrack.run_options import check_metrics, refuse_no_ops, step_count
from syntrack.scenario.parts import METRICS_OPTIONS, REFERENCES, RUN_OPTIONS, actuator_of, by_name
from syntrack.scenario.schema import Scenario
from syntrack.sensors import Sensors
from syntrack.simulate import simulate_batch
from syntrack.trajectories import Reference


def _reference(spec) -> Reference:
    """The reference of a [trajectory] table, built by field name from the table's fields (which
    are generated from the class: see schema._reference_spec)."""
    return REFERENCES[spec.kind](
        **{name: getattr(spec, name) for name in type(spec).model_fields if name != "kind"})


def _controller(spec, robot: RobotParams, shaping: Shaping):
    """The controller object of a [controller] table, built by field name from its registered
    kind; a torque controller's model is [robot] plus the table's overrides."""
    kind = registry.get(spec.kind)
    values = {name: getattr(spec, name) for name in kind.options}
    if kind.produces_torque:
        values["model"] = robot.replace(
            **{k: v for k, v in spec.model.model_dump().items() if v is not None})
    return kind.build(**values, shaping=shaping)


def _plant(s: Scenario, robot: RobotParams):
    if s.plant == "dynamic":
        return DynamicPlant(robot)
    if s.plant == "kinematic":
        return KinematicPlant(robot)
    return MuJoCoPlant(robot, **by_name(MuJoCoPlant, s.mujoco))


@dataclass(frozen=True)
class Setup:
    """The simulator's components for a scenario; build with `Setup.of(scenario, label)`."""

    scenario: Scenario
    label: str
    reference: Reference
    controller: Any  # one of the syntrack.controllers classes
    plant: DynamicPlant | KinematicPlant
    torque_noise: TorqueNoise
    slips: Slips
    initial_state: tuple[float, float, float, float, float]
    n_steps: int
    actuator: Actuator
    sensors: Sensors

    @classmethod
    def of(cls, scenario: Scenario, label: str = "scenario") -> Setup:
        """Construct (and so check) every component; errors are prefixed with `label`."""
        s = scenario
        try:
            robot = RobotParams(**s.robot.model_dump())
            shaping = Shaping(**s.shaping.model_dump()) if s.shaping.enabled else Shaping()
            shaping.check_step(s.dt_s)
            controller = _controller(s.controller, robot, shaping)
            plant = _plant(s, robot)
            actuator = actuator_of(s.actuator).actuator
            sensors = Sensors(**s.sensor.model_dump())
            sensors.pack(s.dt_s, robot.wheel_radius_m, robot.half_track_m)  # checks the period
            reference = _reference(s.trajectory)
            n_steps = step_count(s.duration_s, s.dt_s)
            check_metrics(s.duration_s, s.metrics.steady_from_s, s.metrics.recovery_threshold_m)
            torque_noise = TorqueNoise(**s.disturbance.torque_noise.model_dump())
            slips = Slips(**s.disturbance.slip.model_dump())
            refuse_no_ops(controller, plant, torque_noise)
            reference.evaluate([0.0])  # formulas undefined at the start fail here, cheaply
        except UserError as exc:
            raise UserError(f"{label}: {exc}") from None
        i = s.initial
        return cls(
            scenario=s,
            label=label,
            reference=reference,
            controller=controller,
            plant=plant,
            torque_noise=torque_noise,
            slips=slips,
            actuator=actuator,
            sensors=sensors,
            initial_state=(i.x_m, i.y_m, i.theta_rad, i.v_m_s, i.omega_rad_s),
            n_steps=n_steps,
        )

    def check_memory(self, n_runs: int = 1) -> None:
        try:
            check_memory(n_runs, self.n_steps + 1)
        except UserError as exc:
            raise UserError(f"{self.label}: {exc}") from None

    def options(self) -> dict:
        s = self.scenario
        return dict(
            initial_state=self.initial_state,
            torque_noise=self.torque_noise,
            slips=self.slips,
            **{name: getattr(s, name) for name in RUN_OPTIONS},
            **{name: getattr(s.metrics, name) for name in METRICS_OPTIONS},
            actuator=self.actuator,
            sensors=self.sensors,
        )

    def simulate_batch(self, record: bool = True, **changes) -> BatchResult:
        """simulate_batch on this scenario; `changes` replace options or components
        (seed=[...], controller=[...], plant=[...], torque_noise=[...], initial_state=...)."""
        opts = {**self.options(), **changes}
        controller = opts.pop("controller", self.controller)
        plant = opts.pop("plant", self.plant)
        try:
            return simulate_batch(self.reference, controller, plant, record=record, **opts)
        except UserError as exc:
            raise UserError(f"{self.label}: {exc}") from None

    def transcendentals_used(self) -> str:
        """"libm" or "poly": what the scenario's runs compute with
        (batch_routes.transcendentals_used), decided before anything runs; "poly" where the
        lanes would not run is refused."""
        s = self.scenario
        try:
            return transcendentals_used(s.transcendentals, self.controller, self.plant,
                                        integrator=s.integrator, controller_impl=s.controller_impl,
                                        actuator=self.actuator, sensors=self.sensors, dt_s=s.dt_s)
        except UserError as exc:
            raise UserError(f"{self.label}: {exc}") from None

    def simulate(self) -> RunResult:
        """The scenario's run, recorded."""
        return self.simulate_batch(record=True).run(0)

