"""Monte Carlo's packing without an object per run: numpy's seeding for many seeds at once
(seed_sequence), the sampled values drawn together, and the sampled columns packed straight
into the batch's arrays (montecarlo.pack_runs), each equal bit for bit to the per-run path."""

import numpy as np
import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack import seed_sequence as ss
from syntrack.errors import UserError
from syntrack.montecarlo import study as mc_study
from syntrack.montecarlo.sampling import nominal_value
from syntrack.pcg64 import SPAWN_KEYS, pcg64_state
from syntrack.robot import FRICTION_FIELDS, N_ROBOT_PARAMS, RobotParams, pack_columns

# seeds of every word length numpy's SeedSequence sees (1 to 4 words), and 0
SEEDS = [0, 1, 7, 2**32 - 1, 2**32, 2**63 - 1, 2**64, 2**96 + 3, 2**127 + 11,
         *np.random.default_rng(0).integers(0, 2**63, 40).tolist()]
KINEMATIC = ["plant=kinematic", "controller.kind=kinematic",
             "disturbance.torque_noise.enabled=false"]


def setup_of(overrides=()):
    s, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1", *overrides])
    return s, sc.Setup.of(s, label)


def test_pcg64_states_are_numpys_for_every_stream():
    for stream, key in enumerate(SPAWN_KEYS):
        got = ss.pcg64_states(SEEDS, key)
        want = np.stack([pcg64_state(s, stream) for s in SEEDS])
        assert (got == want).all()


def test_generate_state_is_seed_sequences_for_entropies_of_every_length():
    rng = np.random.default_rng(1)
    entropies = [rng.integers(0, 2**32, length).tolist() for length in range(1, 8)
                 for _ in range(3)]
    got = ss.generate_states(entropies, 6)
    for words, row in zip(entropies, got, strict=True):
        seq = np.random.SeedSequence(np.array(words, dtype=np.uint32))
        assert (row == seq.generate_state(6, np.uint32)).all()


def test_run_seeds_and_first_draws_are_numpys():
    for master in (0, 3, 2**40 + 1, 2**63 - 1):
        runs = [0, 1, 2, 999, 2**32 + 5]
        assert mc.run_seeds(master, runs) == [mc.run_seed(master, i) for i in runs]
    draws = ss.first_doubles(ss.pcg64_states(SEEDS[:10], 1), 3)
    for seed, row in zip(SEEDS[:10], draws, strict=True):
        g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(1,))))
        assert row.tolist() == [g.random() for _ in range(3)]


def test_sampled_rows_are_sample_values():
    s, _ = setup_of()
    seeds = mc.run_seeds(4, range(50))
    uniform = [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", s),
               mc.parse_variation("initial.x_m=uniform:-1e-3,2.5", s)]
    mixed = [*uniform, mc.parse_variation("controller.k_x=normal:10%", s)]
    for variations in ([], uniform, mixed):
        assert mc.sampled_rows(seeds, variations) == [mc.sample_values(seed, variations)
                                                      for seed in seeds]


def test_pack_columns_is_pack_of_each_robot():
    robot = RobotParams()
    rng = np.random.default_rng(2)
    columns = {name: rng.uniform(0.5, 1.5, 200) * getattr(robot, name)
               for name in ("mass_kg", "com_offset_m", "wheel_radius_m", "half_track_m",
                            "chassis_inertia_kgm2")}
    want = np.stack([RobotParams(**{**robot.to_dict(),
                                    **{k: float(v[i]) for k, v in columns.items()}}).pack()
                     for i in range(200)])
    assert (pack_columns(robot, columns) == want).all()


def _spec(s, key):
    nominal = nominal_value(s, key)
    if nominal != 0.0:
        return f"{key}=uniform:-20%,+20%"
    # a zero nominal: around it, or above it for the wheel friction (>= 0)
    return f"{key}=uniform:0,0.3" if key.endswith(FRICTION_FIELDS) else f"{key}=uniform:-0.3,0.3"


@pytest.mark.parametrize("overrides", [(), KINEMATIC], ids=["paper-eight", "kinematic"])
def test_packed_rows_equal_the_per_run_objects_for_every_variable_key(overrides):
    """For each key --vary accepts: the arrays pack_runs gives equal what the per-run objects
    pack to; a key it leaves to the per-run path gives None."""
    s, setup = setup_of(overrides)
    seeds = mc.run_seeds(0, range(64))
    per_run_only = []
    for key in mc.variable_keys(s):
        variations = [mc.parse_variation(_spec(s, key), s)]
        values = mc.sampled_rows(seeds, variations)
        packed = mc.pack_runs(setup, variations, values)
        if packed is None:
            per_run_only.append(key)
            continue
        options, first_bad = packed
        assert first_bad is None
        parts = [mc.run_components(setup, variations, v) for v in values]
        want = {"plant_rows": np.stack([p.pack() for _, p, _, _ in parts]),
                "noise_rows": np.stack([d.pack() for _, _, d, _ in parts]),
                "initial_state": np.array([i for _, _, _, i in parts])}
        assert set(options) <= set(want), key
        assert options, key
        for name, rows in options.items():
            assert (rows == want[name]).all(), (key, name)
        assert all(c is setup.controller for c, _, _, _ in parts)  # nothing else changed
    assert all(k.startswith("controller.") or (overrides and k.startswith("robot."))
               for k in per_run_only), per_run_only


def test_a_study_is_the_same_packed_or_per_run(monkeypatch):
    """Whole rows, packed path against the per-run path (pack_runs switched off), for a mix
    of keys; and the same one-line error for a sample that breaks a rule."""
    s, setup = setup_of()
    variations = [mc.parse_variation(text, s) for text in (
        "robot.mass_kg=uniform:-20%,+20%", "robot.half_track_m=normal:5%",
        "disturbance.torque_noise.half_width=uniform:0,3", "initial.theta_rad=uniform:-1,1")]
    bad = [mc.parse_variation("robot.wheel_mass_kg=uniform:0.1,20", s)]

    def rows_and_error():
        rows = mc.chunk_values(setup, variations, 5, 0, 24)
        with pytest.raises(UserError) as error:
            mc.chunk_values(setup, bad, 5, 0, 24)
        return rows, str(error.value)

    packed = rows_and_error()
    monkeypatch.setattr(mc_study, "pack_runs", lambda *args: None)
    per_run = rows_and_error()
    assert packed[1] == per_run[1] and "leaving no chassis mass" in packed[1]
    assert repr(packed[0]) == repr(per_run[0])


def test_packed_rows_of_the_wrong_shape_are_refused():
    _, setup = setup_of()
    with pytest.raises(UserError, match=rf"plant_rows: expected shape \(3, {N_ROBOT_PARAMS}\)"):
        setup.simulate_batch(record=False, seed=[0, 1, 2], plant_rows=np.zeros((2, 7)))
    with pytest.raises(UserError, match="noise_rows: only for compiled plants"):
        setup.simulate_batch(record=False, seed=[0], noise_rows=np.zeros((1, 4)),
                             controller_impl="c-double")
