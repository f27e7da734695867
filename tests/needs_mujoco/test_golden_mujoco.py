"""MuJoCo's built-in scenarios stay bit-identical (tests/golden.py)."""

import pytest

from golden import EXPECTED, MUJOCO_CASES, hashes


@pytest.mark.parametrize("case", sorted(MUJOCO_CASES))
def test_mujoco_results_are_bit_identical_to_the_pinned_ones(case, mujoco):
    assert hashes(case) == EXPECTED[case]
