"""Each random source of a robot draws from its own stream: turning sensor noise on leaves the
torque noise exactly as it was, and the torque noise is still numpy's PCG64(seed)."""

from __future__ import annotations

import numpy as np
import pytest

from syntrack.controllers import CascadeSynergetic
from syntrack.disturbances import TorqueNoise
from syntrack.models import DynamicPlant
from syntrack.pcg64 import (
    N_STREAMS,
    SAMPLING_SPAWN_KEY,
    SPAWN_KEYS,
    STREAM_SENSORS,
    STREAM_TORQUE_NOISE,
    pcg64_streams,
)
from syntrack.sensors import Sensors
from syntrack.simulate import simulate, simulate_batch
from syntrack.trajectories import FigureEight

NOISY_SENSORS = Sensors(source="estimate", encoder_ticks_per_rev=4096, encoder_noise_ticks=2.0,
                        pose_noise_m=0.02, pose_noise_rad=0.01, pose_period_s=0.1, pose_gain=0.5)
N_STEPS = 400  # 2 s at dt 0.005


def _run(sensors: Sensors, seed: int = 3, noise: TorqueNoise | None = None):
    return simulate(FigureEight(), CascadeSynergetic(), DynamicPlant(),
                    initial_state=(0.0, 2.0, 0.0), torque_noise=noise or TorqueNoise(),
                    sensors=sensors, seed=seed, duration_s=N_STEPS * 0.005)


def _numpy_torque_noise(seed: int, n: int, noise: TorqueNoise) -> np.ndarray:
    gen = np.random.Generator(np.random.PCG64(seed))
    w = noise.half_width
    out = np.empty((n, 2))
    for k in range(n):
        out[k, 0] = gen.uniform(noise.force_mean_N - w, noise.force_mean_N + w)
        out[k, 1] = gen.uniform(noise.torque_mean_Nm - w, noise.torque_mean_Nm + w)
    return out


def test_sensor_noise_leaves_the_torque_noise_sequence_unchanged():
    clean, noisy = _run(Sensors()), _run(NOISY_SENSORS)
    assert not np.array_equal(noisy.x_est_m, noisy.x_m)  # the sensors did draw noise
    np.testing.assert_array_equal(noisy.d1_N, clean.d1_N)
    np.testing.assert_array_equal(noisy.d2_Nm, clean.d2_Nm)


@pytest.mark.parametrize("sensors", [Sensors(), NOISY_SENSORS], ids=["true-state", "noisy"])
def test_torque_noise_is_numpys_pcg64_of_the_seed(sensors):
    noise = TorqueNoise(force_mean_N=-0.5, torque_mean_Nm=0.25, half_width=3.0)
    run = _run(sensors, seed=11, noise=noise)
    want = _numpy_torque_noise(11, N_STEPS, noise)  # the last sample holds no noise
    np.testing.assert_array_equal(run.d1_N[:-1], want[:, 0])
    np.testing.assert_array_equal(run.d2_Nm[:-1], want[:, 1])


def test_the_sensor_stream_is_a_child_of_the_seed():
    for seed in (0, 5, 2**63 + 1):
        st = pcg64_streams(seed)
        assert st.shape == (N_STREAMS, 4) and st.dtype == np.uint64
        for row, bits in ((STREAM_TORQUE_NOISE, np.random.PCG64(seed)),
                          (STREAM_SENSORS, np.random.PCG64(np.random.SeedSequence(
                              seed, spawn_key=(SPAWN_KEYS[STREAM_SENSORS],))))):
            ref = bits.state["state"]
            assert (int(st[row, 0]) << 64) | int(st[row, 1]) == ref["state"]
            assert (int(st[row, 2]) << 64) | int(st[row, 3]) == ref["inc"]


def test_sensor_noise_is_reproducible_and_seeded():
    a, b, c = _run(NOISY_SENSORS, seed=4), _run(NOISY_SENSORS, seed=4), _run(NOISY_SENSORS, 5)
    np.testing.assert_array_equal(a.x_est_m, b.x_est_m)
    assert not np.array_equal(a.x_est_m, c.x_est_m)


def test_torque_noise_off_leaves_the_sensor_noise_draws_unchanged():
    """Noise of zero width and mean draws from its stream but changes nothing: the sensors,
    drawing from theirs, must give the same estimate as with the noise off."""
    quiet = TorqueNoise(enabled=False)
    runs = [simulate_batch(FigureEight(), CascadeSynergetic(), DynamicPlant(),
                           initial_state=(0.0, 2.0, 0.0), torque_noise=noise,
                           sensors=NOISY_SENSORS, seed=8, duration_s=0.5).run(0)
            for noise in (quiet, TorqueNoise(half_width=0.0, force_mean_N=0.0,
                                             torque_mean_Nm=0.0))]
    np.testing.assert_array_equal(runs[0].x_est_m, runs[1].x_est_m)
    np.testing.assert_array_equal(runs[0].x_m, runs[1].x_m)


def test_monte_carlo_sampling_has_a_stream_of_its_own():
    """The values a study samples for a run are not the bits of that run's sensor noise (or
    torque noise): each source is seeded from its own spawn key."""
    for seed in (0, 7, 2**62 + 5):
        sampling = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(SAMPLING_SPAWN_KEY,)))
        s = sampling.state["state"]
        mask = (1 << 64) - 1
        words = np.array([s["state"] >> 64, s["state"] & mask, s["inc"] >> 64, s["inc"] & mask],
                         dtype=np.uint64)
        for row in pcg64_streams(seed):
            assert not np.array_equal(row, words)
