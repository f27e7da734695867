"""Figures, written as PNG files: one run's (`save_figures`, run_figures.py and motion.py), a
comparison's (`save_comparison_figures`, comparison.py), a Monte Carlo study's
(`save_distribution_figures`, distributions.py) and a tune's (convergence.py).

matplotlib is imported only when figures are made, and only its object-oriented API is used
(style.py): importing this package costs nothing.
"""

from __future__ import annotations

from syntrack.plotting.comparison import save_comparison_figures
from syntrack.plotting.distributions import DISTRIBUTION_METRICS, save_distribution_figures
from syntrack.plotting.motion import Wheels, wheel_speeds_rad_s, wheels_of
from syntrack.plotting.run_figures import FIGURE_NAMES, save_figures
from syntrack.plotting.style import DPI, LYAPUNOV_FLOOR

__all__ = ["DISTRIBUTION_METRICS", "DPI", "FIGURE_NAMES", "LYAPUNOV_FLOOR", "Wheels",
           "save_comparison_figures", "save_distribution_figures", "save_figures",
           "wheel_speeds_rad_s", "wheels_of"]
