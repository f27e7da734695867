"""`syntrack tune` says what it will do before it starts and when the hold-out starts, numbers
its generations as history.csv does, and counts in good English (issue 23)."""

from __future__ import annotations

import csv
import re

from syntrack.cli import main

EIGHT = ["paper-eight", "--set", "duration_s=4", "--set", "metrics.steady_from_s=2",
         "--set", "robot.max_wheel_torque_Nm=10", "--seed", "2"]
SMALL = ["--gains", "k_x,T_v_s", "--range", "k_x=0.5,8", "--runs-per-candidate", "1",
         "--candidates", "3", "--holdout", "1", "--constraint",
         "steady.max_abs_wheel_torque_Nm<=10", "--no-plots"]


def _tune(tmp_path, capsys, generations: int, *extra: str):
    out = tmp_path / "t"
    code = main(["tune", *EIGHT, *SMALL, "--generations", str(generations), *extra,
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code in (0, 4), captured.err
    return out, captured.out, captured.err.splitlines()


def test_the_header_says_what_the_tune_will_do_first(tmp_path, capsys):
    _, _, err = _tune(tmp_path, capsys, 2)
    assert err[0] == "syntrack tune paper-eight: cascade-synergetic, 2 gains in their search ranges"
    assert re.fullmatch(r"  k_x in \[0\.5, 8\] .*, from [0-9.]+", err[1]), err[1]
    assert err[2].startswith("  T_v_s in [") and " s (" in err[2], err[2]
    assert err[3] == ("  objective: p95 of steady.rmse_position_m over a candidate's runs; "
                      "constraints: steady.max_abs_wheel_torque_Nm<=10")
    assert err[4] == ("  3 candidates x 1 run per generation, at most 2 generations (numbered "
                      "from 0, as in history.csv)")
    assert err[5] == ("  then held out: 1 fresh run (seed 2) for the initial and the tuned "
                      "gains")
    assert err[6].startswith("generation 0: ")


def test_the_holdout_is_announced_with_its_estimate(tmp_path, capsys):
    _, _, err = _tune(tmp_path, capsys, 2)
    last_generation = max(i for i, line in enumerate(err) if line.startswith("generation "))
    line = err[last_generation + 1]
    assert re.fullmatch(r"held-out runs: 1 run for each gain set, about [0-9.e+-]+ (s|min|h) "
                        r"at the search's rate", line), line


def test_progress_numbers_generations_as_history_csv(tmp_path, capsys):
    out, _, err = _tune(tmp_path, capsys, 3)
    shown = [int(m.group(1)) for line in err if (m := re.match(r"generation (\d+): ", line))]
    with open(out / "history.csv", newline="") as f:
        written = [int(row["generation"]) for row in csv.DictReader(f)]
    assert shown == written == [0, 1, 2]


def test_counts_of_one_are_singular(tmp_path, capsys):
    _, printed, err = _tune(tmp_path, capsys, 1)
    text = printed + "\n".join(err)
    assert "1 generation " in text and "(1 run)" in text
    assert not re.search(r"\b1 (generations|runs|candidates)\b", text), text
    assert "(s)" not in text
    from syntrack.counts import counted

    assert counted(1, "run") == "1 run" and counted(2, "run") == "2 runs"
    assert counted(1000, "run", fmt=",") == "1,000 runs"


def test_compare_and_montecarlo_count_one_in_the_singular_too(tmp_path, capsys):
    short = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1", "--no-plots"]
    assert main(["compare", "paper-eight", "--controllers", "cascade-pi", *short,
                 "--out", str(tmp_path / "c")]) == 0
    assert ": 1 controller x 1 run in " in capsys.readouterr().out
    assert main(["montecarlo", "paper-eight", "--runs", "1", *short,
                 "--out", str(tmp_path / "m")]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("1 run in ") and "paper-eight: 1 run x 400 steps" in \
        captured.err, captured
