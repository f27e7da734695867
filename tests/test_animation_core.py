"""What animations need without the video extra: frame times, the Monte Carlo fan
(--record-sample, fan.png, its envelope), and the skip guard's list of folders."""

import math
from pathlib import Path

import numpy as np
import pytest

from syntrack.animation.fan import fan_envelope
from syntrack.animation.frames import frame_times
from syntrack.animation.sources import Fan, read_fan
from syntrack.cli import main
from syntrack.errors import UserError
from syntrack.montecarlo import sampled_runs

pytest_plugins = ["pytester"]
ROOT = Path(__file__).resolve().parents[1]


def test_frame_times_of_the_benchmark_run():
    t = frame_times(100.0, speed=4.0, fps=25)
    assert t.size == 625 and t[0] == 0.0 and t[1] == 0.16 and t[-1] == pytest.approx(99.84)
    t = frame_times(100.0, speed=2.0, fps=10, from_s=10.0, to_s=30.0)
    assert t.size == 100 and t[0] == 10.0 and t[-1] == pytest.approx(29.8)
    assert np.array_equal(t, frame_times(100.0, speed=2.0, fps=10, from_s=10.0, to_s=30.0))


@pytest.mark.parametrize("kwargs, words", [
    ({"speed": 0.0}, "--speed"), ({"speed": math.inf}, "--speed"), ({"fps": 0}, "--fps"),
    ({"fps": 500}, "--fps"), ({"from_s": -1.0}, "--from"), ({"to_s": 101.0}, "--to"),
    ({"from_s": 50.0, "to_s": 20.0}, "not before"), ({"from_s": 100.0}, "not before"),
    ({"from_s": 10.0, "to_s": 10.01}, "less than one frame"),
    ({"speed": 1e-4}, "frames at --speed"),
])
def test_frame_times_refuse_bad_options(kwargs, words):
    with pytest.raises(UserError, match=words):
        frame_times(100.0, **kwargs)


def test_sampled_runs_are_evenly_spaced_run_indices():
    assert sampled_runs(10, 3) == [0, 3, 6]
    assert sampled_runs(5, 5) == [0, 1, 2, 3, 4]
    assert sampled_runs(1000, 4) == [0, 250, 500, 750]
    for k in (0, 11):
        with pytest.raises(UserError, match="--record-sample"):
            sampled_runs(10, k)


def _contains_every_sample(fan: Fan) -> None:
    env = fan_envelope(fan)
    ok = np.isfinite(fan.x_m)
    dist = np.hypot(fan.x_m - env.median_x_m, fan.y_m - env.median_y_m)
    radius = np.broadcast_to(env.radius_m, dist.shape)
    assert (dist[ok] <= radius[ok]).all()
    lo, hi = (np.broadcast_to(a, dist.shape) for a in (env.error_low_m, env.error_high_m))
    e = fan.position_error_m
    assert (lo[ok] <= e[ok]).all() and (e[ok] <= hi[ok]).all()
    # and it is the tightest such envelope: some run touches it at every time
    touching = np.isclose(dist, radius) & ok
    assert touching.any(axis=0)[ok.any(axis=0)].all()


def test_fan_envelope_holds_every_sampled_position_with_runs_that_stopped():
    rng = np.random.default_rng(3)
    t = np.arange(50) * 0.1
    x, y, e = (rng.normal(size=(7, 50)) for _ in range(3))
    for a in (x, y, e):
        a[2, 30:] = np.nan  # run 2 diverged at t = 3 s
    fan = Fan(runs=np.arange(7), t_s=t, x_ref_m=t, y_ref_m=t, x_m=x, y_m=y,
              position_error_m=np.abs(e))
    _contains_every_sample(fan)


def test_record_sample_keeps_runs_csv_and_summary_and_draws_the_fan(tmp_path):
    short = ["--set", "duration_s=6", "--set", "metrics.steady_from_s=2", "--vary",
             "initial.y_m=uniform:0,3", "--vary", "robot.mass_kg=uniform:-20%,+20%"]
    plain, sampled = tmp_path / "plain", tmp_path / "sampled"
    assert main(["montecarlo", "paper-eight", "--runs", "7", *short, "--no-plots", "--quiet",
                 "--out", str(plain)]) == 0
    assert main(["montecarlo", "paper-eight", "--runs", "7", "--record-sample", "3", *short,
                 "--quiet", "--out", str(sampled)]) == 0
    for name in ("runs.csv", "summary.json"):
        assert (plain / name).read_bytes() == (sampled / name).read_bytes()
    assert not (plain / "samples.csv").exists() and (sampled / "fan.png").stat().st_size > 0
    fan = read_fan(sampled / "samples.csv")
    assert list(fan.runs) == [0, 2, 4]
    assert fan.t_s[1] == pytest.approx(0.05) and fan.t_s.size == 121  # 6 s at 20 Hz
    # the sampled run is the study's run: its largest sampled error is at most its row's
    import pandas as pd

    rows = pd.read_csv(sampled / "runs.csv").set_index("run")
    for k, run in enumerate(fan.runs):
        assert np.nanmax(fan.position_error_m[k]) <= rows.loc[run, "whole.max_position_error_m"]
    _contains_every_sample(fan)


def test_record_sample_more_than_runs_is_refused(tmp_path, capsys):
    assert main(["montecarlo", "paper-eight", "--runs", "3", "--record-sample", "4",
                 "--out", str(tmp_path / "mc")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--record-sample" in err
    assert not (tmp_path / "mc").exists()


def test_skips_allowed_under_a_list_of_folders(pytester, monkeypatch):
    monkeypatch.delenv("SYNTRACK_FORBID_SKIPS", raising=False)
    pytester.makeconftest((ROOT / "tests" / "conftest.py").read_text())
    for name in ("needs_a", "needs_b"):
        pytester.mkpydir(name)
        (pytester.path / name / f"test_{name}.py").write_text(
            'import pytest\ndef test_e():\n    pytest.skip("needs the extra")\n')
    pytester.makepyfile(test_core="def test_ok():\n    pass\n")
    monkeypatch.setenv("SYNTRACK_SKIPS_ONLY_UNDER", "needs_a/:needs_b/")
    assert pytester.runpytest("-q").ret == pytest.ExitCode.OK
    monkeypatch.setenv("SYNTRACK_SKIPS_ONLY_UNDER", "needs_a/,needs_c/")
    result = pytester.runpytest("-q")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*needs_b/test_needs_b.py::test_e: Skipped*"])


def test_an_interrupted_video_leaves_no_file_and_no_folder(tmp_path):
    from syntrack.animation.writer import write_video

    def frames():
        for _ in range(3):
            yield np.full((90, 160, 4), 255, np.uint8)
        raise KeyboardInterrupt

    out = tmp_path / "new" / "folder" / "a.gif"
    with pytest.raises(KeyboardInterrupt):
        write_video(out, frames(), "gif", 10, (160, 90))
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "a.gif").write_bytes(b"earlier")
    with pytest.raises(KeyboardInterrupt):
        write_video(tmp_path / "keep" / "a.gif", frames(), "gif", 10, (160, 90))
    assert [p.name for p in (tmp_path / "keep").iterdir()] == ["a.gif"]
    assert (tmp_path / "keep" / "a.gif").read_bytes() == b"earlier"
