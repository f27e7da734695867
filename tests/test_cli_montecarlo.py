"""`syntrack montecarlo` from the command line: outputs, progress, and interruption."""

import io
import json
import signal
import subprocess
import threading

import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.cli import run as cli_run
from syntrack.cli.compiling import NOTICE
from syntrack.cli.progress import PROGRESS_INTERVAL_S, StudyProgress
from syntrack.montecarlo import study as mc_study
from syntrack.plotting import FIGURE_NAMES

# 2 s runs (400 steps), the steady window inside them, no slip before the end
SHORT = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
VARY = ["--vary", "robot.mass_kg=uniform:-20%,+20%"]
# what a stopped study keeps: its manifest (which lists the rest), runs.csv, the scenario and
# summary.json
KEPT = ["mc/manifest.json", "mc/runs.csv", "mc/scenario.toml", "mc/summary.json"]


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)],
                         ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_study_keeps_its_completed_chunks(sig, code, syntrack_cmd, cli_env,
                                                         tmp_path):
    out, n_runs, seed = tmp_path / "mc", 200_000, 3
    proc = subprocess.Popen(
        [*syntrack_cmd, "montecarlo", "paper-eight", "--runs", str(n_runs), "--seed", str(seed),
         *VARY, *SHORT, "--no-plots", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=cli_env)
    guard = threading.Timer(300, proc.kill)  # never hang the suite
    guard.start()
    try:
        seen = []
        for line in proc.stderr:  # the first progress line: the first chunk is written
            seen.append(line)
            if line.startswith("  ") and " runs (" in line:
                proc.send_signal(sig)
                break
        stdout, rest = proc.communicate(timeout=300)
    finally:
        guard.cancel()
        proc.kill()
    err = "".join(seen) + rest
    assert proc.returncode == code, err
    name = signal.Signals(sig).name
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"syntrack montecarlo: interrupted by {name}: kept ")
    assert f"of {n_runs:,} runs in {out}" in last and "Traceback" not in err and stdout == ""
    assert _tree(tmp_path) == ["mc", *KEPT]

    summary = json.loads((out / "summary.json").read_text())
    kept = summary["runs"]
    assert summary["complete"] is False and summary["runs_planned"] == n_runs
    assert summary["interrupted"] == name and 0 < kept < n_runs
    runs = mc.read_rows(out / "runs.csv")
    assert len(runs) == kept and list(runs["run"]) == list(range(kept))
    assert list(runs["seed"]) == [mc.run_seed(seed, i) for i in range(kept)]
    assert runs["steady.rmse_position_m"].notna().all()
    assert summary["worst_run"]["replay"][:3] == ["syntrack", "run", "paper-eight"]

    # the kept rows are the study's own: the first chunk, byte for byte, as run here
    scenario, label = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1",
                                              f"seed={seed}"])
    variations = [mc.parse_variation(VARY[1], scenario)]
    mc.run_study(sc.Setup.of(scenario, label), mc.FIRST_CHUNK_RUNS, seed, variations,
                 tmp_path / "first.csv")
    first = (tmp_path / "first.csv").read_text()
    assert (out / "runs.csv").read_text().startswith(first)


def test_interrupted_before_any_run_completed_leaves_nothing(tmp_path, capsys, monkeypatch):
    def interrupted(setup, n_runs, master_seed, variations, rows_path, progress=None):
        rows_path.write_text(",".join(mc.columns(variations)) + "\n")  # the header only
        raise KeyboardInterrupt

    monkeypatch.setattr(mc_study, "run_study", interrupted)
    code = main(["montecarlo", "paper-eight", "--runs", "5", *SHORT, "--quiet",
                 "--out", str(tmp_path / "mc")])
    assert code == 130
    assert capsys.readouterr().err == (
        "syntrack montecarlo: interrupted by SIGINT before any run completed; nothing was "
        f"written to {tmp_path / 'mc'}\n")
    assert _tree(tmp_path) == []


def test_interrupted_after_the_last_run_keeps_the_rows_without_worst(tmp_path, capsys,
                                                                     monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_run, "write_run", interrupted)  # the worst run's replay
    out = tmp_path / "mc"
    assert main(["montecarlo", "paper-eight", "--runs", "6", *VARY, *SHORT, "--quiet",
                 "--out", str(out)]) == 130
    assert "kept 6 of 6 runs" in capsys.readouterr().err
    assert _tree(tmp_path) == ["mc", *KEPT]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True and summary["interrupted"] == "SIGINT"
    assert summary["not_written"] == ["worst/", "distributions.png"]


def test_study_outputs_summary_and_progress_on_a_pipe(syntrack_cmd, cli_env, tmp_path):
    """A study whose slips are never recovered from (a 1 um threshold): the censored
    statistics print as they are; progress goes to stderr as lines, no bar."""
    out = tmp_path / "mc"
    p = subprocess.run(
        [*syntrack_cmd, "montecarlo", "paper-eight", "--runs", "40", *VARY, "--set",
         "duration_s=24", "--set", "metrics.recovery_threshold_m=1e-6", "--out", str(out)],
        capture_output=True, text=True, env=cli_env, timeout=300)
    assert p.returncode == 0, p.stderr
    err = [line for line in p.stderr.splitlines() if NOTICE not in line]  # a cold cache's
    assert err[0] == "paper-eight: 40 runs x 4,800 steps = 192,000 robot-steps"
    assert err[1].startswith("paper-eight: about ") and " for all 40 runs (a probe of " in err[1]
    assert err[2].startswith(f"  {mc.FIRST_CHUNK_RUNS} of 40 runs (80 %), ")
    assert "\r" not in p.stderr and len(err) == 3
    recovery = next(line for line in p.stdout.splitlines() if "max_recovery_time_s" in line)
    assert recovery.split()[1:] == ["not", "recovered"] * 6
    assert "runs with a slip not recovered from: 40" in p.stdout

    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True and summary["runs"] == 40 and "interrupted" not in summary
    assert summary["metrics"]["max_recovery_time_s"]["p95"] == "not recovered"
    runs = mc.read_rows(out / "runs.csv")
    worst = json.loads((out / "worst" / "metrics.json").read_text())
    assert worst["steady"]["rmse_position_m"] == runs["steady.rmse_position_m"].max()
    assert (out / "distributions.png").exists()
    assert len(list((out / "worst").glob("*.png"))) == len(FIGURE_NAMES)
    assert [p.name for p in tmp_path.iterdir()] == ["mc"]  # nothing beside it


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class _Stream(io.StringIO):
    """stderr that notes the clock at each line."""

    def __init__(self, clock):
        super().__init__()
        self.clock, self.times = clock, []

    def write(self, text):
        self.times += [self.clock()] * text.count("\n")
        return super().write(text)


def test_progress_lines_after_the_first_chunk_then_at_most_every_interval():
    clock = _Clock()
    stream = _Stream(clock)
    progress = StudyProgress(10_000, 400, quiet=False, stream=stream, clock=clock,
                                  tty=False)
    progress.announce("s")
    progress.start()
    clock.t = 1.0
    progress.advance(100)  # the first chunk: 100 runs/s
    while progress.done < 10_000:
        clock.t += 3.0
        progress.advance(300)
    lines = stream.getvalue().splitlines()
    assert lines[0] == "s: 10,000 runs x 400 steps = 4,000,000 robot-steps"
    assert lines[1] == "  100 of 10,000 runs (1 %), 100 runs/s, ETA 1.6 min"
    periodic = lines[2:]
    assert len(periodic) >= 2
    gaps = [b - a for a, b in zip(stream.times[1:], stream.times[2:], strict=False)]
    assert min(gaps) >= PROGRESS_INTERVAL_S
    # 12 s after the first line: 100 + 4 * 300 runs in 13 s
    assert periodic[0] == "  1,300 of 10,000 runs (13 %), 100 runs/s, ETA 87 s"


def test_quiet_prints_no_progress():
    stream = _Stream(_Clock())
    progress = StudyProgress(100, 400, quiet=True, stream=stream, tty=False)
    progress.announce("s")
    progress.start()
    progress.advance(32)
    progress.advance(68)
    assert stream.getvalue() == ""


def _small_chunks(monkeypatch, first=4, later=4):
    """run_study with small chunks, as the CLI calls it."""
    real = mc.run_study

    def run_study(*args, **kwargs):
        return real(*args, **{"first_chunk_runs": first, "chunk_runs": later, **kwargs})

    monkeypatch.setattr(mc_study, "run_study", run_study)


def test_a_second_ctrl_c_while_the_bar_closes_keeps_the_chunks(tmp_path, capsys, monkeypatch):
    """Interrupted after two chunks; a second Ctrl-C as the progress bar closes is ignored
    (it used to arrive before the signals were ignored, and lose every chunk)."""
    _small_chunks(monkeypatch)
    real_close = StudyProgress.close

    def advance(self, n_runs):
        self.done += n_runs
        if self.done == 8:
            raise KeyboardInterrupt

    def close(self):
        signal.raise_signal(signal.SIGINT)  # the second Ctrl-C, now
        return real_close(self)

    monkeypatch.setattr(StudyProgress, "advance", advance)
    monkeypatch.setattr(StudyProgress, "close", close)
    out = tmp_path / "mc"
    code = main(["montecarlo", "paper-eight", "--runs", "20", *VARY, *SHORT, "--quiet",
                 "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 130, err
    assert err.startswith("syntrack montecarlo: interrupted by SIGINT: kept 8 of 20 runs")
    assert _tree(tmp_path) == ["mc", *KEPT]
    assert len(mc.read_rows(out / "runs.csv")) == 8


def _first_refused(spec: str, seed: int, refused) -> int:
    scenario, _ = sc.load("paper-eight", ["duration_s=2", "metrics.steady_from_s=1"])
    v = [mc.parse_variation(spec, scenario)]
    return next(i for i in range(100_000)
                if refused(mc.sample_values(mc.run_seed(seed, i), v)[0]))


REFUSED = {  # a --vary spec, a seed, the values refused, what the error names
    "normal-mass": ("robot.mass_kg=normal:60%", 0, lambda m: m <= 0, "robot.mass_kg"),
    # refused by simulate_batch's check of the start, not when the run's robot is made
    "initial-x": ("initial.x_m=normal:4e6", 19, lambda x: abs(x) > 1e7, "initial.x_m"),
}


@pytest.mark.parametrize("case", REFUSED)
def test_a_late_run_refused_keeps_the_completed_chunks(case, tmp_path, capsys, monkeypatch):
    """A run refused late in a study (a normal sample that makes a mass negative at run 500 000,
    say) used to throw away every completed chunk with the staging folder."""
    spec, seed, refused, key = REFUSED[case]
    bad = _first_refused(spec, seed, refused)
    assert bad >= 8  # the premise: two whole chunks of 4 before it
    kept = bad // 4 * 4
    _small_chunks(monkeypatch)
    out = tmp_path / "mc"
    code = main(["montecarlo", "paper-eight", "--runs", str(bad + 9), "--seed", str(seed),
                 "--vary", spec, *SHORT, "--quiet", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: ") and key in err
    assert err.endswith(f"; kept {kept} of {bad + 9} runs in {out} (runs.csv, summary.json "
                        "with \"complete\": false; no worst/ or figures)\n")
    assert f"run {bad} (seed {mc.run_seed(seed, bad)})" in err  # the error names the run
    assert _tree(tmp_path) == ["mc", *KEPT]
    runs = mc.read_rows(out / "runs.csv")
    assert list(runs["run"]) == list(range(kept))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["runs"] == kept
    assert summary["error"] == err[len("error: "):err.index("; kept ")]
    assert "interrupted" not in summary
    assert summary["not_written"] == ["worst/", "distributions.png"]


def test_a_refused_first_chunk_leaves_nothing(tmp_path, capsys, monkeypatch):
    spec, seed, refused, _ = REFUSED["normal-mass"]
    _small_chunks(monkeypatch, first=16)
    code = main(["montecarlo", "paper-eight", "--runs", "30", "--seed", str(seed),
                 "--vary", spec, *SHORT, "--quiet", "--out", str(tmp_path / "mc")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: --vary: run "), err
    assert _tree(tmp_path) == []


def test_the_distribution_figure_sees_which_recovery_times_are_censored(tmp_path, monkeypatch):
    """save_distribution_figures marks a run with an unrecovered slip as censored from its
    unrecovered_slips column: the frame the CLI gives it must hold that column."""
    from syntrack import plotting

    frames = []

    def capture(runs, out_dir, title=""):
        frames.append(runs)
        return []

    monkeypatch.setattr(plotting, "save_distribution_figures", capture)
    out = tmp_path / "mc"
    assert main(["montecarlo", "paper-eight", "--runs", "40", "--vary",
                 "controller.k_x=uniform:0.2,3", "--set", "duration_s=24", "--quiet",
                 "--out", str(out)]) == 0
    [frame] = frames
    rows = mc.read_rows(out / "runs.csv")
    assert "unrecovered_slips" in frame
    assert list(frame["unrecovered_slips"]) == list(rows["unrecovered_slips"])
    assert 0 < int((frame["unrecovered_slips"] > 0).sum()) < 40


def test_a_signal_as_the_study_is_put_in_place_says_it_is_complete(tmp_path, capsys,
                                                                   monkeypatch):
    """Held through the renames, the signal is raised once --out is complete: it used to be
    taken for an interruption with no runs.csv left, "nothing was written"."""
    import os
    from pathlib import Path

    real = os.rename

    def rename(src, dst):
        real(src, dst)
        if ".partial-" in Path(src).name:
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

    monkeypatch.setattr("syntrack.outputs.os.rename", rename)
    out = tmp_path / "mc"
    assert main(["montecarlo", "paper-eight", "--runs", "6", *VARY, *SHORT, "--quiet",
                 "--no-plots", "--out", str(out)]) == 130
    assert capsys.readouterr().err == ("syntrack: interrupted by SIGINT as its results were "
                                       f"put in place; {out} is complete\n")
    assert "worst" in _tree(out) and json.loads((out / "summary.json").read_text())["complete"]
    assert [p.name for p in tmp_path.iterdir()] == ["mc"]


def _as_written(value) -> str:
    """A metrics.json value as runs.csv writes it."""
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)


@pytest.mark.parametrize("disturbance", ["on", "off"])
def test_the_printed_replay_reproduces_the_worst_row(disturbance, tmp_path, capsys):
    """The worst run's replay command from summary.json, run as `syntrack run`, gives
    metrics.json equal to that run's row of runs.csv, bit for bit (floats as written)."""
    import csv

    flags = ["--no-disturbance"] if disturbance == "off" else []
    sets = ["--set", "duration_s=10", "--set", "metrics.steady_from_s=5",
            "--set", "controller.k_y=0.3", "--seed", "7"]
    out = tmp_path / "mc"
    assert main(["montecarlo", "paper-eight", "--runs", "24", *sets, *flags,
                 "--vary", "robot.mass_kg=uniform:-20%,+20%",
                 "--vary", "controller.k_x=uniform:0.5,3",
                 "--vary", "initial.y_m=normal:0.3",
                 "--no-plots", "--quiet", "--out", str(out)]) == 0, capsys.readouterr().err
    worst = json.loads((out / "summary.json").read_text())["worst_run"]
    replay = worst["replay"]
    assert replay[0] == "syntrack" and ("--no-disturbance" in replay) == (disturbance == "off")
    assert main([*replay[1:], "--no-plots", "--quiet", "--out", str(tmp_path / "replay")]) == 0
    metrics = json.loads((tmp_path / "replay" / "metrics.json").read_text())
    with open(out / "runs.csv", newline="") as f:
        [row] = [r for r in csv.DictReader(f) if r["run"] == str(worst["run"])]
    assert row["diverged"] == "False" and row["steady.rmse_position_m"]
    if disturbance == "on":
        assert metrics["recovery_times_s"]  # a slip at t = 4 s, so recovery is compared too
    got = {f"{w}.{k}": _as_written(v) for w in ("whole", "steady") for k, v in metrics[w].items()}
    got |= {k: _as_written(metrics[k]) for k in ("max_recovery_time_s", "unrecovered_slips",
                                                  "diverged", "diverged_at_s",
                                                  "divergence_cause")}
    assert got == {k: row[k] for k in mc.RESULT_COLUMNS}
    assert row["seed"] == str(worst["seed"])
