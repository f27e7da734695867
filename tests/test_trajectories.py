"""References: exact position derivatives and the unicycle reference against finite differences,
and the v_r = 0 rule of the module docstring (square corners, references at rest)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syntrack.errors import UserError
from syntrack.trajectories import (
    N_REF,
    Circle,
    ExpressionReference,
    FigureEight,
    FunctionReference,
    Line,
    Square,
)

# Central differences of 8th order, for the first derivative: sum_j C[j] f(t + j h) / h.
OFFSETS = np.arange(-4, 5)
C1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
C2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])

# Tolerance on |exact - finite difference| for a stencil over values f with step h:
#   1e3 eps max|f| / h^k  (rounding: the stencil amplifies value rounding by ~1.7 / h^k)
#   + 1e-9 max|exact|     (truncation, O((h/T)^8) for a time scale T >= 0.5 s of the signal)
#   + 1e-12               (quantities that vanish, e.g. omega_r on the square's sides).
# With h = 0.01 s the measured worst ratio error / tolerance over 300 points per reference is
# 0.055 (omega_r' of the FunctionReference, truncation-bound); most checks are at 1e-3 to 4e-2.
H_S = 0.01
EPS = np.finfo(float).eps
ROUND_K = 1e3
TRUNC_R = 1e-9


def tol(values, exact, order=1, h=H_S) -> float:
    return (ROUND_K * EPS * float(np.max(np.abs(values))) / h**order
            + TRUNC_R * float(np.max(np.abs(exact))) + 1e-12)


def fd1(values: np.ndarray, h: float = H_S) -> np.ndarray:
    """values: shape (n, 9) on the stencil t + OFFSETS h; returns d/dt at the centres, (n,)."""
    return values @ C1 / h


def fd2(values: np.ndarray, h: float = H_S) -> np.ndarray:
    return values @ C2 / h**2


def stencil(t_s: np.ndarray, h: float = H_S) -> np.ndarray:
    return (t_s[:, None] + OFFSETS[None, :] * h).ravel()


def fun_ref(t):
    """A Python function on the time jet, through numpy ufuncs only."""
    x = 4.0 * np.sin(0.3 * t) + np.cos(0.7 * t) ** 2 + np.sqrt(1.0 + 0.01 * t * t)
    y = 3.0 * np.cos(0.25 * t) * np.exp(-0.05 * t) + np.arctan(0.2 * t) - 0.1 * t
    return x, y


REFERENCES = {
    "square": Square(),
    "square-fast": Square(amplitude_m=3.0, frequency_rad_s=0.7),
    "figure-eight": FigureEight(amplitude_m=10.0),
    "figure-eight-small": FigureEight(amplitude_m=2.0, frequency_rad_s=0.5),
    "circle": Circle(radius_m=5.0, frequency_rad_s=0.3, center_x_m=1.0, center_y_m=-2.0,
                     phase_rad=0.4),
    "circle-cw": Circle(radius_m=2.0, frequency_rad_s=-0.6),
    "line": Line(speed_m_s=0.8, heading_rad=2.0, start_x_m=1.0, start_y_m=-1.0),
    "expression": ExpressionReference(
        x="a*cos(0.4*t) + 0.5*t + log(2 + t)", y="2*sin(0.6*t) + exp(-t/10) + tanh(t - 3)",
        constants={"a": 3.0},
    ),
    "function": FunctionReference(fun_ref),
}


def smooth_times(ref, n=40, seed=0) -> np.ndarray:
    """Random times in [0.5, 60] s where the reference is smooth over the stencil: away
    (>= 20 h) from the square's corners t = k pi / (2 w), and where its time scale
    |p'| / |p''| >= 0.5 s (a slow, tight turn needs a finer stencil)."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.5, 60.0, 8 * n)
    if isinstance(ref, Square):
        period = math.pi / (2.0 * abs(ref.frequency_rad_s))
        phase = np.mod(t, period)
        t = t[(phase > 20 * H_S) & (phase < period - 20 * H_S)]
    px, py = ref.position_jets(t)
    speed = np.hypot(*(np.broadcast_to(np.asarray(p.d1, dtype=float), t.shape) for p in (px, py)))
    acc = np.hypot(*(np.broadcast_to(np.asarray(p.d2, dtype=float), t.shape) for p in (px, py)))
    t = t[speed >= 0.5 * acc]
    assert t.size >= n
    return t[:n]


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_position_derivatives_against_finite_differences(name):
    ref = REFERENCES[name]
    t = smooth_times(ref)
    px, py = ref.position_jets(t)
    sx, sy = ref.position_jets(stencil(t))
    for center, sten in ((px, sx), (py, sy)):
        d = [np.broadcast_to(np.asarray(v, dtype=float), t.shape) for v in center.derivatives]
        s = [np.broadcast_to(np.asarray(v, dtype=float), (t.size * 9,)).reshape(t.size, 9)
             for v in sten.derivatives]
        np.testing.assert_array_equal(s[0][:, 4], d[0])  # the stencil's centre is the point
        # each derivative is the derivative of the one before it ...
        for k in range(3):
            np.testing.assert_allclose(d[k + 1], fd1(s[k]), rtol=0, atol=tol(s[k], d[k + 1]),
                                       err_msg=f"{name}: d{k + 1} vs FD of d{k}")
        # ... and the second derivative is the position's second difference
        np.testing.assert_allclose(d[2], fd2(s[0]), rtol=0, atol=tol(s[0], d[2], order=2),
                                   err_msg=f"{name}: d2 vs second difference of d0")


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_unicycle_reference_against_finite_differences(name):
    ref = REFERENCES[name]
    t = smooth_times(ref, seed=1)
    r = ref.evaluate(t)
    s = ref.evaluate(stencil(t))
    grid = lambda a: a.reshape(t.size, 9)  # noqa: E731
    assert np.all(r.v_m_s > 1e-3), "test points must be where the reference moves"

    # x_r, y_r are the positions; v_r = |p'|, theta_r = atan2(y', x') from FD of the position
    xd, yd = fd1(grid(s.x_m)), fd1(grid(s.y_m))
    np.testing.assert_array_equal(grid(s.x_m)[:, 4], r.x_m)
    np.testing.assert_array_equal(grid(s.y_m)[:, 4], r.y_m)
    np.testing.assert_allclose(r.v_m_s, np.hypot(xd, yd), rtol=0,
                               atol=tol(np.hypot(s.x_m, s.y_m), r.v_m_s))
    heading_err = np.angle(np.exp(1j * (r.theta_rad - np.arctan2(yd, xd))))
    np.testing.assert_allclose(heading_err, 0.0, atol=1e-9)
    assert np.all((r.theta_rad > -math.pi) & (r.theta_rad <= math.pi))

    # omega_r, v_r', omega_r' against differences of the evaluated theta_r (unwrapped), v_r
    theta = np.unwrap(grid(s.theta_rad), axis=1)
    np.testing.assert_allclose(r.omega_rad_s, fd1(theta), rtol=0,
                               atol=tol(theta, r.omega_rad_s))
    np.testing.assert_allclose(r.dv_m_s2, fd1(grid(s.v_m_s)), rtol=0,
                               atol=tol(s.v_m_s, r.dv_m_s2))
    np.testing.assert_allclose(r.domega_rad_s2, fd1(grid(s.omega_rad_s)), rtol=0,
                               atol=tol(s.omega_rad_s, r.domega_rad_s2))
    np.testing.assert_allclose(r.domega_rad_s2, fd2(theta), rtol=0,
                               atol=tol(theta, r.domega_rad_s2, order=2))


def test_figure_eight_turns_both_ways():
    """A sanity check that the omega comparison above is not vacuous."""
    r = FigureEight().evaluate(np.linspace(0.0, 31.4, 200))
    assert r.omega_rad_s.max() > 0.05 and r.omega_rad_s.min() < -0.05
    assert np.abs(r.domega_rad_s2).max() > 0.01


@pytest.mark.parametrize("radius, w", [(5.0, 0.2), (2.0, -0.6), (0.5, 3.0)])
def test_circle_has_constant_speed_and_turn_rate(radius, w):
    t = np.linspace(0.0, 50.0, 1001)
    r = Circle(radius_m=radius, frequency_rad_s=w, center_x_m=3.0, phase_rad=1.0).evaluate(t)
    np.testing.assert_allclose(r.v_m_s, radius * abs(w), rtol=1e-14)
    np.testing.assert_allclose(r.omega_rad_s, w, rtol=1e-13)
    np.testing.assert_allclose(r.dv_m_s2, 0.0, atol=1e-14 * radius * w * w)
    np.testing.assert_allclose(r.domega_rad_s2, 0.0, atol=1e-13 * abs(w) ** 3)
    np.testing.assert_allclose(np.hypot(r.x_m - 3.0, r.y_m), radius, rtol=1e-14)


def test_line_reference():
    t = np.linspace(0.0, 10.0, 11)
    r = Line(speed_m_s=0.8, heading_rad=2.0, start_x_m=1.0).evaluate(t)
    np.testing.assert_allclose(r.x_m, 1.0 + 0.8 * math.cos(2.0) * t, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(r.theta_rad, 2.0, rtol=1e-15)
    np.testing.assert_allclose(r.v_m_s, 0.8, rtol=1e-15)
    for a in (r.omega_rad_s, r.dv_m_s2, r.domega_rad_s2):
        np.testing.assert_array_equal(a, 0.0)


def test_table_layout():
    t = np.linspace(0.0, 3.0, 7)
    r = FigureEight().evaluate(t)
    tab = r.table()
    assert tab.shape == (7, N_REF) and tab.flags.c_contiguous
    cols = [r.x_m, r.y_m, r.theta_rad, r.v_m_s, r.omega_rad_s, r.dv_m_s2, r.domega_rad_s2]
    for j, col in enumerate(cols):
        np.testing.assert_array_equal(tab[:, j], col)


def test_evaluate_one_sample_equals_batch():
    t = np.array([0.0, 1.3, 7.0, 22.5])
    ref = REFERENCES["function"]
    batch = ref.evaluate(t).table()
    for i, ti in enumerate(t):
        np.testing.assert_allclose(ref.evaluate(ti).table()[0], batch[i], rtol=1e-14, atol=1e-15)


# --- the square: finite everywhere, the corner rule ---------------------------------------

SQ = Square()
W = SQ.frequency_rad_s
CORNER_PERIOD_S = math.pi / (2 * W)
# Direction of the upcoming segment after corner k (cycle of 4): from (0, a) to (a, 0) heading
# -pi/4, then to (0, -a) at -3pi/4, to (-a, 0) at 3pi/4, back to (0, a) at pi/4.
UPCOMING = [-math.pi / 4, -3 * math.pi / 4, 3 * math.pi / 4, math.pi / 4]


def test_square_is_finite_over_100_s_and_at_the_corners():
    t = np.arange(20001) * 0.005
    tab = SQ.evaluate(t).table()
    assert np.isfinite(tab).all()
    corners = np.arange(13) * CORNER_PERIOD_S  # the corners within 100 s, evaluated exactly
    ctab = SQ.evaluate(corners).table()
    assert np.isfinite(ctab).all()
    assert np.all(ctab[:, 3] < 1e-12)  # v_r = 0 at the corners (to rounding)
    # the rule's v_r' = +-|p''| = 2 sqrt(2) a w^2 at a corner (- within rounding before it)
    np.testing.assert_allclose(np.abs(ctab[:, 5]), 2 * math.sqrt(2) * SQ.amplitude_m * W**2,
                               rtol=1e-12)
    assert ctab[0, 5] > 0  # t = 0 exactly: the reference is about to move
    np.testing.assert_allclose(ctab[:, 4], 0.0, atol=1e-15)  # straight segments: omega_r = 0
    np.testing.assert_array_equal(ctab[:, 6], 0.0)  # omega_r' = 0 by the rule
    # positions are the corners (0, a), (a, 0), (0, -a), (-a, 0)
    expected = np.array([[0, 10], [10, 0], [0, -10], [-10, 0]] * 4, dtype=float)[:13]
    np.testing.assert_allclose(ctab[:, :2], expected, atol=1e-12)


def test_square_heading_on_each_segment():
    """Away from the corners theta_r is the segment's direction, the same list as UPCOMING."""
    t = (np.arange(12) + 0.5) * CORNER_PERIOD_S
    r = SQ.evaluate(t)
    np.testing.assert_allclose(r.theta_rad, [UPCOMING[k % 4] for k in range(12)], atol=1e-12)


def test_square_heading_at_first_corner_and_right_limits():
    """At t = 0 exactly and just after each corner, theta_r is the upcoming segment's."""
    r = SQ.evaluate([0.0])
    assert r.theta_rad[0] == pytest.approx(UPCOMING[0], abs=1e-15)
    assert r.v_m_s[0] == 0.0
    after = np.arange(13) * CORNER_PERIOD_S + 1e-9
    r = SQ.evaluate(after)
    np.testing.assert_allclose(r.theta_rad, [UPCOMING[k % 4] for k in range(13)], atol=1e-6)


def test_square_heading_at_floating_point_corners_follows_the_motion():
    """fl(k pi / (2 w)) lands within rounding of a corner, on one side or the other: before
    it (p' . p'' < 0, still stopping) the heading is the arriving segment's, at or after it
    the upcoming one's. Never anything else (e.g. not back along the arriving segment)."""
    corners = np.arange(13) * CORNER_PERIOD_S
    r = SQ.evaluate(corners)
    px, py = SQ.position_jets(corners)
    stopping = px.d1 * px.d2 + py.d1 * py.d2 < 0
    assert stopping.any() and (~stopping).any()  # both cases occur among these corners
    k = np.arange(13)
    expect = np.where(stopping, np.take(UPCOMING, (k - 1) % 4), np.take(UPCOMING, k % 4))
    err = np.angle(np.exp(1j * (r.theta_rad - expect)))
    np.testing.assert_allclose(err, 0.0, atol=1e-6)
    assert (np.sign(r.dv_m_s2) == np.where(stopping, -1, 1)).all()


def test_square_heading_near_corners_on_the_simulation_grid():
    """On the dt grid the corner is never hit exactly: before it theta_r is the arriving
    segment's direction, after it the upcoming one's."""
    t = np.arange(20001) * 0.005
    r = SQ.evaluate(t)
    k = np.rint(t / CORNER_PERIOD_S).astype(int)
    offset = t - k * CORNER_PERIOD_S
    near = (np.abs(offset) < 0.05) & (np.abs(offset) > 1e-6) & (k > 0)
    expect = np.where(offset > 0, np.take(UPCOMING, k % 4), np.take(UPCOMING, (k - 1) % 4))
    err = np.angle(np.exp(1j * (r.theta_rad - expect)))
    assert near.sum() > 100
    np.testing.assert_allclose(err[near], 0.0, atol=1e-9)


# --- references at rest -------------------------------------------------------------------


def test_reference_always_at_rest_has_heading_zero():
    t = np.linspace(0.0, 5.0, 11)
    r = ExpressionReference(x="0*t", y="0*t").evaluate(t)
    tab = r.table()
    assert np.isfinite(tab).all()
    np.testing.assert_array_equal(tab[:, 2:], 0.0)  # theta, v, omega, v', omega'
    r = FunctionReference(lambda t: (1.0, 2.0)).evaluate(t)
    np.testing.assert_array_equal(r.x_m, 1.0)
    np.testing.assert_array_equal(r.theta_rad, 0.0)


@pytest.mark.parametrize("x, y, heading", [
    ("t**3", "0*t", 0.0),
    ("-t**3", "0*t", math.pi),
    ("0*t", "t**3", math.pi / 2),
    ("0*t", "-t**3", -math.pi / 2),
    ("t**2", "-t**2", -math.pi / 4),
    ("-t**2", "t**3", math.pi),
])
def test_start_at_rest_takes_first_nonzero_derivative(x, y, heading):
    t = np.array([0.0, 1e-3, 0.5, 1.0])
    r = ExpressionReference(x=x, y=y).evaluate(t)
    assert r.v_m_s[0] == 0.0
    assert r.theta_rad[0] == pytest.approx(heading, abs=1e-15)
    # ... the direction the reference is about to move: the heading just after
    assert r.theta_rad[1] == pytest.approx(heading, abs=2e-3)
    assert np.isfinite(r.table()).all()


def test_start_at_rest_limits_of_speed_and_turn_rate():
    """p = (t^2, t^3): theta = atan(1.5 t), v = t sqrt(4 + 9 t^2); at t = 0 the rule gives
    v_r' = |p''| = 2, omega_r = (p'' x p''') / (2 |p''|^2) = 1.5, omega_r' = 0."""
    r = ExpressionReference(x="t**2", y="t**3").evaluate([0.0])
    assert (r.theta_rad[0], r.v_m_s[0]) == (0.0, 0.0)
    assert r.dv_m_s2[0] == pytest.approx(2.0, rel=1e-15)
    assert r.omega_rad_s[0] == pytest.approx(1.5, rel=1e-15)
    assert r.domega_rad_s2[0] == 0.0
    # the right-sided limits they stand for
    h = 1e-6
    after = ExpressionReference(x="t**2", y="t**3").evaluate([h])
    assert after.omega_rad_s[0] == pytest.approx(1.5, rel=1e-5)
    assert after.v_m_s[0] / h == pytest.approx(2.0, rel=1e-5)


def test_rest_after_motion_holds_the_heading():
    """x = y = t - |t - 1|: moves at heading pi/4 until t = 1, then stands still."""
    t = np.linspace(0.0, 3.0, 13)
    r = ExpressionReference(x="t - abs(t - 1)", y="t - abs(t - 1)").evaluate(t)
    np.testing.assert_allclose(r.theta_rad, math.pi / 4, rtol=1e-15)
    np.testing.assert_allclose(r.v_m_s, np.where(t < 1.0, 2 * math.sqrt(2), 0.0), rtol=1e-15)
    assert np.isfinite(r.table()).all()


def test_rest_then_motion_rule():
    """y = t + |t - 1| stands still until t = 1 (heading 0, the first sample's), then moves
    along +y; at t = 1 itself abs takes the right side, so the reference moves already."""
    t = np.linspace(0.0, 2.0, 9)
    r = ExpressionReference(x="0*t", y="t + abs(t - 1)").evaluate(t)
    np.testing.assert_array_equal(r.theta_rad, np.where(t < 1.0, 0.0, math.pi / 2))
    np.testing.assert_array_equal(r.v_m_s, np.where(t < 1.0, 0.0, 2.0))


def test_corner_at_an_exact_kink_takes_the_upcoming_direction():
    """Arrive along -y to the origin at t = 1, leave along +x; t = 1 is exactly representable,
    so the kink is seen exactly and the rule gives the upcoming direction."""
    ref = ExpressionReference(x="((t - 1 + abs(t - 1))/2)**2", y="((abs(t - 1) - (t - 1))/2)**2")
    r = ref.evaluate([0.5, 1.0, 1.5])
    np.testing.assert_allclose(r.theta_rad, [-math.pi / 2, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(r.v_m_s, [1.0, 0.0, 1.0], rtol=1e-15)
    assert r.dv_m_s2[1] == pytest.approx(2.0)


# --- undefined formulas -------------------------------------------------------------------


@pytest.mark.parametrize("x, t, when", [
    ("sqrt(t - 1)", np.linspace(0.0, 2.0, 5), "t = 0 s"),
    ("sqrt(2 - t)", np.linspace(0.0, 2.0, 5), "t = 2 s"),  # finite value, infinite slope
    ("1/(t - 1.5)", np.linspace(0.0, 3.0, 7), "t = 1.5 s"),
    ("log(t - 3)", np.linspace(3.5, 5.0, 4), None),  # defined on the whole grid
])
def test_undefined_formula_names_the_time(x, t, when):
    ref = ExpressionReference(x=x, y="t")
    if when is None:
        assert np.isfinite(ref.evaluate(t).table()).all()
        return
    with pytest.raises(UserError, match=rf"not finite at {when}") as info:
        ref.evaluate(t)
    assert str(info.value).startswith("trajectory: ")


def test_expression_reference_bad_formula_is_user_error():
    with pytest.raises(UserError, match=r"^trajectory\.y: unknown name 'q'"):
        ExpressionReference(x="t", y="q*t")
    with pytest.raises(UserError, match=r"^trajectory\.x: constant name 'pi'"):
        ExpressionReference(x="t", y="t", constants={"pi": 3.0})


def test_expression_and_function_reference_agree():
    ex = ExpressionReference(x="3*sin(0.4*t)", y="2*cos(0.3*t)*t")
    fn = FunctionReference(lambda t: (3 * np.sin(0.4 * t), 2 * np.cos(0.3 * t) * t))
    t = np.linspace(0.0, 20.0, 41)
    np.testing.assert_allclose(ex.evaluate(t).table(), fn.evaluate(t).table(),
                               rtol=1e-14, atol=1e-14)


def test_to_dict_is_the_kind_and_the_fields_in_their_order():
    assert list(Square().to_dict().items()) == [("kind", "square"), ("amplitude_m", 10.0),
                                                ("frequency_rad_s", 0.2)]
    assert FigureEight(amplitude_m=3.0).to_dict() == {"kind": "figure-eight", "amplitude_m": 3.0,
                                                      "frequency_rad_s": 0.2}
    assert list(Circle(radius_m=2.0, phase_rad=0.5).to_dict()) == [
        "kind", "radius_m", "frequency_rad_s", "center_x_m", "center_y_m", "phase_rad"]
    assert Line(speed_m_s=2.0).to_dict() == {"kind": "line", "speed_m_s": 2.0, "heading_rad": 0.0,
                                             "start_x_m": 0.0, "start_y_m": 0.0}
    expression = ExpressionReference("a * t", "0", {"a": 2})
    assert expression.to_dict() == {"kind": "expression", "x": "a * t", "y": "0",
                                    "constants": {"a": 2.0}}
    with pytest.raises(NotImplementedError):
        FunctionReference(lambda t: (t, t)).to_dict()


def test_the_paper_curves_check_their_fields():
    with pytest.raises(UserError, match="trajectory.amplitude_m"):
        Square(amplitude_m=-1.0)
    with pytest.raises(UserError, match="trajectory.frequency_rad_s"):
        FigureEight(frequency_rad_s=math.nan)
