"""What a process loads: `import syntrack` alone loads no heavy library, `syntrack run
--no-plots` neither pandas nor matplotlib, and numba's cache folder is set either way."""

import json
import os
import subprocess
import sys

HEAVY = ("numba", "pandas", "matplotlib", "pydantic", "scipy")


def _python(code: str, env: dict | None = None) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, check=True)
    return done.stdout.strip()


def test_import_syntrack_loads_no_heavy_library():
    loaded = json.loads(_python(
        f"import sys, json, syntrack; print(json.dumps([m for m in {HEAVY!r} "
        "if m in sys.modules]))"))
    assert loaded == []


def test_the_cache_folder_is_set_whether_numba_comes_first_or_later(tmp_path):
    for first in ("import numba, syntrack.simulate", "import syntrack.simulate, numba"):
        folder, expected = _python(
            f"{first}; import syntrack; print(numba.config.CACHE_DIR); "
            "print(syntrack.numba_cache_folder())",
            env={"NUMBA_CACHE_DIR": str(tmp_path)}).splitlines()
        assert folder == expected
        assert os.path.dirname(folder) == str(tmp_path)
        assert os.path.basename(folder).startswith("numba-")


def test_a_child_process_uses_the_same_folder_not_one_inside_it(tmp_path):
    code = ("import os, subprocess, sys, syntrack, numba; print(numba.config.CACHE_DIR); "
            "sys.stdout.flush(); subprocess.run([sys.executable, '-c', 'import syntrack.simulate,"
            " numba; print(numba.config.CACHE_DIR)'], check=True)")
    parent, child = _python(code, env={"NUMBA_CACHE_DIR": str(tmp_path)}).splitlines()
    assert parent == child


def test_a_run_without_figures_loads_neither_pandas_nor_matplotlib(tmp_path):
    code = ("import sys, json; from syntrack.cli import main; "
            f"code = main(['run', 'paper-square', '--no-plots', '--quiet', '--out', "
            f"{str(tmp_path / 'r')!r}, '--set', 'duration_s=1', '--set', "
            "'metrics.steady_from_s=0.5']); "
            f"print(json.dumps([code, [m for m in {HEAVY!r} if m in sys.modules]]))")
    code, loaded = json.loads(_python(code))
    assert code == 0
    assert (tmp_path / "r" / "timeseries.csv").exists()
    assert "pandas" not in loaded and "matplotlib" not in loaded
