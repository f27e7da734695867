"""The path reference (syntrack.paths): it passes within its tolerance of every waypoint, its
profile respects every limit at every sample, its derivatives are exact and continuous, and
a stop-and-turn path stops and turns on the spot at each corner."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.jet import Jet
from syntrack.paths.limits import PathLimits
from syntrack.paths.reference import PathReference, read_waypoints
from syntrack.robot import RobotParams

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SQUARE = ((0.0, 10.0), (10.0, 0.0), (0.0, -10.0), (-10.0, 0.0))
TEN_NM = RobotParams(max_wheel_torque_Nm=10.0)
# wheel friction that takes a fair share of the 8 N m feedforward bound: 1 N m Coulomb, and
# 0.1 N m s/rad viscous (2 N m at 2 m/s)
FRICTION = TEN_NM.replace(viscous_Nm_s_rad=0.1, coulomb_Nm=1.0)
CORRIDOR, _ = read_waypoints(EXAMPLES / "corridor-loop.csv")


def _paths() -> dict[str, PathReference]:
    return {
        "square": PathReference(waypoints_m=SQUARE, loop=True, max_speed_m_s=2.0, robot=TEN_NM),
        "corridor": PathReference(waypoints_m=tuple(map(tuple, CORRIDOR)), loop=True,
                                  corner_tolerance_m=0.05, max_speed_m_s=1.5,
                                  max_lateral_accel_m_s2=1.0, robot=TEN_NM),
        "open-zigzag": PathReference(waypoints_m=((0, 0), (4, 1), (6, -2), (9, 0), (12, 0)),
                                     max_speed_m_s=1.2, max_accel_m_s2=0.8,
                                     max_wheel_speed_rad_s=15.0, robot=TEN_NM),
        "stop-square": PathReference(waypoints_m=SQUARE, loop=True, corners="stop",
                                     max_speed_m_s=2.0, max_wheel_speed_rad_s=30.0,
                                     robot=TEN_NM),
        "square-friction": PathReference(waypoints_m=SQUARE, loop=True, max_speed_m_s=2.0,
                                         robot=FRICTION),
        "stop-square-friction": PathReference(waypoints_m=SQUARE, loop=True, corners="stop",
                                              max_speed_m_s=2.0, max_wheel_speed_rad_s=30.0,
                                              robot=FRICTION),
    }


PATHS = _paths()
SMOOTH = [name for name, p in PATHS.items() if p.corners == "smooth"]


def _samples(ref: PathReference, laps: float = 1.5):
    """The reference every 1 ms over its first lap and `laps` steady laps (an open path: to
    rest and 1 s beyond)."""
    law = ref.plan.law
    end = law.end_s + (laps - 1.0) * law.lap_s if law.period_s else law.end_s + 1.0
    return ref.evaluate(np.arange(0.0, end, 1e-3))


@pytest.mark.parametrize("name", sorted(PATHS))
def test_the_path_passes_within_its_tolerance_of_every_waypoint(name):
    ref = PATHS[name]
    r = _samples(ref, laps=1.0)
    points = np.array(ref.waypoints_m)
    distance = np.hypot(r.x_m[None, :] - points[:, 0, None], r.y_m[None, :] - points[:, 1, None])
    tolerance = ref.corner_tolerance_m if ref.corners == "smooth" else 1e-9
    assert distance.min(axis=1).max() <= tolerance


@pytest.mark.parametrize("name", sorted(PATHS))
def test_the_profile_respects_every_limit_at_every_sample(name):
    ref = PATHS[name]
    r = _samples(ref)
    usage = ref.plan.limits.usage(r.v_m_s, r.omega_rad_s, r.dv_m_s2, r.domega_rad_s2)
    assert "feedforward torque" in usage
    for quantity, (value, bound, _) in usage.items():
        assert value.max() <= bound * (1 + 1e-9), quantity
    # the acceptance's form: no sample of the feedforward torque above max_wheel_torque_Nm
    tau_r, tau_l = ref.plan.limits.feedforward_torques(r.v_m_s, r.omega_rad_s, r.dv_m_s2,
                                                       r.domega_rad_s2)
    assert max(np.abs(tau_r).max(), np.abs(tau_l).max()) <= 0.8 * 10.0 * (1 + 1e-9)


@pytest.mark.parametrize("name", ["square", "square-friction"])
def test_the_limits_bind_a_tight_profile_is_not_needlessly_slow(name):
    r = _samples(PATHS[name])
    usage = PATHS[name].plan.limits.usage(r.v_m_s, r.omega_rad_s, r.dv_m_s2,
                                          r.domega_rad_s2)
    assert max(v.max() / b for v, b, _ in usage.values()) > 0.99  # some limit is reached


@pytest.mark.parametrize("name", ["square", "stop-square"])
def test_a_robot_with_friction_gets_a_slower_path_that_keeps_its_feedforward_in_the_margin(name):
    """The frictionless robot's profile, with the friction feedforward the controller adds
    for the robot with friction (b phi' + c tanh(phi' / 0.1 rad/s) a wheel), leaves the 8 N m
    margin; the path planned for that robot keeps it (every sample: the test above) and is
    slower for it."""
    plain = PATHS[name]
    rough = PATHS[f"{name}-friction"]
    r = _samples(plain)
    limits = rough.plan.limits
    tau_r, tau_l = limits.feedforward_torques(r.v_m_s, r.omega_rad_s, r.dv_m_s2,
                                              r.domega_rad_s2)
    f_r, f_l = limits.friction_torques(r.v_m_s, r.omega_rad_s)
    inertial = plain.plan.limits.feedforward_torques(r.v_m_s, r.omega_rad_s, r.dv_m_s2,
                                                     r.domega_rad_s2)
    np.testing.assert_allclose(tau_r, inertial[0] + f_r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tau_l, inertial[1] + f_l, rtol=0, atol=1e-12)
    radius, half_track = FRICTION.wheel_radius_m, FRICTION.half_track_m
    wheels = (r.v_m_s + np.array([[half_track], [-half_track]]) * r.omega_rad_s) / radius
    forward = wheels.min(axis=0) > 2.0  # both tanh are 1 there: b (phi_R + phi_L) + 2 c
    assert forward.any()
    np.testing.assert_allclose((f_r + f_l)[forward],
                               0.1 * 2 * r.v_m_s[forward] / radius + 2.0, rtol=1e-9)
    assert np.maximum(np.abs(tau_r), np.abs(tau_l)).max() > 1.05 * limits.torque_bound_Nm
    assert rough.plan.law.lap_s > plain.plan.law.lap_s  # the speed bound binds most of a lap
    mine = _samples(rough)
    for quantity, (value, bound, _) in limits.usage(mine.v_m_s, mine.omega_rad_s,
                                                    mine.dv_m_s2, mine.domega_rad_s2).items():
        assert value.max() <= bound * (1 + 1e-9), quantity


def test_a_coulomb_friction_that_fills_the_torque_bound_is_one_clear_error():
    with pytest.raises(UserError, match="coulomb_Nm = 8 N m leaves nothing"):
        PathLimits(TEN_NM.replace(coulomb_Nm=8.0))


@pytest.mark.parametrize("name", sorted(PATHS))
def test_the_derivatives_the_laws_use_are_continuous(name):
    """v_r, omega_r, v_r', omega_r' (and the position) change by O(dt) from sample to sample:
    their largest step shrinks tenfold with a tenfold finer grid (a jump would not)."""
    ref = PATHS[name]
    end = ref.plan.law.end_s + 2.0
    steps = []
    for dt in (1e-3, 1e-4):
        r = ref.evaluate(np.arange(0.0, end, dt))
        theta = np.unwrap(r.theta_rad)
        steps.append(np.array([np.abs(np.diff(s)).max() for s in
                               (r.x_m, r.y_m, theta, r.v_m_s, r.omega_rad_s, r.dv_m_s2,
                                r.domega_rad_s2)]))
    ratio = steps[1] / np.maximum(steps[0], 1e-300)
    assert (ratio < 0.15).all(), ratio


CONTROL_DT_S = 0.005  # the scenarios' dt_s


@pytest.mark.parametrize("name", ["stop-square", "stop-square-friction"])
def test_a_stop_loops_reference_is_continuous_and_exact_where_one_piece_hands_over(name):
    """Around every hand-over from a leg to a turn or back (where a dwell of the raw profile
    ends: one piece's smoothed motion has just left the window, the next one's enters), the
    lap's wrap and a steady lap's included, sampled at the control rate and 1000 and 5000
    times finer: v_r, omega_r, v_r' and omega_r' step by at most the jerk bound J times the
    step, and the central differences of v_r and omega_r are v_r' and omega_r' to J h (h:
    half the step). A piece told by the rounded progress alone hands over microseconds
    early, and the turn's last motion is read as the leg's v_r and v_r'."""
    ref = PATHS[name]
    law = ref.plan.law
    raw = law.raw
    dwell_end = raw.t_s[1:][(raw.rate[:-1] == 0.0) & (raw.rate[1:] == 0.0)]
    hand_over = law.time_scale * np.concatenate([dwell_end, dwell_end + law.period_s])
    assert hand_over.size == 4 * 8  # 8 pieces a lap, the raw profile's two laps and one more
    # sigma''' = (a(t) - a(t - T)) / T in raw time, slowed down by time_scale
    jerk = 2.0 * np.abs(raw.accel).max() / law.window_s / law.time_scale ** 3
    for dt, span in ((CONTROL_DT_S, 0.1), (5e-6, 2e-3), (1e-6, 2e-4)):
        offsets = np.arange(-span, span + 0.5 * dt, dt)
        t = (hand_over[:, None] + offsets[None, :]).ravel()
        r, before, after = ref.evaluate(t), ref.evaluate(t - dt / 2), ref.evaluate(t + dt / 2)
        bound = jerk * dt * (1.0 + 1e-6) + 1e-12
        for rate, accel in (("v_m_s", "dv_m_s2"), ("omega_rad_s", "domega_rad_s2")):
            value, derivative = (getattr(r, k).reshape(hand_over.size, -1) for k in (rate, accel))
            assert np.abs(np.diff(derivative, axis=1)).max() <= bound, (dt, accel)
            assert (np.abs(np.diff(value, axis=1)).max()
                    <= np.abs(derivative).max() * dt + bound), (dt, rate)
            central = (getattr(after, rate) - getattr(before, rate)) / dt
            np.testing.assert_allclose(central, getattr(r, accel), rtol=0,
                                       atol=jerk * dt / 2 + 1e-9, err_msg=f"{dt}: {accel}")


def _away_from_breakpoints(ref: PathReference, t: np.ndarray, margin_s: float) -> np.ndarray:
    law = ref.plan.law
    corners = np.concatenate([law.raw.t_s, law.raw.t_s + law.window_s]) * law.time_scale
    near = np.abs(t[:, None] - corners[None, :]).min(axis=1) < margin_s
    return t[~near]


OFFSETS = np.arange(-4, 5)
C1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
H_S = 1e-3


@pytest.mark.parametrize("name", SMOOTH)
def test_the_position_derivatives_match_finite_differences_to_their_order(name):
    """Within the first lap, away from the time law's breakpoints (where the third derivative
    of the position jumps, by the bounded jerk), each jet derivative is the 8th-order central
    difference of the one below it: to 1e-4 of its scale, since the curve's fifth derivative
    jumps at the B-spline's knots (the difference then converges as h^4, not h^8)."""
    ref = PATHS[name]
    rng = np.random.default_rng(3)
    t = _away_from_breakpoints(ref, rng.uniform(1.0, ref.plan.law.end_s, 400), 5 * H_S)[:60]
    assert t.size >= 30
    centre = ref.position(Jet.variable(t))
    around = ref.position(Jet.variable((t[:, None] + OFFSETS * H_S).ravel()))
    for exact, sten in zip(centre, around, strict=True):
        d = exact.derivatives
        s = [np.asarray(v).reshape(t.size, 9) for v in sten.derivatives]
        np.testing.assert_array_equal(s[0][:, 4], d[0])
        for k in range(3):
            fd = s[k] @ C1 / H_S
            scale = np.abs(d[k + 1]).max() + 1e-3
            np.testing.assert_allclose(d[k + 1], fd, rtol=0, atol=1e-4 * scale,
                                       err_msg=f"{name}: d{k + 1} vs the FD of d{k}")


@pytest.mark.parametrize("name", sorted(PATHS))
def test_the_unicycle_reference_matches_finite_differences_of_the_pose(name):
    ref = PATHS[name]
    h = 1e-4
    t = np.arange(0.5, ref.plan.law.end_s, 0.0137)
    r, before, after = ref.evaluate(t), ref.evaluate(t - h), ref.evaluate(t + h)
    moving = r.v_m_s > 0.05
    vx, vy = (after.x_m - before.x_m) / (2 * h), (after.y_m - before.y_m) / (2 * h)
    np.testing.assert_allclose(np.hypot(vx, vy), r.v_m_s, atol=1e-5)
    wrapped = np.angle(np.exp(1j * (after.theta_rad - before.theta_rad)))
    np.testing.assert_allclose((wrapped / (2 * h))[moving | (r.v_m_s == 0)],
                               r.omega_rad_s[moving | (r.v_m_s == 0)], atol=1e-4)
    np.testing.assert_allclose((after.v_m_s - before.v_m_s) / (2 * h), r.dv_m_s2, atol=1e-3)
    np.testing.assert_allclose((after.omega_rad_s - before.omega_rad_s) / (2 * h),
                               r.domega_rad_s2, atol=2e-3 * (1 + np.abs(r.domega_rad_s2).max()))


def test_a_loop_repeats_its_steady_lap_exactly():
    ref = PATHS["corridor"]
    law = ref.plan.law
    t = np.linspace(law.end_s, law.end_s + 7.0, 50)
    one, later = ref.evaluate(t), ref.evaluate(t + 3 * law.lap_s)
    for name in ("x_m", "y_m", "v_m_s", "omega_rad_s", "dv_m_s2", "domega_rad_s2"):
        np.testing.assert_allclose(getattr(later, name), getattr(one, name), atol=1e-9)


def test_an_open_path_ends_at_rest_at_its_last_waypoint():
    ref = PATHS["open-zigzag"]
    r = ref.evaluate([ref.plan.law.end_s, ref.plan.law.end_s + 100.0])
    np.testing.assert_allclose(r.x_m, 12.0, atol=1e-12)
    np.testing.assert_allclose(r.y_m, 0.0, atol=1e-12)
    assert (r.v_m_s == 0).all() and (r.dv_m_s2 == 0).all()


def test_a_stop_path_stops_and_turns_on_the_spot_at_each_corner():
    ref = PATHS["stop-square"]
    r = _samples(ref, laps=1.0)
    turning = np.abs(r.omega_rad_s) > 1e-9
    assert turning.any()
    assert (r.v_m_s[turning] == 0).all()  # turns on the spot, never while moving
    corners = np.array(SQUARE)
    at = np.hypot(r.x_m[turning, None] - corners[:, 0], r.y_m[turning, None] - corners[:, 1])
    assert at.min(axis=1).max() < 1e-9  # every turn is at a waypoint
    np.testing.assert_allclose(np.abs(np.diff(np.unwrap(r.theta_rad))).max(), 0.0, atol=0.05)


def test_the_start_is_at_rest_with_zero_acceleration():
    for ref in PATHS.values():
        r = ref.evaluate([0.0])
        assert r.v_m_s[0] == 0 and r.dv_m_s2[0] == 0 and r.omega_rad_s[0] == 0


def test_a_file_gives_the_same_path_as_its_waypoints(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("t_s,y_m,x_m\n0,0,0\n1,0,5\n2,3,5\n")
    points, duration = read_waypoints(path)
    np.testing.assert_array_equal(points, [[0, 0], [5, 0], [5, 3]])
    assert duration == 2.0
    a = PathReference(file=str(path), max_speed_m_s=1.0)
    b = PathReference(waypoints_m=((0, 0), (5, 0), (5, 3)), max_speed_m_s=1.0)
    t = np.linspace(0, 20, 200)
    np.testing.assert_array_equal(a.evaluate(t).table(), b.evaluate(t).table())


def test_a_files_t_s_slows_the_path_down_to_its_duration(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("x_m,y_m,t_s\n0,0,0\n5,0,30\n5,3,60\n")
    slow = PathReference(file=str(path), max_speed_m_s=1.0)
    assert slow.plan.law.end_s == pytest.approx(60.0)


@pytest.mark.parametrize(("waypoints", "message"), [
    (((0, 0), (1, 0), (1, 0), (2, 2)), "are the same point"),
    (((0, 0), (5, 0), (0, 0.5)), "sharper than corners"),
    (((0, 0),), "at least 2"),
])
def test_bad_waypoints_are_refused_in_one_line(waypoints, message):
    with pytest.raises(UserError, match=message):
        PathReference(waypoints_m=waypoints, max_speed_m_s=1.0)


def test_a_path_without_a_speed_bound_is_refused():
    with pytest.raises(UserError, match="speed bound"):
        PathReference(waypoints_m=SQUARE, loop=True)


def test_the_parameterised_square_is_slower_than_the_limits_allow_only_by_the_smoothing():
    law = PATHS["square"].plan.law
    assert 1.0 <= law.time_scale < 1.2
    assert 28.0 < law.lap_s < 36.0  # the paper's square takes 31.4 s a lap
    assert not math.isnan(law.lap_s)


@pytest.mark.parametrize("case", [
    dict(waypoints_m=((0, 0), (5, 0))),
    dict(waypoints_m=((0, 0), (0.01, 0))),
    dict(waypoints_m=((0, 0), (1, 0), (2, 0), (7, 0))),
    dict(waypoints_m=((0, 0), (4, 0), (2, 3)), loop=True),
    dict(waypoints_m=((0, 0), (0.05, 0), (0.05, 0.05)), loop=True),
    dict(waypoints_m=((0, 0), (4, 0), (4, 4), (0, 4), (0, 0)), loop=True),
    dict(waypoints_m=((0, 0), (1000, 0), (1000, 1000))),
    dict(waypoints_m=((0, 0), (2, 0), (4, 0), (4, 2), (0, 2)), loop=True, corners="stop",
         max_wheel_speed_rad_s=20.0),
], ids=["one-leg", "1-cm", "collinear", "triangle", "5-cm-loop", "closed-by-repeat", "1-km",
        "stop-collinear"])
def test_small_large_and_degenerate_paths_plan_and_stay_within_their_limits(case):
    ref = PathReference(max_speed_m_s=1.0, robot=TEN_NM, **case)
    r = _samples(ref, laps=1.0)
    assert np.isfinite(r.table()).all()
    for quantity, (value, bound, _) in ref.plan.limits.usage(
            r.v_m_s, r.omega_rad_s, r.dv_m_s2, r.domega_rad_s2).items():
        assert value.max() <= bound * (1 + 1e-9), quantity
    points = np.array(ref.waypoints_m)
    distance = np.hypot(r.x_m[None, :] - points[:, 0, None], r.y_m[None, :] - points[:, 1, None])
    assert distance.min(axis=1).max() <= ref.corner_tolerance_m
