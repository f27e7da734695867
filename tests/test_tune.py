"""syntrack tune: the search space, common random numbers, ranking, the certificate's
arithmetic, and convergence to a known optimum (a brute-force grid)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.montecarlo import parse_variation
from syntrack.tuning import pipeline
from syntrack.tuning.certificate import (
    binomial_tail,
    bootstrap_interval,
    certificate,
    clopper_pearson_lower,
)
from syntrack.tuning.generation import draw_runs, simulate_candidates
from syntrack.tuning.objective import Objective, Score, metric_columns, parse_constraint, ranks
from syntrack.tuning.search import score_batch
from syntrack.tuning.space import search_space

# The kinematic law on the kinematic plant, on a circle, with a 0.1 s control delay: too low a
# k_x tracks slowly, too high a k_x oscillates through the delay, so the mean RMSE over runs
# started off the circle (the noise: initial.y_m) has an interior minimum in k_x (near 7).
CIRCLE = ["plant=kinematic", "controller.kind=kinematic", 'trajectory={kind="circle"}',
          "duration_s=10", "dt_s=0.01", "sensor.delay_steps=10", "metrics.steady_from_s=0",
          "disturbance.torque_noise.enabled=false", "disturbance.slip.enabled=false",
          "initial.x_m=5", "initial.y_m=0", "initial.theta_rad=1.5707963267948966", "seed=3"]
CIRCLE_VARY = ("initial.y_m=uniform:-1,1",)
METRIC = "whole.rmse_position_m"


def _circle():
    return sc.load("paper-eight", CIRCLE)


def _tune(**changes):
    scenario, label = _circle()
    request = pipeline.TuneRequest(**{
        "gains": "k_x", "ranges": ("k_x=0.5,20",), "metric": METRIC, "stat": "mean",
        "varies": CIRCLE_VARY, "runs_per_candidate": 16, "generations": 12, "candidates": 6,
        "holdout": 100, **changes})
    return pipeline.tune(pipeline.prepare(scenario, label, request))


@pytest.fixture(scope="module")
def circle_tune():
    return _tune()


def test_converges_to_the_brute_force_optimum(circle_tune):
    scenario, label = _circle()
    setup = sc.Setup.of(scenario, label)
    runs = draw_runs(setup, [parse_variation(v, scenario) for v in CIRCLE_VARY], 99, 0, 64)
    grid = np.geomspace(0.5, 20, 61)  # 6 % steps
    tuned = circle_tune.search.tuned.gains["k_x"]
    batch = simulate_candidates(setup, runs, [{"k_x": float(k)} for k in [*grid, tuned]])
    mean = metric_columns(batch, [METRIC])[METRIC].reshape(len(grid) + 1, -1).mean(axis=1)
    best = grid[int(np.argmin(mean[:-1]))]
    # stated tolerance: within 25 % of the grid's k_x, and within 2 % of its objective
    assert abs(math.log(tuned / best)) < math.log(1.25), (tuned, best)
    assert mean[-1] <= 1.02 * mean[:-1].min()
    # the search started at the scenario's k_x = 2.8, well away from it
    assert mean[list(grid).index(grid[np.argmin(abs(grid - 2.8))])] > 1.1 * mean[:-1].min()


def test_same_seed_same_gains_bit_for_bit(circle_tune):
    again = _tune()
    assert again.search.tuned.gains == circle_tune.search.tuned.gains
    assert [e.gains for e in again.search.evaluated] == [
        e.gains for e in circle_tune.search.evaluated]
    other = _tune(generations=2)  # a different budget: a different tune, same first draws
    assert other.search.evaluated[0].gains == circle_tune.search.evaluated[0].gains


def test_diverged_candidates_never_best(circle_tune):
    s = circle_tune.search
    diverged = [e for e in s.evaluated if e.score.diverged_runs]
    assert diverged, "the range reaches k_x = 20, where runs diverge: the test needs some"
    for g in {e.generation for e in s.evaluated}:
        done = [e for e in s.evaluated if e.generation == g]
        if any(e.score.feasible for e in done):
            assert all(e.score.feasible for e in done if e.rank == 0)
    assert s.tuned.score.feasible
    # ranking alone: a tiny score with one diverged run ranks below a poor feasible one
    scores = [Score(0.001, 1, 0), Score(5.0, 0, 0), Score(0.002, 0, 3), Score(math.nan, 4, 0)]
    assert ranks(scores) == [2, 0, 1, 3]


def test_common_random_numbers_identical_candidates_identical_scores():
    scenario, label = sc.load("paper-eight", ["duration_s=4", "metrics.steady_from_s=1", "seed=5"])
    setup = sc.Setup.of(scenario, label)
    variations = [parse_variation("robot.mass_kg=uniform:-20%,+20%", scenario)]
    runs = draw_runs(setup, variations, 11, 3, 5)
    same = {"k_x": 2.0, "T_v_s": 0.2}
    batch = simulate_candidates(setup, runs, [same, {"k_x": 3.0, "T_v_s": 0.2}, same])
    objective = Objective("steady.rmse_position_m", "p95")
    scores = score_batch(objective, batch, 3, 5)
    assert scores[0] == scores[2] and scores[0] != scores[1]
    assert np.array_equal(batch.acc[0:5], batch.acc[10:15])
    # the runs differ from each other, and are redrawn each generation
    assert len(set(runs.seeds)) == 5
    assert len({v[0] for v in runs.values}) == 5
    assert draw_runs(setup, variations, 11, 4, 5).seeds != runs.seeds
    assert draw_runs(setup, variations, 11, 3, 5).values == runs.values


def test_search_space_log_scale_round_trip():
    kind = registry.get("cascade-synergetic")
    space = search_space(kind, ["k_x", "T_v_s"], {"k_x": (0.5, 10.0)},
                         {"k_x": 2.8, "T_v_s": 0.1})
    kx, tv = space.gains
    assert (kx.low, kx.high) == (0.5, 10.0)
    assert tv.low == pytest.approx(0.1 / 30) and tv.high == pytest.approx(3.0)
    assert tv.to_unit(0.1) == pytest.approx(0.5)  # the start is in the middle, in log
    assert space.values(space.start_unit()) == pytest.approx(space.start_values())
    assert kx.from_unit(-1.0) == 0.5 and kx.from_unit(2.0) == 10.0
    assert kx.from_unit(0.5) == pytest.approx(math.sqrt(5.0))
    with pytest.raises(UserError, match="outside"):
        search_space(kind, ["k_x"], {"k_x": (3.0, 10.0)}, {"k_x": 2.8})


def test_constraints_parse_and_count_violating_runs():
    c = parse_constraint("whole.max_abs_wheel_torque_Nm <= 10")
    assert (c.metric, c.op, c.bound) == ("whole.max_abs_wheel_torque_Nm", "<=", 10.0)
    assert list(c.holds(np.array([9.0, 10.0, 11.0, np.nan]))) == [True, True, False, False]
    for bad in ("whole.max_abs_wheel_torque_Nm < 10", "steady.nope<=1", "x<=abc"):
        with pytest.raises(UserError):
            parse_constraint(bad)


def test_clopper_pearson_against_hand_computed_values():
    # k = n: the bound solves p^n = alpha, so it is alpha^(1/n)
    assert clopper_pearson_lower(90, 90, 0.99) == pytest.approx(0.01 ** (1 / 90), abs=1e-10)
    # 9 of 10 at 95 %: solve 10 p^9 (1 - p) + p^10 = 0.05 by hand: p = 0.6058
    p = clopper_pearson_lower(9, 10, 0.95)
    assert p == pytest.approx(0.6058, abs=5e-5)
    assert 10 * p**9 * (1 - p) + p**10 == pytest.approx(0.05, abs=1e-9)
    assert clopper_pearson_lower(0, 10, 0.95) == 0.0
    assert binomial_tail(2, 3, 0.5) == pytest.approx(0.5)  # (3 + 1) / 8


def test_certificate_order_statistic():
    values = np.arange(1.0, 101.0)  # 100 runs: 0.95^100 = 0.0059 <= 0.01 < P(X >= 99) = 0.037
    cert = certificate("m", values, np.zeros(100, bool))
    assert (cert.order, cert.bound) == (100, 100.0)
    assert cert.lower_bound >= 0.95
    values = np.random.default_rng(0).random(1000)
    cert = certificate("m", values, np.zeros(1000, bool))
    r = cert.order
    assert binomial_tail(r, 1000, 0.95) <= 0.01 < binomial_tail(r - 1, 1000, 0.95)
    assert cert.bound == np.sort(values)[r - 1]
    assert certificate("m", values[:89], np.zeros(89, bool)).bound is None  # 0.95^89 > 0.01
    assert certificate("m", values[:90], np.zeros(90, bool)).order == 90
    diverged = np.zeros(100, bool)
    diverged[3] = True  # a diverged run is +inf: the 100th value is it
    assert certificate("m", np.arange(100.0), diverged).bound is None
    low, high = bootstrap_interval(values, "mean", seed=1)
    assert low < values.mean() < high and high - low < 0.05
