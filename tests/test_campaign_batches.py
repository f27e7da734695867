"""campaign.batches without Dask: a batch cut into slices of robots, each simulated on its own
(in this process), and put back together is the whole batch bit for bit, for a tune's
generation (per-robot gains, plants, noise, initial states) and a compare's seeds."""

import dataclasses

import numpy as np
import pytest

from syntrack import scenario as sc
from syntrack.campaign import batches, executor
from syntrack.tuning.generation import draw_runs, simulate_candidates

SHORT = ["duration_s=2", "metrics.steady_from_s=1"]


def assert_same_batch(a, b) -> None:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "log":
            assert x is None and y is None
        elif f.name == "transcendentals":  # (N,) str: what each robot computed with
            assert np.array_equal(x, y), f.name
        else:
            assert np.array_equal(x, y, equal_nan=True), f.name
            assert np.asarray(x).dtype == np.asarray(y).dtype, f.name


def test_a_generation_in_slices_is_the_whole_batch():
    from syntrack import montecarlo as mc

    scenario, label = sc.load("paper-eight", SHORT)
    setup = sc.Setup.of(scenario, label)
    v = [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", scenario)]
    runs = draw_runs(setup, v, 5, 0, 20)
    candidates = [{"k_x": 1.0 + 0.5 * c} for c in range(3)]  # 60 robots: 4 slices of 16
    whole = simulate_candidates(setup, runs, candidates)
    on = batches.OnExecutor(setup, executor.InProcess(), "a test")
    assert on.n_steps == setup.n_steps  # everything but metrics-only batches is the Setup's
    assert batches.slice_robots(60, setup.n_steps, 1) == 16
    assert_same_batch(simulate_candidates(on, runs, candidates), whole)


def test_several_batches_in_slices_are_each_whole_and_in_order():
    scenario, label = sc.load("paper-eight", SHORT)
    setups = [sc.Setup.of(scenario, label),
              sc.Setup.of(sc.load("paper-eight", [*SHORT, "controller.k_x=2.5"])[0], label)]
    changes = [{"seed": list(range(100, 140))}, {"seed": list(range(7, 30))}]
    got = batches.simulate(executor.InProcess(), setups, changes)
    for setup, c, batch in zip(setups, changes, got, strict=True):
        assert_same_batch(batch, setup.simulate_batch(record=False, **c))


def test_per_robot_changes_are_cut_and_shared_ones_kept():
    noise = object()
    changes = {"seed": [1, 2, 3, 4], "initial_state": np.arange(20.0).reshape(4, 5),
               "torque_noise": noise, "dt_s": 0.005}
    assert batches.robots_of(changes) == 4
    part = batches.cut(changes, 1, 3)
    assert part["seed"] == [2, 3] and part["initial_state"].tolist() == [
        list(range(5, 10)), list(range(10, 15))]
    assert part["torque_noise"] is noise and part["dt_s"] == 0.005
    assert batches.robots_of({"initial_state": (0.0, 0.0, 0.0, 0.0, 0.0)}) is None
    with pytest.raises(ValueError, match="different lengths"):
        batches.robots_of({"seed": [1, 2], "controller": [object()] * 3})
