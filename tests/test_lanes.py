"""The SIMD lane loop (lanes.py) against the scalar loop: libm bit for bit, poly within the
bounds of issue 16 (1e-12 relative on every metric, 1e-9 m on the trajectory over 100 s);
batch = single in either; divergences and partial blocks; what it covers; what "auto" (the
default) picks."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from syntrack import lanes, scenario
from syntrack.errors import UserError
from syntrack.metrics import WINDOWS, window_metrics
from syntrack.results import LOG_THETA, LOG_X, LOG_Y


def _setup(*overrides):
    """paper-eight with libm (the reference) unless an override says otherwise."""
    return scenario.Setup.of(*scenario.load("paper-eight",
                                            ["transcendentals=libm", *overrides]))


@pytest.fixture
def scalar_loop(monkeypatch):
    """Within it, simulate_batch runs every batch in the scalar loop."""
    def run(setup, **options):
        with monkeypatch.context() as m:
            m.setattr(lanes, "covers", lambda *args, **kwargs: False)
            return setup.simulate_batch(**options)
    return run


def _same(a, b):
    for name in ("acc", "recovery_s", "n_valid", "cause", "diverged_at_s"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    if a.log is not None:
        assert np.array_equal(a.log, b.log, equal_nan=True)


def test_libm_lanes_are_the_scalar_loop_bit_for_bit(scalar_loop):
    """37 robots: a full block of 32 and a partial one; masses varied, seeds varied."""
    setup = _setup("duration_s=12", "metrics.steady_from_s=4")
    masses = np.linspace(22.0, 32.0, 37)
    robots = [dataclasses.replace(setup.plant.robot, mass_kg=float(m)) for m in masses]
    plants = [dataclasses.replace(setup.plant, robot=r) for r in robots]
    options = dict(record=False, seed=list(range(37)), plant=plants)
    _same(setup.simulate_batch(**options), scalar_loop(setup, **options))


def test_a_diverging_robot_stops_alone_as_in_the_scalar_loop(scalar_loop):
    setup = _setup("duration_s=12", "metrics.steady_from_s=4")
    bad = dataclasses.replace(setup.controller, k_theta=1e-9)  # omega_c explodes
    controllers = [setup.controller, bad, setup.controller, bad, setup.controller]
    options = dict(record=False, seed=[1, 2, 3, 4, 5], controller=controllers)
    got = setup.simulate_batch(**options)
    _same(got, scalar_loop(setup, **options))
    assert (got.cause[[1, 3]] != 0).all() and (got.cause[[0, 2, 4]] == 0).all()


@pytest.fixture(scope="module")
def runs_100_s():
    setup = _setup()  # paper-eight with its disturbances, 100 s
    return (setup, setup.simulate_batch(record=True, seed=[0, 1, 2]),
            setup.simulate_batch(record=True, seed=[0, 1, 2], transcendentals="poly"))


def test_poly_is_within_the_bounds_of_libm_over_100_s(runs_100_s):
    """Issue 16's constraint, measured: the largest differences are in docs/architecture.md."""
    _, libm, poly = runs_100_s
    assert (libm.cause == 0).all() and (poly.cause == 0).all()
    for i in range(3):
        a, b = libm.log[i], poly.log[i]
        for w in WINDOWS:
            ma, mb = window_metrics(libm.acc[i, WINDOWS.index(w)]), window_metrics(
                poly.acc[i, WINDOWS.index(w)])
            for name, value in ma.items():
                assert abs(mb[name] - value) <= 1e-12 * abs(value), (w, name)
        assert np.array_equal(libm.recovery_s[i], poly.recovery_s[i], equal_nan=True)
        dist = np.hypot(a[:, LOG_X] - b[:, LOG_X], a[:, LOG_Y] - b[:, LOG_Y])
        assert dist.max() <= 1e-9
        assert np.abs(a[:, LOG_THETA] - b[:, LOG_THETA]).max() <= 1e-9
    assert not np.array_equal(libm.log, poly.log)  # the polynomials did run


def test_poly_batch_is_the_single_run_bit_for_bit(runs_100_s):
    setup, _, poly = runs_100_s
    alone = setup.simulate_batch(record=True, seed=[1], transcendentals="poly")
    assert np.array_equal(alone.log[0], poly.log[1], equal_nan=True)
    assert np.array_equal(alone.acc[0], poly.acc[1])
    unrecorded = setup.simulate_batch(record=False, seed=[0, 1, 2], transcendentals="poly")
    assert np.array_equal(unrecorded.acc, poly.acc)


@pytest.mark.parametrize("override", [
    "sensor.delay_steps=2", "integrator=\"euler\"", "controller.kind=\"cascade-pi\"",
    "controller.derivative=\"finite-difference\"",
])
def test_what_it_does_not_cover_runs_in_the_scalar_loop(monkeypatch, override):
    def refuse(*args):
        raise AssertionError("the lane loop ran")
    monkeypatch.setattr(lanes, "simulate_lanes", refuse)
    setup = _setup("duration_s=2", "metrics.steady_from_s=1", override)
    result = setup.simulate_batch(record=False, seed=[0, 1])
    assert (result.cause == 0).all()
    with pytest.raises(UserError, match='transcendentals: "poly" runs only in the SIMD lane'):
        setup.simulate_batch(record=False, seed=[0, 1], transcendentals="poly")


def test_poly_where_the_lanes_do_not_run_is_one_line_exit_2(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "syntrack", "run", "paper-eight", "--set", "duration_s=2",
         "--set", "metrics.steady_from_s=1", "--set", "transcendentals=poly", "--set",
         "controller.kind=cascade-pi", "--no-plots", "--quiet", "--out", str(tmp_path / "o")],
        capture_output=True, text=True)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1
    assert "transcendentals" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "o").exists()


def test_auto_is_poly_where_the_lanes_run_and_libm_elsewhere():
    assert scenario.load("paper-eight")[0].transcendentals == "auto"  # the default
    short = ("duration_s=2", "metrics.steady_from_s=1")
    for override, used in (("transcendentals=auto", "poly"),
                           ("controller.kind=cascade-pi", "libm"),
                           ("sensor.delay_steps=1", "libm"), ("integrator=euler", "libm")):
        setup = scenario.Setup.of(*scenario.load("paper-eight", [*short, override]))
        auto = setup.simulate_batch(record=True, seed=[0, 1])
        same = setup.simulate_batch(record=True, seed=[0, 1], transcendentals=used)
        assert list(auto.transcendentals) == list(same.transcendentals) == [used] * 2, override
        _same(auto, same)
        assert setup.simulate().transcendentals == used  # a single run says it too


@pytest.mark.parametrize("asked, used", [("auto", "poly"), ("libm", "libm")])
def test_run_writes_what_it_computed_with_into_metrics_json(tmp_path, asked, used):
    import json

    from syntrack.cli import main
    out = tmp_path / asked
    assert main(["run", "paper-eight", "--set", "duration_s=2", "--set",
                 "metrics.steady_from_s=1", "--set", f"transcendentals={asked}", "--no-plots",
                 "--quiet", "--out", str(out)]) == 0
    assert json.loads((out / "metrics.json").read_text())["transcendentals"] == used
    assert f'transcendentals = "{asked}"' in (out / "scenario.toml").read_text()


@pytest.mark.parametrize("override, used", [
    ("transcendentals=auto", "poly"), ("transcendentals=libm", "libm"),
    ("controller.kind=cascade-pi", "libm"), ("controller_impl=c-double", "libm"),
    ("actuator.max_wheel_speed_rad_s=30", "libm"), ("shaping.enabled=true", "libm"),
])
def test_setup_knows_what_its_runs_use_before_they_run(override, used):
    setup = scenario.Setup.of(*scenario.load("paper-eight", [override]))
    assert setup.transcendentals_used() == used
    batch = setup.simulate_batch(record=False, seed=[0, 1], duration_s=0.1, steady_from_s=0.0)
    assert list(batch.transcendentals) == [used] * 2


def test_compare_refuses_poly_before_any_controller_runs(monkeypatch):
    from syntrack import compare
    from syntrack.scenario import components

    def ran(*args, **kwargs):
        raise AssertionError("a controller ran")
    monkeypatch.setattr(components, "simulate_batch", ran)
    s, label = scenario.load("paper-eight", ["transcendentals=poly"])
    with pytest.raises(UserError, match='cascade-pi.*transcendentals: "poly" runs only'):
        compare.run_comparison(s, label, ["cascade-synergetic", "cascade-pi"], 2)


def test_each_robot_computes_with_its_own_transcendentals_whatever_its_batch():
    """auto in a batch that mixes robots the lanes can run with others (a delay): each group
    runs apart, so a robot's result is the one it has alone, or in a batch of its own kind."""
    setup = _setup("duration_s=2", "metrics.steady_from_s=1", "transcendentals=auto")
    delayed = dataclasses.replace(setup.sensors, delay_steps=1)
    sensors = [setup.sensors, delayed, setup.sensors, delayed, delayed]
    mixed = setup.simulate_batch(record=True, seed=[0, 1, 2, 3, 4], sensors=sensors)
    assert list(mixed.transcendentals) == ["poly", "libm", "poly", "libm", "libm"]
    for i in range(5):
        alone = setup.simulate_batch(record=True, seed=[i], sensors=[sensors[i]])
        assert alone.transcendentals[0] == mixed.transcendentals[i]
        assert np.array_equal(alone.log[0], mixed.log[i], equal_nan=True)
        for name in ("acc", "recovery_s", "n_valid", "cause", "diverged_at_s"):
            assert np.array_equal(getattr(alone, name)[0], getattr(mixed, name)[i],
                                  equal_nan=True), name
        assert mixed.run(i).transcendentals == alone.run(0).transcendentals
