"""Software in the loop on MuJoCo: the C library (double build) as the controller of the
mujoco-square scenario gives the numba controller's run, bit for bit (deploy/sil.py)."""

import numpy as np

from syntrack import scenario as sc
from syntrack.scenario import Setup


def test_c_double_on_mujoco_is_the_numba_run(mujoco):
    runs = {}
    for impl in ("numba", "c-double"):
        s, label = sc.load("mujoco-square", [f"controller_impl={impl}", "duration_s=3",
                                             "metrics.steady_from_s=1"])
        runs[impl] = Setup.of(s, label).simulate_batch(record=True)
    assert runs["numba"].n_valid[0] == 601
    np.testing.assert_array_equal(runs["c-double"].log, runs["numba"].log)
    np.testing.assert_array_equal(runs["c-double"].acc, runs["numba"].acc)
