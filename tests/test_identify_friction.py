"""Identified wheel friction reaches the scenario: `identify --friction both` on a robot with
friction writes per-wheel viscous_Nm_s_rad and coulomb_Nm into identified.toml's [robot] and
[controller.model] and report.json's fields, near the truth; the two channels' estimates are
combined by their inverse variances, and a fit below 0 is written as 0."""

import json
import tomllib

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.identify.fields import combined_friction, friction_fields
from syntrack.identify.pipeline import Options, identify
from syntrack.identify.prediction import WheelFriction, prediction_errors
from syntrack.identify.readers import read_run_folder
from syntrack.identify.synthetic import simulated, write_run_folder
from syntrack.robot import FRICTION_FIELDS

TRUTH = {"viscous_Nm_s_rad": 0.1, "coulomb_Nm": 1.0}


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """identify --friction both on a 40 s run of paper-square (the square's corners reverse
    the wheels, so that Coulomb friction is told from the environment's mean force) by a
    robot with TRUTH's friction, its controller compensating it."""
    root = tmp_path_factory.mktemp("friction")
    scenario, robot, signals = simulated(
        "paper-square", ["duration_s=40", *(f"robot.{k}={v}" for k, v in TRUTH.items())], [7])
    folder = write_run_folder(root / "run", scenario, signals[0], robot)
    out = root / "id"
    assert main(["identify", str(folder), "--friction", "both", "--draws", "40", "--no-plots",
                 "--quiet", "--out", str(out)]) == 0
    return (tomllib.loads((out / "identified.toml").read_text()),
            json.loads((out / "report.json").read_text()), (out / "identified.toml").read_text(),
            folder)


def test_the_fragment_carries_the_identified_friction_in_both_tables(identified):
    fragment, report, text, _ = identified
    for table in (fragment["robot"], fragment["controller"]["model"]):
        assert set(FRICTION_FIELDS) <= set(table)
    assert fragment["robot"] == fragment["controller"]["model"]
    for name, truth in TRUTH.items():
        field = report["fields"][f"controller.model.{name}"]
        assert field["identified"] and field["value"] == fragment["robot"][name]
        assert abs(field["value"] - truth) < 4 * field["std"], (name, field)
        assert abs(field["value"] / truth - 1) < 0.02, (name, field)
    assert "viscous_Nm_s_rad = " in text and "inverse bootstrap variances" in text
    # the fragment is a valid scenario: the plant has the friction, the controller compensates
    overrides = [f"robot.{k}={v!r}" for k, v in fragment["robot"].items()] + [
        f"controller.model.{k}={v!r}" for k, v in fragment["controller"]["model"].items()]
    s, label = sc.load("paper-square", overrides)
    setup = sc.Setup.of(s, label)
    assert setup.plant.robot.coulomb_Nm == setup.controller.model.coulomb_Nm > 0.9


def test_the_channels_are_weighted_by_their_inverse_variances_and_clipped_at_zero():
    estimates = {"viscous_v_Nm_s_rad": 0.2, "viscous_omega_Nm_s_rad": 0.5}
    stds = {"viscous_v_Nm_s_rad": 0.1, "viscous_omega_Nm_s_rad": 0.3}
    rng = np.random.default_rng(0)
    draws = {"viscous_v_Nm_s_rad": 0.2 + 0.1 * rng.standard_normal(4000),
             "viscous_omega_Nm_s_rad": 0.5 + 0.3 * rng.standard_normal(4000)}
    values, spreads = combined_friction(estimates, stds, draws)
    assert set(values) == {"viscous_Nm_s_rad"}  # Coulomb not fitted: not written
    assert values["viscous_Nm_s_rad"] == pytest.approx(0.9 * 0.2 + 0.1 * 0.5)
    assert spreads["viscous_Nm_s_rad"] == pytest.approx(0.1 * 0.3 / np.hypot(0.1, 0.3), rel=0.05)
    assert friction_fields({"viscous_Nm_s_rad": -0.01, "coulomb_Nm": 0.3}) == {
        "viscous_Nm_s_rad": 0.0, "coulomb_Nm": 0.3}


def test_the_held_out_predictions_simulate_the_identified_friction(identified):
    """report.json's predictions are those of identified.toml's robot, its friction included:
    the same numbers again, and far better than that robot's without its friction (c = 1 N m
    per wheel is most of the torque the square's straights need)."""
    fragment, report, _, folder = identified
    read = read_run_folder(folder)
    result = identify([read.log], read.prior, "the run's model",
                      options=Options(friction="both", draws=40))
    friction = result.frictions["identified"]
    # the command ran in a process held to portable numpy (OpenBLAS's Prescott kernels,
    # cli/identify.py), this test on the machine's own: they agree to rounding, not the bit
    close = {"rel": 1e-9, "abs": 1e-12}
    assert friction.viscous_Nm_s_rad == pytest.approx(fragment["robot"]["viscous_Nm_s_rad"],
                                                      **close)
    assert friction.coulomb_Nm == pytest.approx(fragment["robot"]["coulomb_Nm"], **close)
    assert (friction.wheel_radius_m, friction.half_track_m) == (result.robot.wheel_radius_m,
                                                                result.robot.half_track_m)
    for horizon, models in report["prediction"].items():
        for model, errors in models.items():
            assert result.predictions[horizon][model] == pytest.approx(errors, **close)
    coef = result.coefficients["identified"]
    with_friction = prediction_errors(coef, result.held_series, result.held_oks, 2.0, friction)
    without = prediction_errors(coef, result.held_series, result.held_oks, 2.0)
    assert with_friction == result.predictions["2s"]["identified"]
    for name in ("v_rms_m_s", "omega_rms_rad_s"):
        assert with_friction[name] < 0.2 * without[name], (name, with_friction, without)
    assert WheelFriction.of_robot(result.robot.replace(viscous_Nm_s_rad=0.0,
                                                       coulomb_Nm=0.0)) is None
