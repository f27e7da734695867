"""The route table (batch_routes.ROUTES): a row per back-end and one for the mixed batch's
split, each chosen for the batches that should take it, and transcendentals_used reading the
same table as simulate_batch. Nothing here runs a simulation."""

from __future__ import annotations

import pytest

from syntrack import lanes
from syntrack.batch_routes import (
    ROUTES,
    computed_with,
    facts_of,
    route_of,
    simulate_routed,
    transcendentals_used,
)
from syntrack.controllers import CascadePI, CascadeSynergetic
from syntrack.errors import UserError
from syntrack.models import DynamicPlant
from syntrack.mujoco_plant import MuJoCoPlant
from syntrack.packed_batch import pack_batch
from syntrack.sensors import Sensors

ANALYTIC, FINITE = CascadeSynergetic(), CascadeSynergetic(derivative="finite-difference")


def packed(controller=ANALYTIC, plant=None, **options):
    """pack_batch with simulate_batch's defaults, for a short run."""
    kw = dict(initial_state=(0.0, 0.0, 0.0), torque_noise=None, slips=None, seed=0,
              duration_s=1.0, dt_s=0.005, integrator="rk4", record=False, steady_from_s=0.0,
              recovery_threshold_m=0.05, actuator=None, sensors=None, controller_impl="numba",
              plant_rows=None, noise_rows=None, transcendentals="auto")
    kw.update(options)
    return pack_batch(controller, DynamicPlant() if plant is None else plant, **kw)


def route_name(batch) -> str:
    return route_of(facts_of(batch)).name


def test_a_row_per_back_end_and_one_for_the_split():
    assert [r.name for r in ROUTES] == ["python-controller", "c-library", "episodes", "split",
                                        "lanes", "scalar"]
    assert len({r.run for r in ROUTES}) == len(ROUTES)
    assert all(r.why for r in ROUTES)
    assert [r.name for r in ROUTES if r.poly] == ["lanes"]  # poly_trig runs in the lanes alone


@pytest.mark.parametrize("batch, name", [
    (dict(controller_impl="c-double"), "c-library"),
    (dict(controller_impl="c-float", plant=MuJoCoPlant()), "c-library"),  # C before stepped
    (dict(plant=MuJoCoPlant()), "episodes"),
    (dict(controller=[ANALYTIC, FINITE]), "split"),
    (dict(controller=ANALYTIC, sensors=[Sensors(), Sensors(delay_steps=2)]), "split"),
    (dict(controller=[ANALYTIC, ANALYTIC], seed=[1, 2]), "lanes"),
    (dict(controller=ANALYTIC, transcendentals="libm"), "lanes"),
    (dict(controller=[ANALYTIC, FINITE], transcendentals="libm"), "scalar"),  # no split
    (dict(controller=[ANALYTIC, FINITE], transcendentals="poly"), "scalar"),
    (dict(controller=FINITE), "scalar"),
    (dict(controller=CascadePI()), "scalar"),
    (dict(integrator="euler"), "scalar"),
], ids=lambda v: v if isinstance(v, str) else None)
def test_each_batch_takes_its_route(batch, name):
    assert route_name(packed(**batch)) == name


def test_the_split_groups_take_the_lanes_and_the_scalar_loop():
    batch = packed(controller=[FINITE, ANALYTIC, FINITE, ANALYTIC], seed=[1, 2, 3, 4])
    in_lanes = facts_of(batch).robots_in_lanes()
    assert in_lanes.tolist() == [False, True, False, True]
    assert route_name(batch.robots([1, 3])) == "lanes"
    assert route_name(batch.robots([0, 2])) == "scalar"
    assert (batch.robots([0, 2]).rng == batch.rng[[0, 2]]).all()


def test_the_lanes_row_reads_lanes_covers(monkeypatch):
    monkeypatch.setattr(lanes, "covers", lambda *args, **kwargs: False)
    assert route_name(packed()) == "scalar"


def test_what_a_batch_computes_with_comes_from_its_route():
    lanes_row, scalar_row = (next(r for r in ROUTES if r.name == n) for n in ("lanes", "scalar"))
    assert [computed_with(lanes_row, a) for a in ("auto", "libm", "poly")] == [
        "poly", "libm", "poly"]
    assert [computed_with(scalar_row, a) for a in ("auto", "libm")] == ["libm", "libm"]
    with pytest.raises(UserError, match='^transcendentals: "poly" runs only in the SIMD lane'):
        computed_with(scalar_row, "poly")


@pytest.mark.parametrize("controller, options, used", [
    (ANALYTIC, {}, "poly"),
    (ANALYTIC, dict(controller_impl="c-double"), "libm"),
    (ANALYTIC, dict(integrator="euler"), "libm"),
    (ANALYTIC, dict(sensors=Sensors(delay_steps=1)), "libm"),
    (FINITE, {}, "libm"),
])
def test_transcendentals_used_reads_the_same_table(controller, options, used):
    assert transcendentals_used("auto", controller, DynamicPlant(), **options) == used
    assert transcendentals_used("libm", controller, DynamicPlant(), **options) == "libm"
    batch = packed(controller, **options)
    assert computed_with(route_of(facts_of(batch)), "auto") == used


def test_poly_where_the_lanes_do_not_run_is_refused_before_running():
    with pytest.raises(UserError, match='^transcendentals: "poly" runs only'):
        transcendentals_used("poly", FINITE, DynamicPlant())
    with pytest.raises(UserError, match='^transcendentals: "poly" runs only'):
        simulate_routed(None, packed([ANALYTIC, FINITE], transcendentals="poly"))
