"""Figures of one run: four valid PNGs, diverged runs labelled, non-finite signals refused."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from syntrack.controllers import CascadeSynergetic
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.models import DynamicPlant
from syntrack.plotting import DPI, FIGURE_NAMES, _heading, save_figures
from syntrack.results import SIGNALS, RunMetrics, RunResult
from syntrack.simulate import simulate
from syntrack.trajectories import FigureEight

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def result() -> RunResult:
    return simulate(
        FigureEight(),
        CascadeSynergetic(),
        DynamicPlant(),
        initial_state=(0.0, 2.0, 0.0),
        torque_noise=TorqueNoise(),
        slips=Slips(),
        seed=1,
        duration_s=20.0,
    )


def _png_size(path) -> tuple[int, int]:
    """(width, height) [px] from the IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_writes_four_valid_pngs(result, tmp_path):
    import matplotlib.image

    assert not result.diverged
    assert len(result.slip_times_s) == 2  # slips at 4 s and 12 s within 20 s
    paths = save_figures(result, tmp_path / "figs", title="figure-eight test")
    assert [p.name for p in paths] == list(FIGURE_NAMES)
    for path in paths:
        assert path.is_file() and path.stat().st_size > 10_000
        width, height = _png_size(path)
        # every figure is at least 4 x 4 inches at DPI, so labels stay readable
        assert width >= 4 * DPI and height >= 4 * DPI
        pixels = matplotlib.image.imread(path)
        assert pixels.shape[:2] == (height, width)
        assert np.isfinite(pixels).all()
        # not a blank canvas: a real plot has many distinct colours
        rgba = np.ascontiguousarray((pixels * 255).round().astype(np.uint8))
        assert len(np.unique(rgba.view(np.uint32))) > 50


def test_overwrites_existing_files(result, tmp_path):
    for name in FIGURE_NAMES:
        (tmp_path / name).write_bytes(b"stale")
    paths = save_figures(result, tmp_path)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


@pytest.mark.parametrize("name", ["x_m", "e_y_m", "tau_left_cmd_Nm", "lyapunov", "t_s"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_signal_is_refused(result, tmp_path, name, bad):
    signals = {k: v.copy() for k, v in result.signals.items()}
    signals[name][len(signals[name]) // 2] = bad
    broken = dataclasses.replace(result, signals=signals)
    with pytest.raises(ValueError, match=name):
        save_figures(broken, tmp_path / "out")
    assert not (tmp_path / "out").exists()  # nothing written before the check


def test_non_finite_slip_time_is_refused(result, tmp_path):
    broken = dataclasses.replace(result, slip_times_s=np.array([4.0, math.nan]))
    with pytest.raises(ValueError, match="slip_times_s"):
        save_figures(broken, tmp_path)


def test_mismatched_lengths_are_refused(result, tmp_path):
    signals = dict(result.signals)
    signals["e_x_m"] = signals["e_x_m"][:-1]
    with pytest.raises(ValueError, match="e_x_m"):
        save_figures(dataclasses.replace(result, signals=signals), tmp_path)


def _diverged(result: RunResult, n: int) -> RunResult:
    metrics = dataclasses.replace(
        result.metrics, diverged=True, diverged_at_s=n * result.dt_s,
        divergence_cause="|omega| exceeded 1e4 rad/s",
    )
    signals = {k: v[:n] for k, v in result.signals.items()}
    return dataclasses.replace(result, signals=signals, metrics=metrics)


def test_diverged_run_is_labelled_and_plotted(result, tmp_path):
    run = _diverged(result, 1000)
    heading = _heading(run, "eight", len(run.t_s))
    assert heading.startswith("eight")
    assert "DIVERGED at t = 5 s" in heading and "|omega| exceeded 1e4 rad/s" in heading
    paths = save_figures(run, tmp_path)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


def test_run_without_samples_still_plots(tmp_path):
    metrics = RunMetrics(whole={}, steady={}, recovery_times_s=[None], diverged=True,
                         diverged_at_s=0.0,
                         divergence_cause="the controller's output became non-finite")
    run = RunResult(signals={k: np.zeros(0) for k in SIGNALS}, metrics=metrics, dt_s=0.005,
                    duration_s=1.0, slip_times_s=np.array([0.5]))
    assert "no samples" in _heading(run, "", 0)
    paths = save_figures(run, tmp_path)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


def test_dollar_signs_in_title_are_plain_text(result, tmp_path):
    assert _heading(result, "cost $a$ run", 10) == r"cost \$a\$ run"
    paths = save_figures(result, tmp_path, title="cost $a_{$ run")  # unbalanced mathtext
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


def test_zero_lyapunov_is_clipped_not_refused(result, tmp_path):
    signals = {k: v.copy() for k, v in result.signals.items()}
    signals["lyapunov"][: len(signals["lyapunov"]) // 3] = 0.0
    paths = save_figures(dataclasses.replace(result, signals=signals), tmp_path)
    assert paths[-1].name == "lyapunov.png" and paths[-1].stat().st_size > 0


def test_import_is_cheap():
    import subprocess
    import sys

    code = (
        "import sys, syntrack.plotting; "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_distribution_percentiles_count_unrecovered_runs_as_the_largest():
    from syntrack.censoring import censored_percentile as _censored_percentile

    times = np.arange(1.0, 21.0)  # 20 runs, 1..20 s
    none = np.zeros(20, dtype=bool)
    assert _censored_percentile(times, none, 95) == np.percentile(times, 95)
    one = none.copy()
    one[0] = True  # the 1 s run in fact never recovered: it ranks last
    assert _censored_percentile(times, one, 50) == np.percentile(np.r_[times[1:], 99.0], 50)
    assert _censored_percentile(times, one, 95) is None  # p95 depends on it
    assert _censored_percentile(times, one, 95) != np.percentile(times[1:], 95)  # not dropna


def test_distribution_figure_marks_unrecovered_runs(tmp_path):
    import pandas as pd

    from syntrack.plotting import save_distribution_figures

    n = 40
    runs = pd.DataFrame({
        "diverged": [False] * n,
        "steady.rmse_position_m": np.linspace(0.1, 0.2, n),
        "steady.max_position_error_m": np.linspace(0.2, 0.4, n),
        "whole.max_abs_wheel_torque_Nm": np.linspace(5, 10, n),
        "max_recovery_time_s": [np.nan] * 4 + list(np.linspace(1, 2, n - 4)),
        "unrecovered_slips": [1] * 4 + [0] * (n - 4),
    })
    (path,) = save_distribution_figures(runs, tmp_path, title="censored")
    assert path.stat().st_size > 0
