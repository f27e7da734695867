"""pycma in its child process (tuning/cma_process.py): its numpy held to fixed kernels, so its
candidates do not depend on the CPU's BLAS kernels, and it answers exactly what pycma would."""


import numpy as np
import pytest

from golden import other_openblas_kernels
from syntrack.tuning.cma_process import CMAProcess, CMAProcessError

OPTIONS = {"bounds": [0.0, 1.0], "maxiter": 10, "verbose": -9, "verb_log": 0, "verb_disp": 0,
           "popsize": 8}


def _candidates(numpy_env=None, generations: int = 4) -> np.ndarray:
    """Every candidate of `generations` generations on a fixed quadratic, shape (8 g, 5)."""
    with CMAProcess([0.5] * 5, 0.2, OPTIONS, 1, 4, numpy_env=numpy_env) as es:
        asked = []
        for _ in range(generations):
            xs = es.ask()
            asked.append(np.array(xs))
            es.tell(xs, [float(np.sum((x - 0.3) * (x - 0.3))) for x in xs])
        return np.concatenate(asked)


def test_the_child_is_held_to_the_same_kernels_whatever_this_process_has():
    """The positive control first: with OpenBLAS free to pick its kernels, two kernel sets give
    other candidates (their last bits); the child's own environment gives one answer, the
    Prescott kernels' with numpy's dispatch off."""
    prescott = _candidates({"OPENBLAS_CORETYPE": "Prescott"})
    other = _candidates({"OPENBLAS_CORETYPE": other_openblas_kernels()})
    if np.array_equal(prescott, other):
        pytest.skip("this CPU's other OpenBLAS kernels give the same bits here")
    assert np.array_equal(_candidates(), prescott)


def test_the_child_answers_as_pycma_in_this_process():
    """Same seed, same stream, same pycma: the child's candidates are this process's pycma's
    when both run the same kernels (a positive check of the messages' exact round trip)."""
    import cma

    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(1, spawn_key=(4,))))
    es = cma.CMAEvolutionStrategy([0.5] * 5, 0.2, {**OPTIONS, "seed": np.nan,
                                                  "randn": lambda *s: rng.standard_normal(s)})
    here = []
    for _ in range(2):
        xs = es.ask()
        here.append(np.array(xs))
        es.tell(xs, [float(np.sum((x - 0.3) * (x - 0.3))) for x in xs])
    child = _candidates(numpy_env={}, generations=2)  # this process's own kernels
    assert np.array_equal(child, np.concatenate(here))


def test_a_child_that_cannot_start_says_why():
    with pytest.raises(CMAProcessError, match="pycma's process ended"):
        CMAProcess([0.5], 0.2, {"no_such_option_at_all": 1}, 1, 4)
