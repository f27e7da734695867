"""Identification's round trip on the dynamic plant: logs of a known robot (the paper's,
with its torque noise, sensor noise added to what a robot measures) give back its eq. 9
combinations, R and l, within the block bootstrap's uncertainty (the issue's acceptance: at
least 18 of 20 seeds within 3 reported standard deviations, for every quantity)."""

import numpy as np
import pytest

from syntrack.identify.dynamics import estimate_of_robot
from syntrack.identify.pipeline import Options, identify
from syntrack.identify.synthetic import SensorNoise, log_of, simulated
from syntrack.robot import RobotParams

SEEDS = list(range(20))
NOISE = dict(v_m_s=0.002, omega_rad_s=0.002, wheel_rad_s=0.02)
PRIOR = RobotParams(mass_kg=31.0, chassis_inertia_kgm2=0.9, com_offset_m=0.07,
                    wheel_radius_m=0.1, half_track_m=0.17)


def truth_of(robot: RobotParams, scenario) -> dict:
    truth = estimate_of_robot(robot).combinations()
    noise = scenario.disturbance.torque_noise
    truth.update(wheel_radius_m=robot.wheel_radius_m, half_track_m=robot.half_track_m,
                 mass_kg=robot.mass_kg, com_offset_m=robot.com_offset_m,
                 chassis_inertia_kgm2=robot.chassis_inertia_kgm2,
                 d1_mean_N=noise.force_mean_N, d2_mean_Nm=noise.torque_mean_Nm)
    return truth


@pytest.fixture(scope="module")
def identified():
    scenario, robot, runs = simulated("paper-eight", ["duration_s=60"], SEEDS)
    results = [identify([log_of(signals, robot, f"seed {seed}", SensorNoise(**NOISE, seed=seed))],
                        PRIOR, "test prior", options=Options(draws=100))
               for seed, signals in zip(SEEDS, runs, strict=True)]
    return truth_of(robot, scenario), results


def coverage(truth: dict, results: list) -> dict[str, int]:
    """{quantity: how many results hold the truth within 3 of their standard deviations}."""
    return {name: sum(abs(r.estimates[name] - value) <= 3.0 * r.stds[name] for r in results)
            for name, value in truth.items()}


def test_every_quantity_is_within_three_bootstrap_deviations_for_18_of_20_seeds(identified):
    truth, results = identified
    covered = coverage(truth, results)
    assert min(covered.values()) >= 18, covered


def test_the_estimates_are_close_and_the_uncertainties_honest_not_inflated(identified):
    truth, results = identified
    for name in ("wheel_radius_m", "half_track_m", "R_M_v_kgm", "R_over_l_M_omega_kgm",
                 "R_over_l_mcd_kg"):
        errors = np.array([r.estimates[name] / truth[name] - 1.0 for r in results])
        rel_std = np.array([r.stds[name] / truth[name] for r in results])
        assert np.max(np.abs(errors)) < 0.01, (name, errors)
        # the spread of the estimates over seeds is what the bootstrap says, within 2x
        assert 0.5 < np.std(errors) / np.median(rel_std) < 2.0, name


def test_the_identified_model_predicts_better_than_the_prior(identified):
    _, results = identified
    for r in results[:5]:
        two = r.predictions["2s"]
        assert two["identified"]["v_rms_m_s"] < two["prior"]["v_rms_m_s"]
        assert two["identified"]["omega_rms_rad_s"] < 0.5 * two["prior"]["omega_rms_rad_s"]
        assert r.samples["rejected_as_skids"] == 0  # the dynamic plant rolls exactly
