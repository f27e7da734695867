"""Angles [rad]: wrapping to (-pi, pi]. Ground floor: the plant side (sensors) and the
controller side (the pose error) both wrap headings, and neither imports the other."""

from __future__ import annotations

import math

from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def wrap_angle(a):
    """a wrapped to (-pi, pi]."""
    w = a - TWO_PI * math.floor((a + math.pi) / TWO_PI)  # in [-pi, pi)
    return math.pi if w == -math.pi else w
