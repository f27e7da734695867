"""The MuJoCo plant: eq. (9) against the physics engine, blow-ups flagged, scenario runs."""

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.divergence import DIVERGENCE_CAUSES
from syntrack.models import DynamicPlant, dynamic_accelerations
from syntrack.mujoco_plant import (
    CAUSE_MUJOCO_WARNING,
    MUJOCO_WARNINGS,
    MuJoCoPlant,
    _quiet_warnings,
    _Reader,
    _Warnings,
)
from syntrack.plotting import FIGURE_NAMES
from syntrack.robot import RobotParams


def warning_cause(name):
    return DIVERGENCE_CAUSES[CAUSE_MUJOCO_WARNING + MUJOCO_WARNINGS.index(name)]


def short(name, extra=()):
    return sc.load(name, ["duration_s=30", "metrics.steady_from_s=10", *extra])


def run(name, extra):
    s, label = sc.load(name, extra)
    return sc.Setup.of(s, label).simulate()


# --- eq. (9) against MuJoCo ---------------------------------------------------------------------

def measured_accelerations(mujoco, plant, initial_state, tau_r, tau_l, settle=200, steps=50):
    """(s0, s1, [v', omega'] from finite differences over `steps` physics steps of 1 ms)."""
    model, data = plant.build(0.005, initial_state)
    reader = _Reader(mujoco, model, data, float(initial_state[2]))
    for _ in range(settle):  # let the contacts settle
        mujoco.mj_step(model, data)
    s0 = reader.state()
    data.ctrl[:] = (tau_r, tau_l)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    s1 = reader.state()
    span_s = steps * model.opt.timestep
    return s0, s1, np.array([(s1[3] - s0[3]) / span_s, (s1[4] - s0[4]) / span_s])


@pytest.mark.parametrize("tau_r,tau_l", [(1.0, 1.0), (1.0, -1.0), (2.0, 0.5), (-0.5, 1.5)])
def test_mujoco_accelerations_match_the_dynamic_model(mujoco, tau_r, tau_l):
    """Small torques, frictionless casters, the inertias of eq. (9): within 5 %."""
    robot = RobotParams()
    s0, _, measured = measured_accelerations(mujoco, MuJoCoPlant(robot, caster_friction=0.0),
                                             (0, 0, 0, 0.5, 0.2), tau_r, tau_l)
    expected = DynamicPlant(robot).state_derivative((0, 0, 0, s0[3], s0[4]), tau_r, tau_l)[3:]
    scale = np.abs(expected).max()
    assert np.abs(measured - expected).max() < 0.05 * scale


@pytest.mark.parametrize("omega_rad_s", [3.0, -3.0])
def test_eq9_centripetal_term_matches_mujoco_spinning_on_the_spot(mujoco, omega_rad_s):
    """Spinning at 3 rad/s from rest with no torque: v' = m_c d omega^2 / M_v, nothing else.

    With tau_v = 0, v = 0 and no noise, the centripetal term is the whole of v' in eq. (9)
    (0.42 m/s^2 here): the centre of mass, d ahead of the axle, needs m_c d omega^2 towards
    the axle, which no wheel force provides, so the robot is pushed forward. The tolerance is
    5 % of that term: a model without it predicts v' = 0 and misses by 100 % of it. (At
    omega = 0.2 rad/s the term is 0.25 % of the signal and a 5 % test cannot see it.)
    """
    robot = RobotParams()
    plant = MuJoCoPlant(robot, caster_friction=0.0)
    s0, s1, measured = measured_accelerations(mujoco, plant, (0, 0, 0, 0.0, omega_rad_s),
                                              0.0, 0.0, settle=50)
    v, omega = (s0[3] + s1[3]) / 2, (s0[4] + s1[4]) / 2  # the window's middle
    assert abs(omega) > 2.9 and abs(v) < 0.05  # still spinning on the spot
    expected_dv, _ = dynamic_accelerations(robot.pack(), v, omega, 0.0, 0.0, 0.0, 0.0)
    centripetal = robot.chassis_mass_kg * robot.com_offset_m * omega**2 / robot.linear_inertia_kg
    assert centripetal > 0.4
    assert abs(measured[0] - expected_dv) < 0.05 * centripetal
    assert abs(measured[0] - centripetal) < 0.05 * centripetal  # eq. (9) is the term here


@pytest.mark.parametrize("v_m_s,omega_rad_s", [(0.3, 3.0), (-0.3, -3.0)])
def test_eq9_coriolis_term_matches_mujoco_driving_on_a_tight_turn(mujoco, v_m_s, omega_rad_s):
    """With tau_omega = 0, omega' = -m_c d v omega / M_omega in eq. (9): the term is all of it.

    The tolerance is 2 % of that term (MuJoCo agrees within 1 %); a model without it misses by
    100 % of it, and one with the paper's m_c d omega^2 in its place (erratum 3) by 900 %.
    """
    robot = RobotParams()
    plant = MuJoCoPlant(robot, caster_friction=0.0)
    s0, s1, measured = measured_accelerations(mujoco, plant, (0, 0, 0, v_m_s, omega_rad_s),
                                              0.0, 0.0, settle=50)
    v, omega = (s0[3] + s1[3]) / 2, (s0[4] + s1[4]) / 2
    _, expected_domega = dynamic_accelerations(robot.pack(), v, omega, 0.0, 0.0, 0.0, 0.0)
    coriolis = -robot.chassis_mass_kg * robot.com_offset_m * v * omega / robot.angular_inertia_kgm2
    assert abs(coriolis) > 1.0
    assert abs(measured[1] - expected_domega) < 0.02 * abs(coriolis)


# --- blow-ups are flagged, never reset ----------------------------------------------------------

@pytest.mark.parametrize("torque_Nm,warning", [(1e9, "mjWARN_BADQACC"),
                                                (1e12, "mjWARN_BADCTRL")])
def test_a_blown_up_mujoco_state_stays_where_it_blew_up(mujoco, torque_Nm, warning):
    """Autoreset is off: MuJoCo's warning is counted, the robot is not put back at the origin."""
    plant = MuJoCoPlant()
    model, data = plant.build(0.005, (3.0, 4.0, 0.5, 0.5, 0.2))
    assert model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    watch = _Warnings(mujoco, data)
    for _ in range(20):
        mujoco.mj_step(model, data)
    assert watch.cause() == 0
    data.ctrl[:] = (torque_Nm, -torque_Nm)
    with _quiet_warnings(mujoco):  # no MUJOCO_LOG.TXT in the working directory
        mujoco.mj_step(model, data)
    assert watch.cause() == CAUSE_MUJOCO_WARNING + MUJOCO_WARNINGS.index(warning)
    assert watch.cause() == 0  # counted once
    # Autoreset would set qpos to the model's qpos0 (the chassis at the origin, heading 0) and
    # qvel to zero (it does so on a bad qacc); instead the step went on from where it was.
    assert np.abs(data.qpos - model.qpos0).max() > 1.0
    assert np.abs(data.qvel).max() > 0.1


def test_every_mujoco_warning_is_a_divergence_cause_with_its_own_text(mujoco):
    names = {n for n in mujoco.mjtWarning.__members__ if n != "mjNWARNING"}
    assert set(MUJOCO_WARNINGS) == names and len(MUJOCO_WARNINGS) == len(names)
    codes = range(CAUSE_MUJOCO_WARNING, CAUSE_MUJOCO_WARNING + len(MUJOCO_WARNINGS) + 1)
    texts = [DIVERGENCE_CAUSES[c] for c in codes]
    assert all("MuJoCo" in t for t in texts) and len(set(texts)) == len(texts)
    assert CAUSE_MUJOCO_WARNING > max(c for c in DIVERGENCE_CAUSES if "MuJoCo" not in
                                      (DIVERGENCE_CAUSES[c] or ""))


def test_an_absurd_torque_is_flagged_as_diverged_not_reset(mujoco):
    """A 1e9 N m yaw torque: MuJoCo's bad-qacc warning ends the run at the first step.

    Before autoreset was disabled, MuJoCo put the robot back at the origin every step and
    the run went on to the end, not diverged, with finite metrics.
    """
    r = run("mujoco-eight", ["duration_s=2", "metrics.steady_from_s=1", "initial.x_m=3",
                             "initial.y_m=4", "disturbance.torque_noise.torque_mean_Nm=1e9"])
    assert r.diverged
    assert r.metrics.divergence_cause == warning_cause("mjWARN_BADQACC")
    assert r.metrics.diverged_at_s == 0.005
    assert list(r.x_m) == [3.0] and list(r.y_m) == [4.0]  # only the start, never the origin


def test_a_blow_up_mid_run_ends_the_run_there(mujoco):
    """A slip of 1e11 m at 1 s: MuJoCo's bad-qpos warning at the next step, nothing after.

    Before, MuJoCo reset the robot to the origin and the run tracked on from there.
    """
    common = ["duration_s=2", "metrics.steady_from_s=1", "disturbance.slip.first_s=1"]
    r = run("mujoco-eight", [*common, "disturbance.slip.dx_m=1e11"])
    clean = run("mujoco-eight", [*common, "disturbance.slip.enabled=false"])
    assert r.diverged and not clean.diverged
    assert r.metrics.divergence_cause == warning_cause("mjWARN_BADQPOS")
    assert r.metrics.diverged_at_s == pytest.approx(1.005, abs=1e-12)
    assert len(r.t_s) == 201 and r.x_m[200] > 1e10  # the slipped sample, then nothing
    assert np.array_equal(r.x_m[:200], clean.x_m[:200])  # the run up to the slip is untouched


def test_a_mujoco_warning_ends_the_cli_run_with_exit_code_3(tmp_path, monkeypatch, capfd, mujoco):
    """Said once, as the run's cause: MuJoCo's own handler would also print it and append it to
    MUJOCO_LOG.TXT in the working directory."""
    monkeypatch.chdir(tmp_path)
    handler = mujoco.get_mju_user_warning()
    code = main(["run", "mujoco-square", "--set", "duration_s=1", "--set",
                 "metrics.steady_from_s=0.5", "--set",
                 "disturbance.torque_noise.torque_mean_Nm=1e9", "--no-plots", "--quiet",
                 "--out", str(tmp_path / "run")])
    assert code == 3
    said = "".join(capfd.readouterr())
    assert "diverged at t = 0.005 s" in said and warning_cause("mjWARN_BADQACC") in said
    assert "QACC" not in said and not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert mujoco.get_mju_user_warning() is handler  # restored


# --- scenario runs ------------------------------------------------------------------------------

def test_mujoco_scenario_tracks_like_the_ideal_model_with_the_same_limits(mujoco):
    s, label = short("mujoco-eight")
    m = sc.Setup.of(s, label).simulate()
    s2, label2 = short("mujoco-eight", ["plant=dynamic"])
    ideal = sc.Setup.of(s2, label2).simulate()
    assert not m.diverged and not ideal.diverged
    ratio = m.metrics.steady["rmse_position_m"] / ideal.metrics.steady["rmse_position_m"]
    assert 0.8 < ratio < 1.5
    assert m.metrics.whole["max_abs_wheel_torque_Nm"] <= 10.0
    k = 800  # the slip at 4 s jumps the free joint by (0.5, 0.5)
    assert m.x_m[k] - m.x_m[k - 1] == pytest.approx(0.5 + (m.x_m[k - 1] - m.x_m[k - 2]), abs=5e-3)
    again = sc.Setup.of(s, label).simulate()
    assert np.array_equal(again.x_m, m.x_m)  # deterministic


def test_mujoco_without_limits_or_shaping_is_flagged_not_silent(mujoco):
    s, label = short("paper-eight", ["plant=mujoco"])
    r = sc.Setup.of(s, label).simulate()
    assert r.diverged and r.metrics.divergence_cause in (
        "a driven wheel lost contact with the ground for more than 0.2 s",
        "the robot tipped over (chassis more than 45 degrees from upright)")
    assert r.metrics.diverged_at_s < 5.0 and np.isfinite(r.x_m).all()
    assert len(r.t_s) == round(r.metrics.diverged_at_s / 0.005)


def test_mujoco_cli_run_and_compare(tmp_path, capsys, mujoco):
    assert main(["run", "mujoco-square", "--set", "duration_s=10", "--set",
                 "metrics.steady_from_s=5", "--out", str(tmp_path / "run")]) == 0
    assert len(list((tmp_path / "run").glob("*.png"))) == len(FIGURE_NAMES)
    assert main(["compare", "mujoco-square", "--controllers", "cascade-synergetic,cascade-pi",
                 "--set", "duration_s=10", "--set", "metrics.steady_from_s=5", "--no-plots",
                 "--out", str(tmp_path / "cmp")]) == 0
    assert "cascade-pi" in capsys.readouterr().out
