"""Monte Carlo studies: seeds, sampling specs, streamed rows, interruption, summary, memory."""

import io
import json
import subprocess
import tracemalloc

import numpy as np
import pandas as pd
import pytest

from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.censoring import censored_stats
from syntrack.cli import main
from syntrack.errors import UserError
from syntrack.montecarlo import study as mc_study
from syntrack.montecarlo import summary as mc_summary
from syntrack.plotting import FIGURE_NAMES

SHORT = ["duration_s=24", "metrics.steady_from_s=10"]


def short(extra=()):
    s, label = sc.load("paper-eight", [*SHORT, *extra])
    return s, sc.Setup.of(s, label)


def reference_csv(setup, n_runs, master_seed, variations) -> str:
    """runs.csv as the study wrote it before rows were streamed: every run in one batch,
    rows kept as dicts, then pandas' to_csv."""
    seeds = [mc.run_seed(master_seed, i) for i in range(n_runs)]
    values = np.array([mc.sample_values(s, variations) for s in seeds]).reshape(n_runs, -1)
    parts = [mc.run_components(setup, variations, list(values[i])) for i in range(n_runs)]
    controllers, plants, noises, initials = (list(c) for c in zip(*parts, strict=True))
    batch = setup.simulate_batch(record=False, seed=seeds, initial_state=np.array(initials),
                                 controller=controllers, plant=plants, torque_noise=noises)
    rows = [{"run": i, "seed": seeds[i],
             **{v.key: float(values[i, j]) for j, v in enumerate(variations)}, **row}
            for i, row in enumerate(batch.metric_rows())]
    return pd.DataFrame(rows).to_csv(index=False)


def test_one_run_study_equals_syntrack_run_with_its_seed(tmp_path):
    s, setup = short()
    mc.run_study(setup, 1, master_seed=5, variations=[], rows_path=tmp_path / "runs.csv")
    row = mc.read_rows(tmp_path / "runs.csv").iloc[0]
    seed = mc.run_seed(5, 0)
    assert row["seed"] == seed
    s2, label = sc.load("paper-eight", [*SHORT, f"seed={seed}"])
    alone = sc.Setup.of(s2, label).simulate().metrics
    for window in ("whole", "steady"):
        for key, value in getattr(alone, window).items():
            assert row[f"{window}.{key}"] == value
    assert row["max_recovery_time_s"] == alone.max_recovery_time_s


VARIED = ["robot.mass_kg=uniform:-20%,+20%", "controller.T_v_s=uniform:0.0001,0.2",
          "disturbance.torque_noise.half_width=uniform:0,3", "initial.x_m=uniform:-0.5,0.5"]


def test_rows_are_those_of_one_batch_whatever_the_chunks(tmp_path):
    """Streaming changes nothing: the file is byte for byte the one-batch table, for any
    chunk sizes (T_v_s reaches below dt/2, so some rows are diverged ones)."""
    s, setup = short()
    variations = [mc.parse_variation(v, s) for v in VARIED]
    expected = reference_csv(setup, 45, 3, variations)
    assert "True" in expected  # diverged rows are part of the comparison
    for first, chunk in ((1, 1), (7, 9), (32, None), (45, None), (100, 3)):
        path = tmp_path / f"runs-{first}-{chunk}.csv"
        mc.run_study(setup, 45, 3, variations, path, first_chunk_runs=first, chunk_runs=chunk)
        assert path.read_text() == expected, (first, chunk)


def test_progress_counts_each_written_chunk(tmp_path):
    s, setup = short()
    path = tmp_path / "runs.csv"
    seen = []

    def progress(n):
        seen.append((n, len(mc.read_rows(path))))

    mc.run_study(setup, 20, 0, [], path, progress, first_chunk_runs=4, chunk_runs=7)
    assert seen == [(4, 4), (7, 11), (7, 18), (2, 20)]


def test_interrupted_study_keeps_exactly_the_completed_chunks(tmp_path):
    s, setup = short()
    variations = [mc.parse_variation(v, s) for v in VARIED]
    full, cut = tmp_path / "full.csv", tmp_path / "cut.csv"
    mc.run_study(setup, 30, 3, variations, full, first_chunk_runs=4, chunk_runs=6)
    calls = []

    def progress(n):
        calls.append(n)
        if len(calls) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        mc.run_study(setup, 30, 3, variations, cut, progress, first_chunk_runs=4, chunk_runs=6)
    lines = full.read_text().splitlines(keepends=True)
    assert cut.read_text() == "".join(lines[:1 + 16])  # header, then 4 + 6 + 6 runs

    summary = mc.summarize(cut, variations, 30)
    assert summary["complete"] is False
    assert (summary["runs"], summary["runs_planned"]) == (16, 30)
    done = mc.read_rows(full).iloc[:16]
    ok = done[~done["diverged"]]
    st = summary["metrics"]["steady.rmse_position_m"]
    assert st["mean"] == ok["steady.rmse_position_m"].mean()
    assert st["max"] == ok["steady.rmse_position_m"].max()
    assert summary["diverged"]["count"] == int(done["diverged"].sum())
    assert mc.summarize(full, variations, 30)["complete"] is True


def test_an_interrupted_write_leaves_no_part_of_its_chunk(tmp_path):
    class Torn(io.FileIO):
        def write(self, data):
            super().write(bytes(data[: len(data) // 2]))
            raise KeyboardInterrupt

    path = tmp_path / "rows.csv"
    path.write_text("run,seed\n0,1\n")
    with Torn(path, "a") as f, pytest.raises(KeyboardInterrupt):
        mc_study._append_whole(f, b"1,2\n2,3\n")
    assert path.read_text() == "run,seed\n0,1\n"


def test_summary_ignores_a_torn_last_line(tmp_path):
    s, setup = short()
    path = tmp_path / "runs.csv"
    mc.run_study(setup, 6, 0, [], path)
    whole = mc.summarize(path, [], 6)
    with open(path, "a") as f:
        f.write("6,123,0.1")  # what a killed writer could leave
    torn = mc.summarize(path, [], 7)
    assert torn["runs"] == 6 and torn["complete"] is False
    assert torn["metrics"] == whole["metrics"]
    assert len(mc.read_rows(path)) == 6


def test_summary_of_a_study_interrupted_before_any_run(tmp_path):
    path = tmp_path / "runs.csv"
    path.write_text(",".join(mc.columns([])) + "\n")
    summary = mc.summarize(path, [], 100)
    assert (summary["runs"], summary["complete"], summary["worst_run"]) == (0, False, None)
    assert all(v is None for v in summary["metrics"].values())


def test_run_seeds_are_distinct_and_reproducible():
    seeds = [mc.run_seed(0, i) for i in range(5000)]
    assert len(set(seeds)) == 5000 and all(0 <= s < 2**63 for s in seeds)
    assert seeds == [mc.run_seed(0, i) for i in range(5000)]
    assert mc.run_seed(1, 0) != mc.run_seed(0, 0)


def test_samples_follow_their_spec():
    s, _ = short()
    uni = mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", s)
    assert (uni.low, uni.high) == pytest.approx((21.6, 32.4))
    nor = mc.parse_variation("robot.chassis_inertia_kgm2=normal:10%", s)
    assert nor.sigma == pytest.approx(0.0732) and nor.nominal == 0.732
    neg = mc.parse_variation("disturbance.torque_noise.force_mean_N=uniform:-50%,+50%", s)
    assert (neg.low, neg.high) == pytest.approx((-1.5, -0.5))
    absolute = mc.parse_variation("initial.y_m=uniform:1,3", s)
    values = np.array([mc.sample_values(mc.run_seed(9, i), [uni, nor, absolute])
                       for i in range(4000)])
    m, c, y = values.T
    assert m.min() >= 21.6 and m.max() <= 32.4
    assert abs(m.mean() - 27.0) < 4 * (10.8 / np.sqrt(12)) / np.sqrt(4000)
    assert abs(c.mean() - 0.732) < 4 * 0.0732 / np.sqrt(4000)
    assert abs(c.std() - 0.0732) < 0.05 * 0.0732
    assert y.min() >= 1 and y.max() <= 3 and abs(y.mean() - 2) < 0.04


def test_plant_varies_but_controller_model_stays():
    s, setup = short()
    v = [mc.parse_variation("robot.mass_kg=uniform:30,31", s)]
    ctrl, plant, noise, init = mc.run_components(setup, v, [30.5])
    assert plant.robot.mass_kg == 30.5 and ctrl.model.mass_kg == 27.0
    assert noise == setup.torque_noise and init == setup.initial_state


def test_diverged_runs_are_counted_not_fatal(tmp_path):
    s, setup = short()
    v = [mc.parse_variation("controller.T_v_s=uniform:0.0001,0.01", s)]
    path = tmp_path / "runs.csv"
    mc.run_study(setup, 30, master_seed=0, variations=v, rows_path=path, chunk_runs=8)
    summary = mc.summarize(path, v, 30)
    rows = mc.read_rows(path)
    diverged = rows[rows["diverged"]]
    assert 0 < len(diverged) < 30
    assert summary["diverged"]["count"] == len(diverged)
    assert summary["diverged"]["seeds"] == [int(s) for s in diverged["seed"]]
    # with torques held over a step, psi_{k+1} = (1 - dt/T) psi_k: unstable for T < dt/2
    assert (diverged["controller.T_v_s"] < 0.005 / 2).all()
    first = diverged.iloc[0]
    assert summary["worst_run"] == {"run": int(first["run"]), "seed": int(first["seed"]),
                                    "values": {"controller.T_v_s": first["controller.T_v_s"]}}


def test_worst_run_is_the_largest_steady_error_whatever_the_read_chunks(tmp_path, monkeypatch):
    s, setup = short()
    v = [mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", s)]
    path = tmp_path / "runs.csv"
    mc.run_study(setup, 23, 1, v, path)
    rows = mc.read_rows(path)
    k = int(rows["steady.rmse_position_m"].idxmax())
    expected = {"run": k, "seed": int(rows["seed"][k]),
                "values": {"robot.mass_kg": rows["robot.mass_kg"][k]}}
    default = mc.summarize(path, v, 23)
    assert default["worst_run"] == expected
    monkeypatch.setattr(mc_summary, "READ_CHUNK_ROWS", 4)
    monkeypatch.setattr(mc_summary, "SUMMARY_BUDGET_BYTES", 1)  # one metric column per pass
    assert mc.summarize(path, v, 23) == default


def test_censored_recovery_times_never_look_better_than_the_data():
    rng = np.random.default_rng(0)
    times = rng.uniform(1.0, 2.0, 100)
    censored = np.zeros(100, dtype=bool)
    assert censored_stats(times, censored)["max"] == times.max()
    censored[:4] = True  # 4 %: p95 still rests on recovered runs only
    st = censored_stats(times, censored)
    assert st["not_recovered"] == 4
    assert (st["max"], st["mean"], st["std"]) == ("not recovered",) * 3
    rest = np.sort(times[4:])
    assert st["p95"] == np.percentile(np.concatenate([rest, [9e9] * 4]), 95)
    assert st["p95"] > np.percentile(rest, 95)  # what leaving them out would have said
    assert st["p50"] == np.percentile(np.concatenate([rest, [9e9] * 4]), 50)
    censored[:6] = True  # 6 %
    st = censored_stats(times, censored)
    assert (st["not_recovered"], st["p95"], st["max"]) == (6, "not recovered", "not recovered")
    assert isinstance(st["p5"], float) and isinstance(st["p50"], float)
    assert censored_stats(times, np.ones(100, dtype=bool))["p5"] == "not recovered"
    assert censored_stats(np.zeros(0), np.zeros(0, dtype=bool)) is None


def test_study_with_unrecovered_slips_reports_them(tmp_path):
    """Low k_x leaves some runs still off the path when the next slip comes: their slowest
    recovery is unknown, and the summary says so instead of dropping them."""
    s, setup = short()
    v = [mc.parse_variation("controller.k_x=uniform:0.2,3", s)]
    path = tmp_path / "runs.csv"
    mc.run_study(setup, 40, 0, v, path)
    rows = mc.read_rows(path)
    assert not rows["diverged"].any()
    unrecovered = int((rows["unrecovered_slips"] > 0).sum())
    assert 0.05 * 40 < unrecovered < 40
    summary = mc.summarize(path, v, 40)
    st = summary["metrics"]["max_recovery_time_s"]
    assert summary["unrecovered_slip_runs"] == st["not_recovered"] == unrecovered
    assert st["p95"] == st["max"] == st["mean"] == "not recovered"
    assert st["p5"] == np.percentile(
        rows["max_recovery_time_s"].fillna(rows["max_recovery_time_s"].max()), 5)


def test_memory_is_bounded_whatever_the_number_of_runs(tmp_path):
    s, setup = short(["duration_s=2", "metrics.steady_from_s=1"])
    peaks = []
    for n in (200, 2000):
        # compiled, caches filled, and CPython's free lists too (tracemalloc counts their
        # blocks as allocated: up to 2000 tuples of a size, filled over a study's first
        # thousands of runs, which would otherwise weigh on the smaller study's peak alone)
        mc.run_study(setup, 2000, 1, [], tmp_path / "warm.csv", chunk_runs=100)
        tracemalloc.start()
        mc.run_study(setup, n, 1, [], tmp_path / f"{n}.csv", chunk_runs=100)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert len(mc.read_rows(tmp_path / f"{n}.csv")) == n
    assert peaks[1] < 1.5 * peaks[0]  # ten times the runs, the same chunks


def test_memory_does_not_grow_with_runs_times_duration(tmp_path):
    s, setup = short(["duration_s=100", "metrics.steady_from_s=20"])
    tracemalloc.start()
    mc.run_study(setup, 400, master_seed=1, variations=[], rows_path=tmp_path / "runs.csv")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(mc.read_rows(tmp_path / "runs.csv")) == 400
    recorded = 400 * 20001 * 18 * 8  # what keeping the time series would take: 1.2 GB
    assert peak < 60e6 < recorded / 15


BAD_SPECS = [
    ("robot.mass_kg=uniform:-20%", "expected uniform:LOW,HIGH"),
    ("robot.mass=uniform:1,2", "cannot be varied (did you mean 'robot.mass_kg'?)"),
    ("robot.mass_kg=gauss:1", "unknown distribution 'gauss'"),
    ("initial.x_m=normal:10%", "relative spread (10%) of a nominal value of 0"),
    ("robot.mass_kg=uniform:30,20", "low bound 30 is not below the high bound 20"),
    ("robot.mass_kg=uniform:-20%,5", "both bounds as percentages or both as values"),
    ("robot.mass_kg=normal:-1", "standard deviation must be positive"),
    ("robot.mass_kg=normal:abc", "'abc' is not a number or a percentage"),
    ("robot.mass_kg", "expected KEY=SPEC"),
    ("robot.mass_kg=uniform:-30,1", "}: robot.mass_kg: "),  # the run, its values, the key
]


@pytest.mark.parametrize("spec,expected", BAD_SPECS, ids=[b[0] for b in BAD_SPECS])
def test_bad_specs_one_line_exit_2(spec, expected, tmp_path, capsys):
    code = main(["montecarlo", "paper-eight", "--runs", "8", "--vary", spec, "--no-plots",
                 "--out", str(tmp_path / "mc")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert expected in err[0]


def test_a_key_varied_twice_is_refused(tmp_path):
    s, setup = short()
    v = [mc.parse_variation("robot.mass_kg=uniform:20,30", s),
         mc.parse_variation("robot.mass_kg=uniform:25,26", s)]
    with pytest.raises(UserError, match="--vary robot.mass_kg: given more than once"):
        mc.run_study(setup, 4, 0, v, tmp_path / "runs.csv")


def test_cli_writes_study_outputs(syntrack_cmd, cli_env, tmp_path):
    out = tmp_path / "mc"
    p = subprocess.run([*syntrack_cmd, "montecarlo", "paper-eight", "--runs", "24", "--seed",
                        "2", "--vary", "robot.mass_kg=uniform:-20%,+20%", "--set",
                        "duration_s=30", "--out", str(out)], capture_output=True, text=True,
                       env=cli_env, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "steady.rmse_position_m" in p.stdout and "worst run: syntrack run" in p.stdout
    runs = mc.read_rows(out / "runs.csv")
    assert len(runs) == 24 and list(runs.columns[:3]) == ["run", "seed", "robot.mass_kg"]
    assert runs["robot.mass_kg"].between(21.6, 32.4).all()
    summary = json.loads((out / "summary.json").read_text())
    st = summary["metrics"]["steady.rmse_position_m"]
    assert st["p5"] <= st["p50"] <= st["p95"] <= st["max"]
    assert st["mean"] == pytest.approx(runs["steady.rmse_position_m"].mean(), rel=1e-12)
    assert summary["diverged"]["count"] == 0 and summary["runs"] == 24
    assert summary["complete"] is True and summary["runs_planned"] == 24
    worst = summary["worst_run"]
    assert worst["seed"] == runs["seed"][runs["steady.rmse_position_m"].idxmax()]
    worst_metrics = json.loads((out / "worst" / "metrics.json").read_text())
    assert worst_metrics["steady"]["rmse_position_m"] == runs["steady.rmse_position_m"].max()
    assert (out / "worst" / "timeseries.csv").exists() and (out / "distributions.png").exists()
    assert len(list((out / "worst").glob("*.png"))) == len(FIGURE_NAMES)


def test_errors_of_a_study_name_the_run(tmp_path):
    s, setup = short()
    v = [mc.parse_variation("robot.mass_kg=normal:200%", s)]
    with pytest.raises(UserError, match=r"--vary: run \d+ \(seed \d+\) sampled"):
        mc.run_study(setup, 50, master_seed=0, variations=v, rows_path=tmp_path / "runs.csv")


def test_kinematic_plant_varies_only_what_it_uses():
    s, _ = sc.load("paper-eight", ["plant=kinematic", "controller.kind=kinematic",
                                   "disturbance.torque_noise.enabled=false"])
    with pytest.raises(UserError, match="'robot.mass_kg' cannot be varied"):
        mc.parse_variation("robot.mass_kg=uniform:-20%,+20%", s)
    with pytest.raises(UserError, match="'disturbance.torque_noise.half_width' cannot be"):
        mc.parse_variation("disturbance.torque_noise.half_width=uniform:0,1", s)
    assert mc.parse_variation("robot.wheel_radius_m=uniform:-5%,+5%", s).key == (
        "robot.wheel_radius_m")


def test_noise_that_is_off_is_not_varied():
    s, _ = short(["disturbance.torque_noise.enabled=false"])
    with pytest.raises(UserError, match="disturbance.torque_noise.enabled is false, so varying "
                                        "disturbance.torque_noise.half_width would change"):
        mc.parse_variation("disturbance.torque_noise.half_width=uniform:0,1", s)


def test_a_study_whose_summary_would_not_fit_in_memory_is_refused_before_it_runs(
        monkeypatch, tmp_path):
    s, label = sc.load("paper-eight", ["duration_s=1", "metrics.steady_from_s=0.5"])
    setup = sc.Setup.of(s, label)
    monkeypatch.setattr(mc_study, "available_memory_bytes", lambda: 2**30)
    rows = tmp_path / "runs.csv"
    with pytest.raises(UserError, match=r"--runs 100000000: the summary's exact statistics "
                       r"need 4\.5 GiB, more than the 1\.0 GiB"):
        mc.run_study(setup, 100_000_000, 0, [], rows)
    assert not rows.exists()
