"""The parts of identification one at a time, on a short log of the dynamic plant with known
parameters: skids are rejected and counted, friction that is not there is found near zero,
a gap breaks the log, the excitation check, the fields reproduce the combinations exactly,
and the block bootstrap resamples blocks."""


import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.identify import bootstrap
from syntrack.identify.dynamics import estimate_of_robot
from syntrack.identify.excitation_check import check_excitation
from syntrack.identify.fields import robot_fields
from syntrack.identify.pipeline import Options, identify
from syntrack.identify.synthetic import SensorNoise, log_of, simulated
from syntrack.robot import RobotParams
from syntrack.robot_log import RobotLog

NOISE = SensorNoise(v_m_s=0.002, omega_rad_s=0.002, wheel_rad_s=0.02, seed=5)


@pytest.fixture(scope="module")
def run():
    _, robot, runs = simulated("paper-eight", ["duration_s=40"], [7])
    return robot, runs[0]


def _with(log: RobotLog, **changes) -> RobotLog:
    names = ("t_s", "tau_right_Nm", "tau_left_Nm", "v_m_s", "omega_rad_s",
             "omega_wheel_right_rad_s", "omega_wheel_left_rad_s")
    return RobotLog(log.source, **{n: changes.get(n, getattr(log, n)) for n in names})


def test_skids_are_rejected_counted_and_do_not_move_the_estimates(run):
    robot, signals = run
    clean = log_of(signals, robot, "clean", NOISE)
    right = np.array(clean.omega_wheel_right_rad_s)
    skids = np.zeros(right.shape[0], bool)
    for start in range(1000, 7000, 1000):  # six 0.1 s spells of a wheel spinning
        skids[start:start + 20] = True
    right[skids] += 15.0
    skidding = _with(clean, omega_wheel_right_rad_s=right)
    options = Options(draws=30)
    a = identify([clean], robot, "truth", options=options)
    b = identify([skidding], robot, "truth", options=options)
    assert a.samples["rejected_as_skids"] == 0
    fitted_part = skids[: round(right.shape[0] * 0.8) + 1]
    # the smoothed wheel speeds spread a spell by up to the filter's window (11 samples)
    assert fitted_part.sum() <= b.samples["rejected_as_skids"] <= fitted_part.sum() + 6 * 11
    assert b.samples["fraction_rejected"] > 0
    for name in ("wheel_radius_m", "half_track_m", "R_M_v_kgm", "R_over_l_M_omega_kgm"):
        assert abs(b.estimates[name] - a.estimates[name]) < 2 * a.stds[name], name


def test_friction_that_is_not_there_is_found_near_zero(run):
    robot, signals = run
    result = identify([log_of(signals, robot, "log", NOISE)], robot, "truth",
                      options=Options(friction="both", draws=40))
    for name in ("viscous_v_Nm_s_rad", "viscous_omega_Nm_s_rad", "coulomb_v_Nm",
                 "coulomb_omega_Nm"):
        assert abs(result.estimates[name]) < 4 * result.stds[name], name
    truth = estimate_of_robot(robot).combinations()
    assert abs(result.estimates["R_M_v_kgm"] / truth["R_M_v_kgm"] - 1) < 0.01


def test_a_gap_in_the_stamps_breaks_the_log_instead_of_joining_it(run):
    robot, signals = run
    log = log_of(signals, robot, "log", NOISE)
    keep = np.ones(log.n_samples, bool)
    keep[3000:3400] = False  # two seconds lost
    gapped = RobotLog("gapped", **{n: getattr(log, n)[keep] for n in (
        "t_s", "tau_right_Nm", "tau_left_Nm", "v_m_s", "omega_rad_s",
        "omega_wheel_right_rad_s", "omega_wheel_left_rad_s")})
    whole = identify([log], robot, "truth", [log], Options(draws=30))
    broken = identify([gapped], robot, "truth", [log], Options(draws=30))
    # 400 samples fewer, and the gap's interval with the filter's window (11) around it
    assert broken.samples["fitted_intervals"] == whole.samples["fitted_intervals"] - 400 - 11
    truth = estimate_of_robot(robot).combinations()
    for name, value in truth.items():
        assert abs(broken.estimates[name] - value) < 4 * broken.stds[name], name


def test_the_fields_give_back_the_combinations_exactly():
    prior = RobotParams()
    true = RobotParams(mass_kg=34.0, chassis_inertia_kgm2=1.1, com_offset_m=0.1,
                       wheel_radius_m=0.1025, half_track_m=0.175)
    combos = estimate_of_robot(true).combinations()
    fields = robot_fields(prior, 0.1025, 0.175, combos)
    back = estimate_of_robot(prior.replace(**fields)).combinations()
    for name in ("R_M_v_kgm", "R_over_l_M_omega_kgm", "R_over_l_mcd_kg"):
        assert back[name] == pytest.approx(combos[name], rel=1e-12)
    assert fields["mass_kg"] == pytest.approx(34.0, rel=1e-12)


def test_collinear_regressors_are_refused_with_the_fix():
    good = {"omega_p95_rad_s": 1.0, "v_omega_p95_m_s2": 1.0, "tau_v_range_Nm": 1.0,
            "tau_omega_range_Nm": 1.0}
    check_excitation(good, {"v": 10.0, "omega": 10.0}, "log")
    with pytest.raises(UserError, match="cannot separate the omega channel's terms.*--excitation"):
        check_excitation(good, {"v": 10.0, "omega": 1e7}, "log")
    with pytest.raises(UserError, match="range of tau_R - tau_L is 0.1 N m"):
        check_excitation({**good, "tau_omega_range_Nm": 0.1}, {"v": 1, "omega": 1}, "log")


def test_the_bootstrap_draws_blocks_with_replacement_reproducibly():
    weights = bootstrap.draw_weights(10, 50)
    assert weights.shape == (50, 10) and np.all(weights.sum(axis=1) == 10)
    assert np.array_equal(weights, bootstrap.draw_weights(10, 50))
    assert np.any(weights == 0) and np.any(weights >= 2)
    blocks = bootstrap.cut_blocks({"x": [np.ones((25, 2))]}, [0.1], 1.0)
    assert [s[1:] for s in blocks.spans] == [(0, 10), (10, 20), (20, 25)]
    assert blocks.stats["x"][:, 0].tolist() == [10.0, 10.0, 5.0]
