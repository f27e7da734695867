"""MuJoCo's built-in scenarios stay bit-identical (tests/golden.py), also on a generic CPU path."""

import pytest

from golden import EXPECTED, MUJOCO_CASES, generic_cpu, hashes, hashes_elsewhere


@pytest.mark.parametrize("case", sorted(MUJOCO_CASES))
def test_mujoco_results_are_bit_identical_to_the_pinned_ones(case, mujoco):
    assert hashes(case) == EXPECTED[case]


def test_mujoco_cases_are_the_same_with_numpy_at_its_baseline_and_numba_generic(mujoco,
                                                                                tmp_path):
    """As tests/test_cpu_paths.py's golden check, for the MuJoCo plant."""
    found = hashes_elsewhere(generic_cpu(tmp_path), "--mujoco-only")
    assert found == {case: EXPECTED[case] for case in MUJOCO_CASES}
