"""Baseline controllers: closed-form tracking, their defining identities, and `compare`."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from syntrack import compare
from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.controllers import (
    CascadeComputedTorque,
    CascadePI,
    CascadeSMC,
    CascadeSynergetic,
    KinematicController,
    control_step,
    registry,
)
from syntrack.controllers.baselines import (
    backstepping_accelerations,
    pi_torques,
    sliding_accelerations,
)
from syntrack.controllers.kinematic import error_rates, kinematic_law_rates
from syntrack.controllers.layout import N_CTRL_STATE, S_INT_OMEGA, S_INT_V
from syntrack.errors import UserError
from syntrack.models import DynamicPlant, KinematicPlant, dynamic_accelerations
from syntrack.montecarlo import run_seed
from syntrack.robot import RobotParams
from syntrack.simulate import simulate
from syntrack.trajectories import Circle

RNG = np.random.default_rng(20261213)
ALL = [CascadePI(), CascadeComputedTorque(), CascadeSMC(), CascadeSynergetic(),
       CascadeSynergetic(derivative="finite-difference")]


def random_robot():
    return RobotParams(mass_kg=RNG.uniform(10, 40), wheel_mass_kg=RNG.uniform(0.2, 2),
                       chassis_inertia_kgm2=RNG.uniform(0.2, 2),
                       wheel_inertia_kgm2=RNG.uniform(1e-3, 1e-2),
                       wheel_diameter_inertia_kgm2=RNG.uniform(1e-4, 5e-3),
                       com_offset_m=RNG.uniform(0.01, 0.2), wheel_radius_m=RNG.uniform(0.05, 0.2),
                       half_track_m=RNG.uniform(0.1, 0.4))


@pytest.mark.parametrize("controller", [*ALL, KinematicController()],
                         ids=lambda c: f"{type(c).__name__}-{getattr(c, 'derivative', '')}")
def test_every_controller_tracks_a_clean_circle_from_on_reference(controller):
    ref = Circle(radius_m=4.0, frequency_rad_s=0.3)
    r0 = ref.evaluate([0.0])
    start = (r0.x_m[0], r0.y_m[0], r0.theta_rad[0], r0.v_m_s[0], r0.omega_rad_s[0])
    plant = DynamicPlant() if controller.produces_torque else KinematicPlant()
    res = simulate(ref, controller, plant, initial_state=start, duration_s=30.0)
    assert not res.diverged
    if isinstance(controller, CascadePI):
        # PI knows no Coriolis term: the integrators take up m_c d w^2 (measured: 4 mm
        # transient, 5e-8 m after 30 s)
        assert res.position_error_m.max() < 1e-2
        assert res.position_error_m[-200:].max() < 1e-6
    else:  # the model-based loops cancel the Coriolis terms exactly
        assert res.position_error_m.max() < 1e-9


def random_case():
    model = random_robot()
    v, w = RNG.uniform(-2, 2), RNG.uniform(-2, 2)
    e = RNG.uniform(-1, 1), RNG.uniform(-1, 1), RNG.uniform(-3, 3)
    vr, wr, dvr, dwr = RNG.uniform(0.1, 2), RNG.uniform(-1, 1), RNG.uniform(-1, 1), RNG.uniform(
        -1, 1)
    return model, v, w, e, vr, wr, dvr, dwr


def test_computed_torque_holds_the_backstepping_identity_on_the_model():
    """W = V + (psi_v^2 + psi_w^2)/2 has W' = -k_x e_x^2 - k_y sin^2 e_th - K_v psi_v^2 -
    K_w psi_w^2 when the controller's torques drive its own model (d = 0)."""
    for _ in range(300):
        model, v, w, (ex, ey, eth), vr, wr, dvr, dwr = random_case()
        kx, ky, kth = RNG.uniform(0.5, 4), RNG.uniform(0.05, 1), RNG.uniform(0.05, 1)
        Kv, Kw = RNG.uniform(1, 20), RNG.uniform(1, 20)
        ctrl = CascadeComputedTorque(k_x=kx, k_y=ky, k_theta=kth, K_v_rad_s=Kv, K_omega_rad_s=Kw,
                                     model=model)
        cp = ctrl.pack()
        # the state that produces these errors for a reference at the origin heading 0
        xr, yr, thr = 0.0, 0.0, 0.0
        th = thr - eth
        x = xr - (math.cos(th) * ex - math.sin(th) * ey)
        y = yr - (math.sin(th) * ex + math.cos(th) * ey)
        out = control_step(ctrl.kind, cp, np.zeros(N_CTRL_STATE), 0.005, xr, yr, thr, vr, wr,
                           dvr, dwr, x, y, th, v, w)
        e_x, e_y, e_th, vc, wc, tau_v, tau_w, _ = out
        dv, dw = dynamic_accelerations(model.pack(), v, w, tau_v, tau_w, 0.0, 0.0)
        dvc, dwc = kinematic_law_rates(e_x, e_y, e_th, vr, wr, dvr, dwr, v, w, kx, ky, kth)
        de = error_rates(e_x, e_y, e_th, vr, wr, v, w)
        psi_v, psi_w = v - vc, w - wc
        dW = (e_x * de[0] + e_y * de[1] + kth * math.sin(e_th) * de[2]
              + psi_v * (dv - dvc) + psi_w * (dw - dwc))
        expected = (-kx * e_x**2 - ky * math.sin(e_th) ** 2 - Kv * psi_v**2 - Kw * psi_w**2)
        scale = 1 + abs(expected) + abs(psi_v * dv) + abs(psi_w * dw)
        assert dW == pytest.approx(expected, abs=1e-10 * scale)
        # and the defining accelerations themselves
        a = backstepping_accelerations(v, w, vc, wc, dvc, dwc, e_x, e_th, Kv, Kw, kth)
        assert dv == pytest.approx(a[0], abs=1e-9 * (1 + abs(a[0])))
        assert dw == pytest.approx(a[1], abs=1e-9 * (1 + abs(a[1])))


def test_sliding_mode_follows_its_reaching_law():
    for _ in range(300):
        model, v, w, _, _, _, _, _ = random_case()
        vc, wc, dvc, dwc = RNG.uniform(-2, 2, 4)
        lam, ev, ew = RNG.uniform(1, 20), RNG.uniform(0.1, 1), RNG.uniform(1, 10)
        pv, pw = RNG.uniform(0.01, 0.5), RNG.uniform(0.1, 1)
        a = sliding_accelerations(v, w, vc, wc, dvc, dwc, lam, ev, ew, pv, pw)
        s_v, s_w = v - vc, w - wc
        sat = lambda x: max(-1.0, min(1.0, x))  # noqa: E731
        assert a[0] - dvc == pytest.approx(-lam * s_v - ev * sat(s_v / pv), abs=1e-12)
        assert a[1] - dwc == pytest.approx(-lam * s_w - ew * sat(s_w / pw), abs=1e-12)


def test_pi_integrates_and_back_calculation_stops_windup():
    model = RobotParams(max_wheel_torque_Nm=5.0)
    ctrl = CascadePI(model=model)
    kp_v, kp_w, ki_v, ki_w = ctrl.gains()
    assert kp_v == pytest.approx(model.wheel_radius_m * model.linear_inertia_kg * 10)
    assert ki_v == pytest.approx(kp_v * 10 * 0.25)
    cs = np.zeros(N_CTRL_STATE)
    # unsaturated: a plain PI step
    tau_v, tau_w = pi_torques(model.pack(), cs, 0.01, 0.0, 0.0, 0.01, -0.02, kp_v, kp_w, ki_v,
                              ki_w, 0.0, 0.0)
    assert (tau_v, tau_w) == pytest.approx((kp_v * 0.01, kp_w * -0.02))
    assert cs[S_INT_V] == pytest.approx(0.01 * ki_v * 0.01)
    assert cs[S_INT_OMEGA] == pytest.approx(0.01 * ki_w * -0.02)
    # a large persistent error against the 5 N m limit: the integrator settles, it does not
    # wind up (without back-calculation it would grow by ki_v * e * dt every step)
    cs = np.zeros(N_CTRL_STATE)
    for _ in range(5000):
        tau_v, _ = pi_torques(model.pack(), cs, 0.01, 0.0, 0.0, 3.0, 0.0, kp_v, kp_w, ki_v,
                              ki_w, 0.0, 0.0)
    no_aw = 5000 * 0.01 * ki_v * 3.0
    assert abs(cs[S_INT_V]) < 0.05 * no_aw
    # equilibrium: ki e + (sat - tau) ki / kp = 0 with tau = kp e + I and sat = 2 x 5 N m
    # gives I = sat: the integrator holds the saturated torque, no more
    assert cs[S_INT_V] == pytest.approx(10.0, rel=1e-6)
    assert tau_v == pytest.approx(10.0 + kp_v * 3.0, rel=1e-6)


def test_plain_pi_without_feedforward_oscillates_with_the_paper_gains():
    """The documented reason for the feedforward: k_y / k_theta = 1 leaves the lateral loop
    lightly damped, and the PI's lag makes it grow (measured 0.12 m after 30 s)."""
    ref = Circle(radius_m=4.0, frequency_rad_s=0.3)
    r0 = ref.evaluate([0.0])
    start = (r0.x_m[0], r0.y_m[0], r0.theta_rad[0], r0.v_m_s[0], r0.omega_rad_s[0])
    res = simulate(ref, CascadePI(feedforward=False), DynamicPlant(), initial_state=start,
                   duration_s=30.0)
    late = res.position_error_m[res.t_s > 20]
    early = res.position_error_m[(res.t_s > 5) & (res.t_s < 10)]
    assert late.max() > 0.05 and late.max() > 5 * early.max()


def short(extra=()):
    return sc.load("paper-eight", ["duration_s=24", "metrics.steady_from_s=10", *extra])


def test_compare_rows_equal_separate_runs():
    s, label = short()
    comp = compare.run_comparison(s, label, ["cascade-smc", "kinematic-ideal"], n_runs=3)
    table = {row["controller"]: row for row in comp.table()}
    for name in ("cascade-smc", "kinematic-ideal"):
        values = []
        for i in range(3):
            extra = [f"controller.kind={name}", f"seed={run_seed(s.seed, i)}"]
            if name == "kinematic-ideal":  # torques, and so torque noise, never act there
                extra += ["plant=kinematic", "disturbance.torque_noise.enabled=false"]
            s_i, lab = short(extra)
            values.append(sc.Setup.of(s_i, lab).simulate().metrics.steady["rmse_position_m"])
        assert table[name]["steady.rmse_position_m.mean"] == pytest.approx(np.mean(values),
                                                                          rel=1e-14)
        assert table[name]["steady.rmse_position_m.std"] == pytest.approx(np.std(values, ddof=1),
                                                                         rel=1e-9)
        assert [r["steady.rmse_position_m"] for r in comp.rows[name]] == values
    assert math.isnan(table["kinematic-ideal"]["whole.max_abs_wheel_torque_Nm.mean"])


def test_each_controller_keeps_the_scenario_kinematic_gains_and_model():
    s, label = short(["controller.k_x=2.0", "controller.model.mass_kg=25"])
    for name in compare.CONTROLLERS:
        setup = sc.Setup.of(compare.scenario_for(s, name, label), label)
        assert setup.controller.k_x == 2.0
        if not registry.get(name).produces_torque:
            assert isinstance(setup.plant, KinematicPlant)
        else:
            assert setup.controller.model.mass_kg == 25 and setup.plant.robot.mass_kg == 27


def test_compare_cli_writes_table_and_figures(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", "paper-square", "--controllers", "cascade-pi,cascade-synergetic",
                 "--runs", "2", "--max-wheel-torque", "10", "--set", "duration_s=30",
                 "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0
    assert "wheel-torque limit 10 N m" in printed and "cascade-pi" in printed
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["controller"]) == ["cascade-pi", "cascade-synergetic"]
    assert (table["whole.max_abs_wheel_torque_Nm.mean"] <= 10 + 1e-12).all()
    assert (table["runs"] == 2).all()
    md = (out / "comparison.md").read_text()
    assert md.count("\n| cascade-") == 2 and "steady.rmse_position_m" in md
    assert (out / "comparison_trajectory.png").exists() and (out / "comparison_errors.png").exists()
    assert "max_wheel_torque_Nm = 10.0" in (out / "scenario.toml").read_text()


@pytest.mark.parametrize("argv,expected", [
    (["--controllers", "cascade-lqr"], "'cascade-lqr' is not one of"),
    (["--controllers", "cascade-pi,cascade-pi"], "listed twice"),
    (["--max-wheel-torque", "-3"], "expected a positive number"),
    (["--max-wheel-torque", "nan"], "expected a positive number"),
    (["--runs", "0"], "expected an integer >= 1"),
])
def test_compare_bad_input(argv, expected, capsys, tmp_path):
    code = main(["compare", "paper-eight", *argv, "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and expected in err[0]


def test_scenario_controller_kinds_and_their_keys():
    s, _ = sc.load("paper-eight", ["controller.kind=cascade-smc", "controller.eta_v_m_s2=0.3"])
    assert sc.Setup.of(s).controller == CascadeSMC(eta_v_m_s2=0.3)
    with pytest.raises(UserError, match=r"controller.T_v_s: unknown key"):
        sc.load("paper-eight", ["controller.kind=cascade-pi", "controller.T_v_s=0.2"])
    with pytest.raises(UserError, match=r"controller.kind: 'lqr' is not one of cascade-synergetic"):
        sc.load("paper-eight", ["controller.kind=lqr"])
    s, _ = sc.load("paper-eight", ["controller.kind=cascade-synergetic-fd"])
    assert sc.Setup.of(s).controller.derivative == "finite-difference"
    again = sc.validate(__import__("tomllib").loads(s.to_toml()), "again")
    assert again.to_toml() == s.to_toml()


def test_baseline_results_are_written_by_run(tmp_path):
    assert main(["run", "paper-eight", "--set", "controller.kind=cascade-computed-torque",
                 "--no-plots", "--quiet", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["steady"]["rmse_position_m"] < 0.2 and not m["diverged"]


def test_compare_reports_recovery_times_some_runs_never_reached_as_not_recovered():
    """A mean over the recovered runs only would look better than the data (censoring)."""
    from syntrack.metrics import METRIC_NAMES, WINDOWS

    def row(recovery, unrecovered):
        return {"diverged": False, "max_recovery_time_s": recovery,
                "unrecovered_slips": unrecovered,
                **{f"{w}.{m}": 1.0 for w in WINDOWS for m in METRIC_NAMES}}

    rows = {"a": [row(1.0, 0), row(2.0, 0)], "b": [row(1.0, 0), row(None, 1)]}
    comp = compare.Comparison(["a", "b"], [0, 1], rows, {}, set())
    a, b = comp.table()
    assert a["max_recovery_time_s.mean"] == 1.5 and a["unrecovered_runs"] == 0
    assert math.isnan(b["max_recovery_time_s.mean"]) and b["unrecovered_runs"] == 1
    line_b = next(x for x in compare.markdown(comp, "t").splitlines() if x.startswith("| b "))
    assert line_b.endswith("| not recovered |")


def test_comparison_title_says_the_torque_limit_or_none():
    paper, _ = sc.load("paper-eight")
    assert compare.title(paper) == "paper-eight, no torque limit"
    limited, _ = sc.load("paper-eight", ["robot.max_wheel_torque_Nm=10"])
    assert compare.title(limited) == "paper-eight, wheel-torque limit 10 N m"
