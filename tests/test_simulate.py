"""The compiled simulator: determinism, batch == alone, metrics, the paper's scenarios, slips,
divergence, options and input errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from syntrack.controllers import CascadePI, CascadeSynergetic, KinematicController
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.divergence import DIVERGENCE_CAUSES, DivergenceCause
from syntrack.errors import UserError
from syntrack.metrics import N_ACC, accumulate_series, window_metrics
from syntrack.models import DynamicPlant, KinematicPlant
from syntrack.results import LOG_SIGNALS, SIGNALS
from syntrack.robot import RobotParams
from syntrack.sensors import Sensors
from syntrack.simulate import simulate, simulate_batch
from syntrack.trajectories import ExpressionReference, FigureEight, Square

DT_S = 0.005
N_STEPS = 20000
SLIP_TIMES_S = 4.0 + 8.0 * np.arange(12)  # 4, 12, ..., 92 s
THRESHOLD_M = 0.05


def paper(kind: str, **options):
    ref, start = {"square": (Square(), (0.0, 0.0, 0.0)),
                  "figure-eight": (FigureEight(amplitude_m=10.0), (0.0, 2.0, 0.0))}[kind]
    kw = dict(initial_state=start, torque_noise=TorqueNoise(), slips=Slips(), duration_s=100.0,
              dt_s=DT_S, steady_from_s=20.0, seed=1)
    kw.update(options)
    return simulate(ref, CascadeSynergetic(), DynamicPlant(), **kw)


@pytest.fixture(scope="module", params=["square", "figure-eight"])
def paper_run(request):
    return request.param, paper(request.param)


def assert_runs_equal(a, b):
    assert a.signals.keys() == b.signals.keys()
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert a.metrics.to_dict() == b.metrics.to_dict()


# --- determinism ---------------------------------------------------------------------------


def test_same_seed_is_identical_and_different_seed_differs():
    a = paper("figure-eight", seed=7)
    b = paper("figure-eight", seed=7)
    assert_runs_equal(a, b)
    c = paper("figure-eight", seed=8)
    assert not np.array_equal(a.d1_N, c.d1_N)
    assert not np.array_equal(a.x_m, c.x_m)
    assert a.metrics.whole["rmse_position_m"] != c.metrics.whole["rmse_position_m"]
    np.testing.assert_array_equal(a.x_ref_m, c.x_ref_m)  # the reference does not depend on it


# --- batch == alone ------------------------------------------------------------------------

BATCH_SEEDS = [1, 2, 3, 2**40]
BATCH_STARTS = [(0.0, 2.0, 0.0, 0.0, 0.0), (0.5, 1.5, 0.3, 0.0, 0.0),
                (-1.0, 2.5, 0.1, 0.2, 0.0), (0.0, 2.0, 0.0, 0.0, 0.1)]
BATCH_PLANTS = [DynamicPlant(RobotParams(mass_kg=m)) for m in (27.0, 30.0, 24.0, 27.0)]
BATCH_NOISE = [TorqueNoise(), TorqueNoise(half_width=1.0), TorqueNoise(), TorqueNoise()]


def _batch(record=True, **kw):
    return simulate_batch(FigureEight(), CascadeSynergetic(), BATCH_PLANTS,
                          initial_state=BATCH_STARTS, torque_noise=BATCH_NOISE, slips=Slips(),
                          seed=BATCH_SEEDS, duration_s=40.0, dt_s=DT_S, steady_from_s=10.0,
                          record=record, **kw)


def test_batch_equals_runs_alone():
    b = _batch()
    assert len(b) == 4 and b.log.shape == (4, 8001, len(LOG_SIGNALS))
    for i in range(4):
        alone = simulate(FigureEight(), CascadeSynergetic(), BATCH_PLANTS[i],
                         initial_state=BATCH_STARTS[i], torque_noise=BATCH_NOISE[i],
                         slips=Slips(), seed=BATCH_SEEDS[i], duration_s=40.0, dt_s=DT_S,
                         steady_from_s=10.0)
        assert_runs_equal(b.run(i), alone)
    # and the runs really differ from one another
    assert len({float(b.acc[i, 0, 1]) for i in range(4)}) == 4


def test_batch_with_controller_list_equals_alone():
    ctrls = [CascadeSynergetic(k_x=k) for k in (1.0, 2.8, 5.0)]
    b = simulate_batch(FigureEight(), ctrls, DynamicPlant(), initial_state=(0.0, 2.0, 0.0),
                       duration_s=20.0, dt_s=DT_S)
    for i, c in enumerate(ctrls):
        assert_runs_equal(b.run(i), simulate(FigureEight(), c, DynamicPlant(),
                                             initial_state=(0.0, 2.0, 0.0), duration_s=20.0))


def test_record_false_gives_the_same_metrics():
    rec, norec = _batch(record=True), _batch(record=False)
    assert norec.log is None
    np.testing.assert_array_equal(rec.acc, norec.acc)
    np.testing.assert_array_equal(rec.recovery_s, norec.recovery_s)
    np.testing.assert_array_equal(rec.n_valid, norec.n_valid)
    for i in range(len(rec)):
        assert rec.run_metrics(i).to_dict() == norec.run_metrics(i).to_dict()
    with pytest.raises(ValueError, match="record=False"):
        norec.run(0)
    frame = norec.metrics_frame()
    assert len(frame) == 4
    assert frame["steady.rmse_position_m"].tolist() == [
        rec.run_metrics(i).steady["rmse_position_m"] for i in range(4)]


# --- metrics -------------------------------------------------------------------------------


def test_loop_metrics_equal_accumulate_series(paper_run):
    _, r = paper_run
    acc = np.zeros((2, N_ACC))
    accumulate_series(r.t_s, DT_S, r.position_error_m, r.e_theta_rad, r.tau_right_Nm,
                      r.tau_left_Nm, r.tau_right_cmd_Nm, r.tau_left_cmd_Nm,
                      np.maximum(r.saturation_right, r.saturation_left), 4000, N_STEPS - 1, acc)
    for w, window in enumerate(("whole", "steady")):
        got = getattr(r.metrics, window)
        assert window_metrics(acc[w]) == got


def test_metric_values_from_the_series(paper_run):
    """The metric definitions of syntrack.metrics, recomputed with numpy."""
    _, r = paper_run
    e, held = r.position_error_m, slice(0, N_STEPS)  # sample k < n_steps stands for dt
    for window, sl in (("whole", slice(None)), ("steady", slice(4000, None))):
        m = getattr(r.metrics, window)
        ew, tw = e[sl], r.t_s[sl]
        hw = np.arange(r.t_s.size)[sl] < N_STEPS
        assert m["rmse_position_m"] == pytest.approx(math.sqrt(np.mean(ew**2)), rel=1e-12)
        assert m["max_position_error_m"] == ew.max()
        assert m["rmse_heading_rad"] == pytest.approx(
            math.sqrt(np.mean(r.e_theta_rad[sl] ** 2)), rel=1e-12)
        assert m["iae_position_m_s"] == pytest.approx(np.sum(ew[hw]) * DT_S, rel=1e-11)
        assert m["ise_position_m2_s"] == pytest.approx(np.sum(ew[hw] ** 2) * DT_S, rel=1e-11)
        assert m["itae_position_m_s2"] == pytest.approx(np.sum(tw[hw] * ew[hw]) * DT_S, rel=1e-11)
        tr, tl = r.tau_right_Nm[sl][hw], r.tau_left_Nm[sl][hw]
        assert m["control_effort_N2m2s"] == pytest.approx(np.sum(tr**2 + tl**2) * DT_S, rel=1e-11)
        assert m["max_abs_wheel_torque_Nm"] == max(np.abs(tr).max(), np.abs(tl).max())
    assert r.t_s[4000] == pytest.approx(20.0)
    assert held.stop == r.t_s.size - 1


# --- the paper's scenarios -----------------------------------------------------------------


def test_paper_scenarios_run_without_divergence(paper_run):
    name, r = paper_run
    assert not r.diverged and r.metrics.divergence_cause is None
    assert r.t_s.size == N_STEPS + 1
    frame = r.to_pandas()
    assert np.isfinite(frame.to_numpy()).all()
    # measured (seeds 0..19): steady RMSE 0.148 m (square), 0.139 m (figure-eight), dominated
    # by the slips; the start error is 10 m (square) / 2 m (figure-eight)
    assert r.metrics.steady["rmse_position_m"] < 0.25
    assert r.metrics.whole["max_position_error_m"] == pytest.approx(
        10.0 if name == "square" else 2.0, rel=1e-12)
    assert r.metrics.recovery_times_s is not None


def test_recovery_after_every_slip(paper_run):
    _, r = paper_run
    rec = r.metrics.recovery_times_s
    assert len(rec) == 12 and all(x is not None and math.isfinite(x) for x in rec)
    # measured worst over seeds 0..19: 2.58 s (square), 1.93 s (figure-eight)
    assert max(rec) < 4.0
    assert r.metrics.max_recovery_time_s == max(rec)
    e = r.position_error_m
    for t_slip, t_rec in zip(SLIP_TIMES_S, rec, strict=True):
        k = int(round(t_slip / DT_S))
        j = k + int(round(t_rec / DT_S))
        assert e[k] > THRESHOLD_M  # the slip throws the robot off (|jump| = 0.71 m)
        assert np.all(e[k:j] >= THRESHOLD_M) and e[j] < THRESHOLD_M  # first sample back under
        assert np.min(e[j:k + int(8.0 / DT_S)]) < THRESHOLD_M


def test_slip_steps_and_jumps(paper_run):
    _, r = paper_run
    np.testing.assert_allclose(r.slip_times_s, SLIP_TIMES_S, rtol=0, atol=1e-9)
    k = np.rint(SLIP_TIMES_S / DT_S).astype(int)
    np.testing.assert_array_equal(k, 800 + 1600 * np.arange(12))
    # each sample against the linear extrapolation of the two before it
    jx = r.x_m[2:] - (2 * r.x_m[1:-1] - r.x_m[:-2])
    jy = r.y_m[2:] - (2 * r.y_m[1:-1] - r.y_m[:-2])
    at = k - 2
    # measured |jump - 0.5| <= 3.0e-5 m over the two paper scenarios
    np.testing.assert_allclose(jx[at], 0.5, atol=1e-3)
    np.testing.assert_allclose(jy[at], 0.5, atol=1e-3)
    smooth = np.ones(jx.size, dtype=bool)
    for d in (0, 1, 2):  # the slip sample and the two extrapolations across it
        smooth[at + d] = False
    assert np.abs(jx[smooth]).max() < 0.01 and np.abs(jy[smooth]).max() < 0.01


def test_slip_jump_is_seen_by_the_logged_error(paper_run):
    _, r = paper_run
    k = np.rint(SLIP_TIMES_S / DT_S).astype(int)
    d_ref = np.hypot(r.x_ref_m[k] - r.x_m[k], r.y_ref_m[k] - r.y_m[k])
    # libm's hypot in numpy; the run's is poly_trig's where the lanes ran it: within 1 ulp
    assert r.transcendentals == "poly"
    assert (np.abs(r.position_error_m[k] - d_ref) <= np.spacing(d_ref)).all()


def test_clean_figure_eight_tracks_below_a_millimetre():
    r = simulate(FigureEight(amplitude_m=10.0), CascadeSynergetic(), DynamicPlant(),
                 initial_state=(0.0, 2.0, 0.0), duration_s=100.0, steady_from_s=20.0)
    # measured: steady RMSE 2.1e-5 m, max 3.9e-5 m
    assert not r.diverged
    assert r.metrics.steady["rmse_position_m"] < 1e-3
    assert r.metrics.steady["max_position_error_m"] < 1e-3
    np.testing.assert_array_equal(r.d1_N, 0.0)
    assert r.metrics.recovery_times_s == []


def test_euler_integrator_works():
    kw = dict(initial_state=(0.0, 2.0, 0.0), duration_s=100.0, steady_from_s=20.0)
    rk4 = simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(), **kw)
    euler = simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(), integrator="euler", **kw)
    # measured: steady RMSE 4.0e-4 m (euler) vs 2.1e-5 m (rk4); max |x_euler - x_rk4| 7.0e-3 m
    assert not euler.diverged
    assert euler.metrics.steady["rmse_position_m"] < 2e-3
    assert not np.array_equal(euler.x_m, rk4.x_m)
    assert np.abs(euler.x_m - rk4.x_m).max() < 0.05
    assert euler.metrics.steady["rmse_position_m"] > rk4.metrics.steady["rmse_position_m"]


def test_kinematic_controller_on_kinematic_plant():
    r = simulate(FigureEight(), KinematicController(), KinematicPlant(),
                 initial_state=(0.0, 2.0, 0.0), duration_s=60.0, steady_from_s=20.0)
    assert not r.diverged
    assert r.metrics.steady["rmse_position_m"] < 1e-3
    np.testing.assert_array_equal(r.tau_right_Nm, 0.0)
    np.testing.assert_array_equal(r.v_m_s[1:], r.v_cmd_m_s[:-1])  # v follows v_c ideally


# --- divergence ----------------------------------------------------------------------------


@pytest.mark.parametrize("controller, integrator, cause", [
    (CascadeSynergetic(T_v_s=1e-3), "euler", 2),
    (CascadeSynergetic(T_v_s=1e-6, T_omega_s=1e-6), "euler", 2),
    (CascadeSynergetic(T_omega_s=1e-6), "euler", 3),
    (CascadeSynergetic(k_theta=1e-300), "rk4", 1),
    (CascadeSynergetic(model=RobotParams(mass_kg=2700.0)), "rk4", None),
])
def test_divergence_is_flagged_and_trimmed(controller, integrator, cause):
    r = simulate(FigureEight(), controller, DynamicPlant(), initial_state=(0.0, 2.0, 0.0),
                 duration_s=10.0, integrator=integrator)
    m = r.metrics
    assert m.diverged and r.diverged
    if cause is not None:
        assert m.divergence_cause == DIVERGENCE_CAUSES[cause]
    assert m.divergence_cause in DIVERGENCE_CAUSES.values() and m.divergence_cause is not None
    n = r.t_s.size
    assert 1 <= n < N_STEPS + 1
    # the flagged time is that of the first non-finite / absurd state, one step after the last
    # logged sample
    assert m.diverged_at_s == pytest.approx(n * DT_S, abs=1e-12)
    frame = r.to_pandas()
    assert len(frame) == n and list(frame.columns) == list(SIGNALS)
    assert np.isfinite(frame.to_numpy()).all()
    assert m.to_dict()["diverged_at_s"] == m.diverged_at_s


def test_divergence_in_a_batch_leaves_the_others_alone():
    ctrls = [CascadeSynergetic(), CascadeSynergetic(T_v_s=1e-3)]
    b = simulate_batch(FigureEight(), ctrls, DynamicPlant(), initial_state=(0.0, 2.0, 0.0),
                       duration_s=10.0, integrator="euler")
    np.testing.assert_array_equal(b.diverged, [False, True])
    assert b.n_valid[0] == 2001 and b.n_valid[1] < 2001
    alone = simulate(FigureEight(), ctrls[0], DynamicPlant(), initial_state=(0.0, 2.0, 0.0),
                     duration_s=10.0, integrator="euler")
    assert_runs_equal(b.run(0), alone)
    frame = b.metrics_frame()
    assert frame["diverged"].tolist() == [False, True]
    assert frame["diverged_at_s"][1] == pytest.approx(b.n_valid[1] * DT_S)


# --- input errors --------------------------------------------------------------------------


def _sim(**kw):
    args = dict(reference=FigureEight(), controller=CascadeSynergetic(), plant=DynamicPlant(),
                duration_s=1.0)
    args.update(kw)
    return simulate_batch(args.pop("reference"), args.pop("controller"), args.pop("plant"), **args)


@pytest.mark.parametrize("kw, message", [
    (dict(duration_s=1.0012), r"duration_s: 1\.0012 s is not a whole number of steps"),
    (dict(duration_s=100.001), r"not a whole number of steps of dt_s = 0\.005"),
    (dict(dt_s=2.0), r"dt_s: 2\.0 s is longer than duration_s = 1\.0 s"),
    (dict(dt_s=-0.005), r"dt_s: should be greater than 0, got -0\.005"),
    (dict(dt_s=0.0), r"dt_s: should be greater than 0, got 0\.0"),
    (dict(duration_s=math.nan), r"duration_s: should be a finite number, got nan"),
    (dict(duration_s="10"), r"duration_s: should be a valid number, got '10'"),
    (dict(seed=-1), r"seed: should be greater than or equal to 0, got -1"),
    (dict(seed=1.5), r"seed: should be a valid integer, got 1\.5"),
    (dict(seed=True), r"seed: should be a valid integer, got True"),
    (dict(seed=[1, 2], controller=[CascadeSynergetic()] * 3),
     r"seed: batch of 2, but another input has 3"),
    (dict(seed=[1, 2, 3], initial_state=[(0.0, 0.0, 0.0)] * 2),
     r"initial_state: batch of 2, but another input has 3"),
    (dict(seed=[]), r"seed: empty batch"),
    (dict(initial_state=(0.0, 1.0)), r"initial_state: expected \(x, y, theta\[, v, omega\]\)"),
    (dict(initial_state=(0.0, math.inf, 0.0)), r"initial\.y_m: should be a finite number"),
    (dict(initial_state=(2e7, 0.0, 0.0)), r"initial\.x_m: should be less than or equal to "
     r"1e\+07 \(where a run counts as diverged\), got 20000000\.0"),
    (dict(controller=KinematicController()),
     r'controller\.kind: the kinematic controller makes no torques; use plant = "kinematic"'),
    (dict(controller=[CascadeSynergetic(), KinematicController()]),
     r"controller: a batch must use one controller kind"),
    (dict(plant=[DynamicPlant(), KinematicPlant()]), r"plant: a batch must use one plant kind"),
    (dict(integrator="rk45"), r"integrator: 'rk45' is not one of euler, rk4"),
    (dict(steady_from_s=-1.0), r"metrics\.steady_from_s: should be greater than or equal to 0"),
    (dict(reference=ExpressionReference(x="sqrt(t - 0.5)", y="t")), r"not finite at t = 0 s"),
])
def test_bad_inputs_raise_user_error(kw, message):
    with pytest.raises(UserError, match=message) as info:
        _sim(**kw)
    assert "\n" not in str(info.value)


def test_whole_number_of_steps_with_rounding_is_accepted():
    r = simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(), duration_s=0.3, dt_s=0.1)
    assert r.t_s.size == 4  # 0.3 / 0.1 = 2.9999999999999996


# --- results -------------------------------------------------------------------------------


def test_to_pandas_has_every_signal(paper_run):
    name, r = paper_run
    frame = r.to_pandas()
    assert list(frame.columns) == list(SIGNALS)
    assert frame.shape == (N_STEPS + 1, len(SIGNALS))
    np.testing.assert_allclose(frame["t_s"].to_numpy(), np.arange(N_STEPS + 1) * DT_S,
                               rtol=0, atol=1e-12)
    assert frame["t_s"].iloc[-1] == pytest.approx(100.0)
    np.testing.assert_array_equal(frame["x_m"].to_numpy(), r.x_m)
    np.testing.assert_array_equal(r["y_m"], r.y_m)
    ref = (Square() if name == "square" else FigureEight()).evaluate(np.arange(N_STEPS + 1) * DT_S)
    np.testing.assert_array_equal(frame["theta_ref_rad"].to_numpy(), ref.theta_rad)
    np.testing.assert_array_equal(frame["domega_ref_rad_s2"].to_numpy(), ref.domega_rad_s2)
    # torques: applied = commanded without a limit, and tau_v, tau_w split into wheels
    np.testing.assert_array_equal(r.tau_right_Nm, r.tau_right_cmd_Nm)


def test_initial_state_is_the_first_sample():
    r = simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(),
                 initial_state=(0.3, 1.7, 0.2, 0.1, -0.05), duration_s=1.0)
    assert (r.x_m[0], r.y_m[0], r.theta_rad[0], r.v_m_s[0], r.omega_rad_s[0]) == (
        0.3, 1.7, 0.2, 0.1, -0.05)
    assert r.t_s.size == 201


def test_torque_limit_saturates_applied_torque():
    plant = DynamicPlant(RobotParams(max_wheel_torque_Nm=20.0))
    r = simulate(FigureEight(), CascadeSynergetic(), plant, initial_state=(0.0, 2.0, 0.0),
                 duration_s=5.0)
    assert np.abs(r.tau_right_Nm).max() == 20.0
    assert np.abs(r.tau_right_cmd_Nm).max() > 20.0
    np.testing.assert_array_equal(r.tau_right_Nm, np.clip(r.tau_right_cmd_Nm, -20.0, 20.0))
    assert r.metrics.whole["max_abs_wheel_torque_Nm"] == 20.0


# --- refused: what would be ignored, or could only diverge ----------------------------------


@pytest.mark.parametrize("kw, message", [
    (dict(steady_from_s=1.0), r"metrics\.steady_from_s: 1\.0 s is not before the end of the run "
     r"\(duration_s = 1\.0 s\)"),
    (dict(steady_from_s=5.0), r"metrics\.steady_from_s: 5\.0 s is not before the end"),
    (dict(recovery_threshold_m=math.nan), r"metrics\.recovery_threshold_m: should be a finite"),
    (dict(recovery_threshold_m=0.0), r"metrics\.recovery_threshold_m: should be greater than 0"),
    (dict(initial_state=(0.0, 0.0, 2e6)), r"initial\.theta_rad: should be less than or equal "
     r"to 1e\+06"),
    (dict(initial_state=[(0.0, 0.0, 0.0), (0.0, 0.0, -1e7)], seed=[0, 1]),
     r"initial\.theta_rad: should be greater than or equal to -1e\+06 .*got -10000000\.0"),
    (dict(initial_state=(0.0, 0.0, 0.0, 2e3, 0.0)), r"initial\.v_m_s: should be less than"),
    (dict(initial_state=(0.0, 0.0, 0.0, 0.0, -2e4)), r"initial\.omega_rad_s: should be greater"),
    (dict(plant=KinematicPlant()), r'controller\.kind: a torque controller has no effect on '
     r'plant = "kinematic"'),
    (dict(plant=KinematicPlant(), controller=KinematicController(), torque_noise=TorqueNoise()),
     r'disturbance\.torque_noise\.enabled: torque noise has no effect on plant = "kinematic"'),
])
def test_no_op_or_hopeless_options_are_refused(kw, message):
    with pytest.raises(UserError, match=message) as info:
        _sim(**kw)
    assert "\n" not in str(info.value)


def test_divergence_causes_are_one_int_enum():
    """The codes the kernels return are DivergenceCause's; every code has one message, and the
    integer table callers index (DIVERGENCE_CAUSES) is derived from it."""
    from syntrack import divergence

    assert DIVERGENCE_CAUSES == {int(c): c.message for c in DivergenceCause}
    assert list(DivergenceCause) == [DivergenceCause(i) for i in range(len(DivergenceCause))]
    assert DivergenceCause.NONE.message is None
    assert all(c.message for c in DivergenceCause if c != DivergenceCause.NONE)
    assert len({c.message for c in DivergenceCause}) == len(DivergenceCause)
    for name in ("NONE", "NON_FINITE_STATE", "SPEED", "TURN_RATE", "POSITION",
                 "NON_FINITE_CONTROL"):
        assert getattr(divergence, f"CAUSE_{name}") == DivergenceCause[name]
    assert divergence.RUNNING not in DIVERGENCE_CAUSES


def test_a_compiled_plant_kind_without_a_branch_is_refused():
    """A plant neither stepped from Python nor of a kind models.step_compiled_plant steps is
    refused before anything runs, instead of silently running another plant."""

    @dataclasses.dataclass(frozen=True)
    class Unwired:
        robot: RobotParams = dataclasses.field(default_factory=RobotParams)
        kind: int = 99

        def pack(self):
            return self.robot.pack()

    with pytest.raises(UserError, match="plant: kind 99 is neither a compiled plant"):
        simulate(FigureEight(), CascadeSynergetic(), Unwired(), initial_state=(0.0, 2.0, 0.0),
                 duration_s=1.0)


def test_a_heading_within_the_bound_runs_like_its_wrapped_heading():
    """1e6 rad is accepted: the run is that of the wrapped heading up to rounding."""
    theta = 1e6
    wrapped = math.remainder(theta, 2 * math.pi)
    runs = [simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(),
                     initial_state=(0.0, 2.0, th), duration_s=10.0) for th in (theta, wrapped)]
    assert not runs[0].diverged
    np.testing.assert_allclose(runs[0].x_m, runs[1].x_m, atol=1e-6)
    np.testing.assert_allclose(runs[0].y_m, runs[1].y_m, atol=1e-6)


# --- windows: a long run's reference is evaluated window by window ---------------------------


@pytest.mark.parametrize("controller", [CascadeSynergetic(derivative="finite-difference"),
                                        CascadePI()], ids=["synergetic-fd", "pi"])
def test_results_do_not_depend_on_the_window_length(controller, monkeypatch):
    """Everything a robot carries from one step to the next (state, wheel angles, controller,
    estimator and delay memory, streams, pending slip) crosses a window boundary intact."""
    from syntrack import trajectories

    sensors = Sensors(source="estimate", encoder_ticks_per_rev=2048, encoder_noise_ticks=1.0,
                      pose_noise_m=0.01, pose_period_s=0.5, delay_steps=3)
    kw = dict(initial_state=[(0.0, 2.0, 0.0), (0.0, 2.0, 0.0)], torque_noise=TorqueNoise(),
              slips=Slips(first_s=1.0, period_s=2.3), duration_s=12.0, steady_from_s=2.0,
              seed=[5, 6], sensors=sensors)
    controllers = [controller, dataclasses.replace(controller, k_theta=1e-300)]  # 2nd diverges
    whole = simulate_batch(Square(), controllers, DynamicPlant(), **kw)
    assert whole.diverged.tolist() == [False, True]
    for steps in (997, 1000, 2401):  # 2 401 samples: one window; 1 000 and 997: several
        monkeypatch.setattr(trajectories, "WINDOW_STEPS", steps)
        for record in (True, False):
            part = simulate_batch(Square(), controllers, DynamicPlant(), record=record, **kw)
            assert part.metric_rows() == whole.metric_rows()
            np.testing.assert_array_equal(part.recovery_s, whole.recovery_s)
            if record:
                np.testing.assert_array_equal(part.log, whole.log)
                np.testing.assert_array_equal(part.reference_table, whole.reference_table)
