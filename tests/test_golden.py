"""Results stay bit-identical: the pinned hashes of tests/golden.py (MuJoCo's cases are in
tests/needs_mujoco/test_golden_mujoco.py)."""

import pytest

from golden import CASES, EXPECTED, MUJOCO_CASES, hashes


@pytest.mark.parametrize("case", [c for c in CASES if c not in MUJOCO_CASES])
def test_results_are_bit_identical_to_the_pinned_ones(case):
    assert hashes(case) == EXPECTED[case]
