"""A single run as a user runs it: whole new processes, wall time, best of several rounds.

Measured one after the other in each round (so a busy machine slows them alike), best of the
rounds:
  - `import syntrack` in a new interpreter;
  - `syntrack run paper-eight --no-plots --quiet` (files only) and `syntrack run paper-eight
    --quiet` (its five figures too), each into a fresh folder, the compile cache warm;
  - the python-control script of the same loop: a file, run by a new interpreter, that
    imports numpy and python-control only, integrates the closed loop of bench/continuous.py
    (its `figure_eight` and `closed_loop_rhs`, copied into the script by `inspect`, with the
    robot's parameters as numbers) with input_output_response over the 100 s, 20 001 samples,
    and writes the states to a CSV file, as a user's script would.
syntrack's own bytecode is compiled first (compileall, as `pip install` does for an installed
package): an editable install writes it at its first import, unless PYTHONDONTWRITEBYTECODE
is set, as it is on this project's machines, where every process would otherwise compile
syntrack's ~55 modules from source (~0.1-0.3 s); numpy, numba and python-control were
compiled when pip installed them.
The script's trajectory is checked against syntrack's clean paper-eight first (continuous
control against control held over 5 ms steps: bench/run.py's CONTINUOUS_RTOL). The ratio
reported is the script's wall time over `syntrack run paper-eight --no-plots --quiet`'s.
syntrack's run has paper-eight's torque noise and slips; the script's loop is clean (an
adaptive solver cannot take a noise drawn per 5 ms step): the disturbances cost syntrack's
run well under a millisecond.

    .venv/bin/python bench/whole_process.py [--rounds N]
"""

from __future__ import annotations

import argparse
import compileall
import inspect
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import syntrack

sys.path.insert(0, str(Path(__file__).resolve().parent))

import continuous  # noqa: E402

ROBOT_FIELDS = ("chassis_mass_kg", "com_offset_m", "wheel_radius_m", "half_track_m",
                "linear_inertia_kg", "angular_inertia_kgm2")
TARGET_RATIO = 3.0  # issue 16, goal 1: syntrack's whole process >= 3x faster

SCRIPT_MAIN = '''

def main(out_csv):
    t_s = np.linspace(0.0, 100.0, 20001)
    sys = ct.nlsys(lambda t, x, u, params: closed_loop_rhs(t, x, ROBOT), None, inputs=0,
                   outputs=5, states=5, name="cascade")
    resp = ct.input_output_response(sys, t_s, 0, [0.0, 2.0, 0.0, 0.0, 0.0],
                                    solve_ivp_method="RK45",
                                    solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
    np.savetxt(out_csv, np.column_stack([resp.time, resp.states.T]), delimiter=",",
               header="t_s,x_m,y_m,theta_rad,v_m_s,omega_rad_s", comments="")


if __name__ == "__main__":
    import sys as _sys

    main(_sys.argv[1])
'''

FLOOR_SCRIPT = '''"""The floor of a numba tool (written by bench/whole_process.py)."""
import numpy as np
from numba import njit


@njit(cache=True)
def one_more(x):
    return x + 1.0


one_more(np.float64(1.0))
'''


def write_script(path: Path) -> None:
    """The python-control script: numpy, python-control and bench/continuous.py's loop."""
    from syntrack.robot import RobotParams

    robot = RobotParams()
    values = ", ".join(f"{name}={float(getattr(robot, name))!r}" for name in ROBOT_FIELDS)
    head = ('"""The cascade closed loop with python-control (written by '
            'bench/whole_process.py)."""\nimport math\nfrom types import SimpleNamespace\n\n'
            'import control as ct\nimport numpy as np\n\n'
            f"K_X, K_Y, K_THETA, T_V, T_W = {continuous.K_X!r}, {continuous.K_Y!r}, "
            f"{continuous.K_THETA!r}, {continuous.T_V!r}, {continuous.T_W!r}\n"
            f"ROBOT = SimpleNamespace({values})\n\n\n")
    body = "\n\n".join(inspect.getsource(f) for f in (continuous.figure_eight,
                                                        continuous.closed_loop_rhs))
    path.write_text(head + body.replace("robot: RobotParams", "robot") + SCRIPT_MAIN)


def script_difference(script: Path, folder: Path) -> float:
    """Largest position difference of the script's run against syntrack's clean paper-eight,
    relative to the trajectory's size."""
    from syntrack.scenario import Setup, load

    out = folder / "check.csv"
    subprocess.run([sys.executable, str(script), str(out)], check=True)
    xy_script = np.loadtxt(out, delimiter=",", skiprows=1)[:, 1:3]
    scenario, label = load("paper-eight", ["disturbance.torque_noise.enabled=false",
                                           "disturbance.slip.enabled=false"])
    run = Setup.of(scenario, label).simulate()
    xy = np.column_stack([run["x_m"], run["y_m"]])
    return float(np.hypot(*(xy_script - xy).T).max() / np.hypot(*xy.T).max())


def wall_s(cmd: list[str], env: dict | None = None) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t


def whole_process_lines(rounds: int, rtol: float) -> tuple[list[str], bool]:
    """Lines for bench/run.py (a table of its own) and whether the script agrees (rtol)."""
    exe = str(Path(sys.executable).parent / "syntrack")
    compileall.compile_dir(Path(syntrack.__file__).parent, quiet=1)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        script = folder / "python_control_loop.py"
        write_script(script)
        diff = script_difference(script, folder)
        floor = folder / "numba_floor.py"
        floor.write_text(FLOOR_SCRIPT)
        floor_env = {**os.environ, "NUMBA_CACHE_DIR": str(folder / "numba-floor-cache")}
        commands = {
            "import": [sys.executable, "-c", "import syntrack"],
            "floor": [sys.executable, str(floor)],
            "files": [exe, "run", "paper-eight", "--no-plots", "--quiet", "--out"],
            "figures": [exe, "run", "paper-eight", "--quiet", "--out"],
            "script": [sys.executable, str(script), str(folder / "script.csv")],
        }
        subprocess.run(commands["files"] + [str(folder / "warm")], check=True)  # fill caches
        subprocess.run(commands["floor"], check=True, env=floor_env)
        best = dict.fromkeys(commands, float("inf"))
        for r in range(rounds):
            for name, cmd in commands.items():
                out = [str(folder / f"{name}{r}")] if cmd[-1] == "--out" else []
                env = floor_env if name == "floor" else None
                best[name] = min(best[name], wall_s(cmd + out, env))
    ok = diff <= rtol
    ratio = best["script"] / best["files"]
    return [
        f"A single run as a user runs it: whole new processes, wall time, best of {rounds} "
        "interleaved rounds (bench/whole_process.py):",
        "",
        "| what | wall time | target (issue 16) |",
        "|---|---:|---:|",
        f"| `python -c 'import syntrack'` | {best['import']:.2f} s | <= 0.2 s |",
        f"| numba floor: import numpy+numba, call one cached trivial njit function | "
        f"{best['floor']:.2f} s | |",
        f"| `syntrack run paper-eight --no-plots --quiet` | {best['files']:.2f} s | <= 0.6 s |",
        f"| `syntrack run paper-eight --quiet` (5 figures) | {best['figures']:.2f} s "
        "| <= 1.5 s |",
        f"| python-control script of the same loop (clean), a file run by a new interpreter, "
        f"writing its CSV | {best['script']:.2f} s | |",
        "",
        f"`syntrack run paper-eight --no-plots --quiet` is {best['files'] - best['floor']:.2f} s "
        f"above the numba floor ({best['files'] / best['floor']:.2f}x it); with its figures "
        f"{best['figures'] - best['floor']:.2f} s above it.",
        "",
        f"python-control script / `syntrack run paper-eight --no-plots --quiet`: "
        f"**{ratio:.2f}x** (target >= {TARGET_RATIO:g}x); the script's trajectory against "
        f"syntrack's clean paper-eight: {diff:.1e} ({'agrees' if ok else 'DIFFERS'}: rtol "
        f"{rtol:g}).",
    ], ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    lines, ok = whole_process_lines(args.rounds, rtol=2e-3)
    print("\n".join(lines))
    if not ok:
        sys.exit(1)


if __name__ == "__main__":
    main()
