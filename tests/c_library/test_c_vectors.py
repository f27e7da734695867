"""The golden vectors and the C runner: the committed files are what the committed command
writes, the runner passes them, and it fails on a value off by a little."""

import subprocess
from pathlib import Path

import numpy as np

from syntrack.cli import main
from syntrack.deploy import config

C_DIR = Path(__file__).resolve().parents[2] / "c"

VECTORS = C_DIR / "tests" / "vectors"


def _runner(precision: str):
    subprocess.run(["make", "-s", "-C", str(C_DIR), f"build/{precision}/runner"], check=True,
                   capture_output=True)
    return C_DIR / "build" / precision / "runner"


def test_committed_vectors_are_what_export_vectors_writes(tmp_path):
    # the commands of c/Makefile's `vectors` target, two of them (the others take the same path)
    cases = {"paper-eight.txt": ["paper-eight"],
             "pi-eight-saturated.txt": ["paper-eight", "--set", "controller.kind=cascade-pi",
                                        "--set", "robot.max_wheel_torque_Nm=10"],
             "bounded-eight-saturated.txt": ["paper-eight", "--set",
                                             "controller.kind=cascade-synergetic-bounded",
                                             "--set", "robot.max_wheel_torque_Nm=10"]}
    short = {"bounded-eight-saturated.txt"}  # the integral kinds' files: EXPORT_SHORT
    makefile = (C_DIR / "Makefile").read_text()
    assert "EXPORT_SHORT := $(SYNTRACK) export-vectors --force --head 20 --pairs 10" in makefile
    for name, args in cases.items():
        assert f"tests/vectors/{name}" in makefile
        out = tmp_path / name
        rows = ["--head", "20", "--pairs", "10"] if name in short else ["--head", "40",
                                                                         "--pairs", "20"]
        assert main(["export-vectors", *args, *rows, "--out", str(out)]) == 0
        assert out.read_text() == (VECTORS / name).read_text(), name


def test_every_inner_loop_has_vectors():
    kinds = {line.split()[2] for f in VECTORS.glob("*.txt")
             for line in f.read_text().splitlines() if line.startswith("config kind ")}
    assert kinds == {str(code) for code in config.kind_names()}  # every kind with a C port
    texts = [f.read_text() for f in VECTORS.glob("*.txt")]
    assert any("config shaping.enabled 1" in t and "config derivative 0" in t for t in texts)
    assert any("config derivative 1" in t for t in texts)
    for attractor in ("0", "1"):  # both of the bounded kind's attractors, at a torque limit
        assert any("config kind 6" in t and f"synergetic_integral.attractor {attractor}\n" in t
                   and "config model.max_wheel_torque_Nm 10\n" in t for t in texts)
    for kind in ("1", "2"):  # wheel friction's feedforward: inverse_dynamics, and PI's
        assert any(f"config kind {kind}\n" in t and "config model.viscous_Nm_s_rad 0.1\n" in t
                   and "config model.coulomb_Nm 1\n" in t for t in texts)
    assert sum(f.stat().st_size for f in VECTORS.glob("*.txt")) < 560_000


def test_the_integral_kinds_vectors_hold_anti_windup_steps():
    """Each integral-kind file at a limit has rows where anti-windup held the integrators
    (z unchanged) and rows where they ran: both branches of the law are replayed."""
    from syntrack.deploy.vectors import COLUMNS

    held_somewhere = {"5": 0, "6": 0}
    for f in VECTORS.glob("*.txt"):
        text = f.read_text()
        kind = next(line.split()[2] for line in text.splitlines()
                    if line.startswith("config kind "))
        if kind not in held_somewhere:
            continue
        rows = np.array([[float(x) for x in line.split()[1:]] for line in text.splitlines()
                         if line.startswith("row ")])
        moved = ((rows[:, COLUMNS.index("int_v_after")] != rows[:, COLUMNS.index("int_v_before")])
                 | (rows[:, COLUMNS.index("int_omega_after")]
                    != rows[:, COLUMNS.index("int_omega_before")]))
        assert moved.sum() > 10, f.name
        if "config model.max_wheel_torque_Nm 10\n" in text:
            assert (~moved).sum() >= 10, f.name
            held_somewhere[kind] += 1
    assert held_somewhere == {"5": 1, "6": 2}


def test_runner_passes_and_catches_a_small_difference(tmp_path):
    for precision in ("double", "float"):
        done = subprocess.run([str(_runner(precision)), *map(str, sorted(VECTORS.glob("*.txt")))],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stdout
        assert done.stdout.strip().endswith(" passed, 0 failed")
    # one torque of one row off by 1e-9 relative: the double check fails, naming the file
    lines = (VECTORS / "paper-square.txt").read_text().splitlines()
    row = next(i for i, line in enumerate(lines) if line.startswith("row 30 "))
    values = lines[row].split()
    tau = values.index(values[1 + 1 + 7 + 5 + 8 + 5])  # tau_right_cmd
    values[tau] = repr(float(values[tau]) * (1 + 1e-9))
    lines[row] = " ".join(values)
    bad = tmp_path / "tampered.txt"
    bad.write_text("\n".join(lines) + "\n")
    done = subprocess.run([str(_runner("double")), str(bad)], capture_output=True, text=True)
    assert done.returncode == 1
    assert "FAIL tampered.txt" in done.stdout and "1 failed" in done.stdout


def test_export_vectors_refuses_what_it_cannot_replay(tmp_path, capsys):
    out = tmp_path / "v.txt"
    assert main(["export-vectors", "paper-eight", "--set", "sensor.delay_steps=2",
                 "--out", str(out)]) == 2
    assert "sensor" in capsys.readouterr().err and not out.exists()
    out.write_text("mine")
    assert main(["export-vectors", "paper-eight", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err and out.read_text() == "mine"
