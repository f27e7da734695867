"""Figures of one run: four valid PNGs, diverged runs labelled, non-finite signals refused."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from syntrack.controllers import CascadeSynergetic
from syntrack.disturbances import Slips, TorqueNoise
from syntrack.models import DynamicPlant
from syntrack.plotting import DPI, FIGURE_NAMES, save_figures
from syntrack.plotting.signals import heading as figure_heading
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
    heading = figure_heading(run, "eight", len(run.t_s))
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
    assert "no samples" in figure_heading(run, "", 0)
    paths = save_figures(run, tmp_path)
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)


def test_dollar_signs_in_title_are_plain_text(result, tmp_path):
    assert figure_heading(result, "cost $a$ run", 10) == r"cost \$a\$ run"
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


# --- what each figure promises a reader ------------------------------------------------------

def _axes_fraction(ax, artist) -> tuple[float, float, float, float]:
    """artist's window extent in ax's axes fractions (x0, y0, x1, y1)."""
    fig = ax.figure
    box = artist.get_window_extent(fig.canvas.get_renderer())
    return tuple(ax.transAxes.inverted().transform([[box.x0, box.y0], [box.x1, box.y1]]).ravel())


def _drawn(fig):
    fig.canvas.draw()
    return fig


def test_run_writes_pose_and_the_panels_it_promises(result, tmp_path):
    from syntrack.plotting.motion import Wheels, pose, velocities_torques
    from syntrack.plotting.signals import checked_signals
    from syntrack.plotting.style import new_figure

    paths = save_figures(result, tmp_path, wheels=Wheels(0.0975, 0.164))
    assert [p.name for p in paths] == ["trajectory.png", "pose.png", "errors.png",
                                       "velocities_torques.png", "lyapunov.png"]
    s = checked_signals(result)
    idx = np.zeros(0, dtype=np.int64)
    fig = new_figure(8, 8)
    velocities_torques(fig, s, idx, "h", Wheels(0.0975, 0.164))
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "v [m/s]", r"$\omega$ [rad/s]", "wheel speed [rad/s]", "wheel torque [N m]"]
    fig = new_figure(8, 8)
    pose(fig, s, idx, "h")
    assert [ax.get_ylabel() for ax in fig.axes] == ["x [m]", "y [m]", "heading θ [rad]"]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["robot", "reference"]


def test_velocities_scale_shows_the_run_and_marks_the_clipped_start(result):
    from syntrack.plotting.motion import Wheels, velocities_torques
    from syntrack.plotting.scale import STARTUP_S, startup_end_s
    from syntrack.plotting.signals import checked_signals
    from syntrack.plotting.style import new_figure

    s = checked_signals(result)
    t = s["t_s"]
    assert startup_end_s(t, s["e_x_m"], s["e_y_m"]) == pytest.approx(STARTUP_S, abs=0.1)
    late = t >= startup_end_s(t, s["e_x_m"], s["e_y_m"])
    # the start asks for omega_c and torques far beyond the rest of the run
    assert s["omega_cmd_rad_s"].min() < 3 * s["omega_cmd_rad_s"][late].min()
    fig = new_figure(8, 8)
    velocities_torques(fig, s, np.zeros(0, dtype=np.int64), "", Wheels(0.0975, 0.164))
    ax_v, ax_w, ax_ws, ax_tau = fig.axes
    low, high = ax_w.get_ylim()
    assert low > s["omega_cmd_rad_s"].min()  # the spike is off scale...
    assert low <= s["omega_cmd_rad_s"][late].min() and high >= s["omega_cmd_rad_s"][late].max()
    off = [x.get_text() for x in ax_w.texts if "off scale" in x.get_text()]
    assert len(off) == 1 and "-55" in off[0]  # ...and marked, with its value
    triangles = [ln for ln in ax_w.lines if ln.get_marker() in ("^", "v")]
    assert triangles
    torque = np.r_[s["tau_right_Nm"], s["tau_left_Nm"]]
    assert ax_tau.get_ylim()[1] < torque.max()
    assert any("off scale" in x.get_text() for x in ax_tau.texts)
    legend = [x.get_text() for x in fig.legends[0].get_texts()]
    assert any("start-up" in x for x in legend)


def test_start_up_lasts_until_the_error_is_down():
    from syntrack.plotting.scale import STARTUP_S, startup_end_s

    t = np.linspace(0.0, 100.0, 10001)
    error = 2.0 * np.exp(-t / 1.0)  # down to a tenth at ln 10 = 2.3 s
    assert startup_end_s(t, error, 0 * t) == pytest.approx(np.log(10.0), abs=0.01)
    assert startup_end_s(t, 2.0 * np.exp(-t / 0.1), 0 * t) == STARTUP_S  # at least 1 s
    assert startup_end_s(t, 2.0 + 0 * t, 0 * t) == 25.0  # never settles: a quarter of the run
    assert startup_end_s(t, 0 * t, 0 * t) == STARTUP_S  # starts on the reference


def test_a_run_without_a_start_up_spike_is_not_clipped():
    from syntrack.plotting.scale import run_limits

    t = np.linspace(0.0, 10.0, 1001)
    low, high, clipped = run_limits(t, [np.sin(t)])
    assert not clipped and low < -1 and high > 1
    spiky = np.sin(t)
    spiky[3] = 40.0
    low, high, clipped = run_limits(t, [spiky])
    assert clipped and high < 2.0 and low < -1


def test_wheel_speeds_and_their_limit():
    from syntrack.plotting.motion import Wheels, wheel_speeds_rad_s

    w = Wheels(wheel_radius_m=0.1, half_track_m=0.2, max_wheel_speed_rad_s=30.0)
    right, left = wheel_speeds_rad_s(np.array([1.0, 0.0]), np.array([0.0, 1.0]), w)
    np.testing.assert_allclose(right, [10.0, 2.0])
    np.testing.assert_allclose(left, [10.0, -2.0])


def test_wheel_speed_limit_is_drawn(result):
    from syntrack.plotting.motion import Wheels, velocities_torques
    from syntrack.plotting.signals import checked_signals
    from syntrack.plotting.style import new_figure

    fig = new_figure(8, 8)
    velocities_torques(fig, checked_signals(result), np.zeros(0, dtype=np.int64), "",
                       Wheels(0.0975, 0.164, max_wheel_speed_rad_s=40.0))
    ax_ws = fig.axes[2]
    levels = sorted(float(ln.get_ydata()[0]) for ln in ax_ws.lines
                    if ln.get_linestyle() == ":" and len(ln.get_ydata()))
    assert levels == [-40.0, 40.0]
    assert any("±40" in x.get_text() for x in ax_ws.get_legend().get_texts())


def test_comparison_legend_outside_distinct_styles_and_a_zoom(result):
    from syntrack.plotting.comparison import trajectory_figure
    from syntrack.plotting.signals import checked_signals

    checked = {}
    for k in range(8):  # eight controllers, one shifted path each
        s = dict(checked_signals(result))
        s["x_m"] = s["x_m"] + 0.01 * k * (s["t_s"] > 12.5)
        checked[f"controller-{k}"] = s
    fig = _drawn(trajectory_figure(checked, "t", steady_from_s=5.0))
    plane, zoom = fig.axes
    lines = [ln for ln in plane.lines if ln.get_label().startswith("controller-")]
    styles = {(ln.get_color(), ln.get_linestyle()) for ln in lines}
    assert len(lines) == 8 and len({ln.get_color() for ln in lines}) == 8 and len(styles) == 8
    legend = fig.legends[0]
    for ax in (plane, zoom):
        x0, y0, x1, y1 = _axes_fraction(ax, legend)
        assert x1 <= 0 or x0 >= 1 or y1 <= 0 or y0 >= 1  # off every axes
    zx0, zx1 = zoom.get_xlim()
    assert zx1 - zx0 < 0.2 * np.ptp(checked["controller-0"]["x_m"])
    assert "zoom" in zoom.get_title(loc="left")


def test_distribution_legend_off_the_bars_and_title_said_once():
    import pandas as pd

    from syntrack.plotting.distributions import distribution_figure

    n = 200
    rng = np.random.default_rng(0)
    runs = pd.DataFrame({
        "diverged": [False] * n,
        "steady.rmse_position_m": rng.normal(0.139, 1e-4, n),
        "steady.max_position_error_m": rng.normal(0.7, 1e-3, n),
        "whole.max_abs_wheel_torque_Nm": rng.normal(162.0, 0.01, n),
        "max_recovery_time_s": rng.normal(1.92, 0.004, n),
        "unrecovered_slips": [0] * n,
    })
    fig = _drawn(distribution_figure(runs, "paper-eight"))
    assert fig.get_suptitle() == "paper-eight: 200 runs, none diverged, all plotted"
    for ax in fig.axes:
        assert ax.get_legend() is None
        x0, y0, x1, y1 = _axes_fraction(ax, fig.legends[0])
        assert y0 >= 1 or x1 <= 0 or x0 >= 1 or y1 <= 0
        assert ax.xaxis.get_offset_text().get_text() == ""  # no "+1.62e2" beside the ticks
        p50, p95 = ax.get_title(loc="right").split("   ")
        assert p50.split()[1] != p95.split()[1]  # written precisely enough to differ


def test_convergence_shows_initial_held_out_and_resolves_the_tail():
    from syntrack.plotting.convergence import ConvergenceData, convergence_figure

    best = [0.103, 0.0994, 0.1096, 0.1088, 0.103, 0.0996, 0.1, 0.0997, 0.1, 0.0996,
            0.09915, 0.0994, 0.0993, 0.09908, 0.0991, 0.09905, 0.09903, 0.09904, 0.09903,
            0.0991]
    hist = [{"generation": g, "best": b, "median": b * 1.2, "sigma": 0.3 / (1 + g)}
            for g, b in enumerate(best)]
    data = ConvergenceData(hist, "p95 steady.rmse_position_m", "eight: tune", 0.1391, 100,
                           0.1392, 0.09906)
    fig = _drawn(convergence_figure(data))
    ax, ax_held, ax_tail, ax_sigma = fig.axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(x.startswith("initial gains") and "0.1391" in x for x in labels)
    low, high = ax.get_ylim()
    assert low < 0.09906 and high > 0.1392  # the held-out values on the shared scale
    assert {t.get_text() for t in ax_held.texts} == {"0.1392", "0.09906"}
    tail_low, tail_high = ax_tail.get_ylim()
    assert tail_high - tail_low < 0.05 * (high - low)  # the tail resolved
    assert tail_low < min(best[10:]) and tail_high > max(best[10:])
