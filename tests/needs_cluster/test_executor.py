"""The executors themselves: a LocalCluster's workers get NUMBA_NUM_THREADS (their share of
the cores) before numba loads, and results come back as tasks complete."""

import os

from syntrack.campaign import executor


def _threads(_item):
    import numba

    return os.environ.get("NUMBA_NUM_THREADS"), numba.config.NUMBA_NUM_THREADS


def test_local_workers_have_their_share_of_the_cores_as_numba_threads():
    expected = executor.worker_threads(2)
    with executor.Dask(workers=2) as ex:
        assert ex.workers == 2
        got = dict(ex.run(_threads, range(4)))
    assert sorted(got) == [0, 1, 2, 3]
    assert set(got.values()) == {(str(expected), expected)}


def test_worker_threads_share_the_cores():
    assert executor.worker_threads(2, cores=16) == 8
    assert executor.worker_threads(7, cores=2) == 1
    assert executor.worker_threads(3, cores=8) == 2
