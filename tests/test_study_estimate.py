"""A study's estimate: a short probe of its first steps, timed before it starts, printed at
once whatever the run length (also when quiet if over an hour), and a study over 24 h
refused without --allow-long."""

import io
import re
import signal
import subprocess
import threading
import time

import pytest

from syntrack import montecarlo as mc
from syntrack import probe
from syntrack.cli import main
from syntrack.cli import montecarlo as cli_montecarlo
from syntrack.cli.compiling import NOTICE
from syntrack.cli.progress import StudyProgress
from syntrack.errors import UserError
from syntrack.probe import Rate

PROBE_LINE = re.compile(r"about .* \(a probe of ([\d,]+) robots x ([\d,]+) steps timed here\)")
# runs of 40 000 s (8e6 steps; the worst run's time series, recorded, fits in 5 GiB), and a
# study of them that takes days even at 1e9 robot-steps/s
LONG_RUNS = ["--set", "duration_s=40000"]
DAYS = ["--runs", "20000000", *LONG_RUNS]


def _study_lines(lines: list[str]) -> list[str]:
    """The lines of stderr a study prints, without the compile notice of a cold cache."""
    return [line for line in lines if NOTICE not in line]


def _number(text: str) -> int:
    return int(text.replace(",", ""))


def _started(syntrack_cmd, cli_env, args):
    proc = subprocess.Popen([*syntrack_cmd, "montecarlo", "paper-eight", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=cli_env)
    guard = threading.Timer(300, proc.kill)  # never hang the suite
    guard.start()
    return proc, guard


def _staged_rows(tmp_path):
    """runs.csv of a study being run into tmp_path/mc (in its staging folder), or None."""
    found = list(tmp_path.glob(".mc.partial-*/runs.csv"))
    return found[0] if found else None


def test_a_long_study_says_its_estimate_before_any_run(syntrack_cmd, cli_env, tmp_path):
    """Runs of 8e6 steps: the estimate used to wait for run 0 alone and then a first chunk
    of 32 whole runs. It now comes from a probe of less work than that chunk, before the
    study's folder exists; then the study runs, and a SIGTERM before any run completed
    leaves nothing."""
    n_steps = 8_000_000
    proc, guard = _started(syntrack_cmd, cli_env, [
        "--runs", "200", *LONG_RUNS, "--no-plots", "--out", str(tmp_path / "mc")])
    try:
        seen = []
        for line in proc.stderr:  # each line before the estimate comes before any run
            seen.append(line)
            rows = _staged_rows(tmp_path)  # none yet, or its header alone
            assert rows is None or rows.read_text().count("\n") <= 1, seen
            if PROBE_LINE.search(line):
                break
        while proc.poll() is None and _staged_rows(tmp_path) is None:
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, rest = proc.communicate(timeout=300)
    finally:
        guard.cancel()
        proc.kill()
    err = "".join(seen) + rest
    assert _study_lines(seen)[0] == (f"paper-eight: 200 runs x {n_steps:,} steps = "
                                     f"{200 * n_steps:,} robot-steps\n")
    robots, steps = (_number(g) for g in PROBE_LINE.search(seen[-1]).groups())
    assert robots * steps < mc.FIRST_CHUNK_RUNS * n_steps  # less than the first chunk
    assert proc.returncode == 143, err
    assert "interrupted by SIGTERM before any run completed" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("quiet", [True, False], ids=["quiet", "not-quiet"])
def test_a_study_over_a_day_is_refused_in_one_line(quiet, syntrack_cmd, cli_env, tmp_path):
    p = subprocess.run([*syntrack_cmd, "montecarlo", "paper-eight", *DAYS,
                        *(["--quiet"] if quiet else []), "--out", str(tmp_path / "mc")],
                       capture_output=True, text=True, env=cli_env, timeout=300)
    assert p.returncode == 2 and p.stdout == "", p.stderr
    err = _study_lines(p.stderr.splitlines())
    assert len(err) == (1 if quiet else 2)  # not quiet: the study's size came first
    assert re.fullmatch(r"error: paper-eight: about [\d.]+ days for all 20,000,000 runs \(a "
                        r"probe of .*\), more than 24 h: use fewer runs or shorter runs, or "
                        r"give --allow-long", err[-1]), err
    assert list(tmp_path.iterdir()) == []


def test_with_allow_long_it_starts_and_quiet_still_says_the_estimate(syntrack_cmd, cli_env,
                                                                      tmp_path):
    proc, guard = _started(syntrack_cmd, cli_env, [
        *DAYS, "--allow-long", "--quiet", "--out", str(tmp_path / "mc")])
    try:
        estimate = proc.stderr.readline()
        while proc.poll() is None and _staged_rows(tmp_path) is None:
            time.sleep(0.05)
        assert _staged_rows(tmp_path) is not None  # the study has started
        proc.send_signal(signal.SIGTERM)
        _, rest = proc.communicate(timeout=300)
    finally:
        guard.cancel()
        proc.kill()
    assert PROBE_LINE.search(estimate) and " days for all 20,000,000 runs" in estimate, estimate
    assert "that is over an hour: use fewer runs (--runs " in estimate
    assert proc.returncode == 143 and rest.startswith(
        "syntrack montecarlo: interrupted by SIGTERM before any run completed"), rest
    assert list(tmp_path.iterdir()) == []


def test_the_size_comes_before_the_probe_and_quiet_is_silent_under_an_hour(tmp_path, capsys,
                                                                           monkeypatch):
    """The probe may compile the loop on a cold cache: the study's size is said first. A quiet
    study the probe says is short prints nothing, and the probe leaves no file behind."""
    real, seen = probe.measure, []

    def measure(*args, **kwargs):
        seen.append("".join(_study_lines(capsys.readouterr().err.splitlines(True))))
        return real(*args, **kwargs)

    monkeypatch.setattr(cli_montecarlo.probe, "measure", measure)
    short = ["--runs", "6", "--set", "duration_s=2", "--set", "metrics.steady_from_s=1",
             "--no-plots"]
    assert main(["montecarlo", "paper-eight", *short, "--out", str(tmp_path / "a")]) == 0
    assert seen == ["paper-eight: 6 runs x 400 steps = 2,400 robot-steps\n"]
    assert capsys.readouterr().err.startswith("paper-eight: about ")
    assert main(["montecarlo", "paper-eight", *short, "--quiet",
                 "--out", str(tmp_path / "b")]) == 0
    assert seen[1:] == [""] and capsys.readouterr().err == ""
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == [
        "manifest.json", "runs.csv", "scenario.toml", "summary.json", "worst"]


def _estimate(total_s: float, quiet: bool, total=1000, planned=None, allow_long=False):
    """What StudyProgress prints for a study of `total` runs of 100 steps at a rate that
    takes total_s for them."""
    stream = io.StringIO()
    progress = StudyProgress(total, 100, quiet=quiet, stream=stream, tty=False,
                             planned_runs=planned)
    rate = Rate(robots=10, steps=100, seconds=total_s * 10 / total)
    progress.estimate("s", rate, allow_long)
    return stream.getvalue()


def test_quiet_prints_the_estimate_only_over_an_hour():
    assert _estimate(1800.0, quiet=True) == ""
    assert _estimate(7200.0, quiet=True) == (
        "s: about 2.0 h for all 1,000 runs (a probe of 10 robots x 100 steps timed here); that "
        "is over an hour: use fewer runs (--runs 500 takes about an hour), or Ctrl-C keeps the "
        "completed runs\n")
    assert _estimate(1800.0, quiet=False) == (
        "s: about 30.0 min for all 1,000 runs (a probe of 10 robots x 100 steps timed here)\n")


def test_a_resumed_study_is_estimated_by_the_runs_left():
    assert _estimate(7200.0, quiet=True, total=400, planned=1000) == (
        "s: about 2.0 h for the 400 runs left (a probe of 10 robots x 100 steps timed here); "
        "that is over an hour: Ctrl-C keeps the completed runs\n")


def test_over_a_day_is_refused_unless_allowed():
    with pytest.raises(UserError, match=r"^s: about 1.5 days for all 1,000 runs .*, more "
                       r"than 24 h: .* give --allow-long$"):
        _estimate(1.5 * 86400, quiet=False)
    assert _estimate(1.5 * 86400, quiet=True, allow_long=True).startswith("s: about 1.5 days")
    assert _estimate(0.99 * 86400, quiet=True).startswith("s: about 23.8 h")


def test_the_probe_times_neither_its_compile_nor_a_whole_study():
    """measure: one untimed call (60 s of compile here), then timed calls lengthened until
    one takes probe_s; the rate is the last call's."""
    clock, calls = [0.0], []

    def simulate(steps):
        calls.append(steps)
        clock[0] += (60.0 if len(calls) == 1 else 0.0) + 1e-4 * steps

    rate = probe.measure(simulate, robots=8, max_steps=10**9, clock=lambda: clock[0],
                         probe_s=0.25)
    assert calls[0] == calls[1] == probe.FIRST_STEPS
    assert all(b > a for a, b in zip(calls[1:], calls[2:], strict=False))
    assert rate.steps == calls[-1] and rate.seconds >= 0.25 and rate.seconds < 8 * 0.25
    assert rate.robot_steps_per_s == pytest.approx(8 / 1e-4)
    # a short run is probed whole, however fast
    assert str(probe.measure(lambda steps: None, robots=1, max_steps=40)) == "1 robot x 40 steps"
