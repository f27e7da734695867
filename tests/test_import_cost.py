"""What a process loads: `import syntrack` alone loads no heavy library, `syntrack run
--no-plots` neither pandas nor matplotlib, and numba's cache folder is set either way; and
`syntrack run` keeps Python's cyclic garbage collector off while it imports, simulates and
writes (its passes over numba's objects cost ~0.1 s), and on again after."""

import gc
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


def _run_argv(out, *more) -> list[str]:
    return ["run", "paper-square", "--no-plots", "--quiet", "--out", str(out), "--set",
            "duration_s=2", "--set", "metrics.steady_from_s=1", *more]


def _collections_in_a_new_process(argv: list[str], paused: bool = True) -> list:
    """[exit code, garbage collections started while `syntrack run`'s handler ran (its
    imports, numba's cache load, the run, its files), collector on after], in a new
    interpreter; paused=False replaces the pause with nothing."""
    code = ("import contextlib, gc, json; from syntrack.cli import build_parser; "
            "import syntrack.cli.run as run; "
            + ("" if paused else "run.collector_paused = lambda: contextlib.nullcontext("
               "lambda: None); ")
            + f"args = build_parser().parse_args({argv!r}); started = []; "
            "gc.callbacks.append(lambda phase, info: started.append(phase == 'start')); "
            "code = args.handler(args); "
            "print(json.dumps([code, sum(started), gc.isenabled()]))")
    return json.loads(_python(code))


def test_a_run_pauses_the_collector_and_turns_it_back_on(tmp_path):
    code, collections, on_after = _collections_in_a_new_process(_run_argv(tmp_path / "r"))
    assert code == 0 and (tmp_path / "r" / "metrics.json").exists()
    assert collections <= 1 and on_after  # at most one: once it is on again
    # the same without the pause collects many times: the count above is not vacuous
    code, collections, _ = _collections_in_a_new_process(_run_argv(tmp_path / "r2"), False)
    assert code == 0 and collections > 20


def _handler_code(argv: list[str]) -> int:
    from syntrack.cli import build_parser
    from syntrack.errors import UserError

    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except UserError:
        return 2


def test_the_collector_is_restored_after_a_refused_run_and_left_off_if_it_was(tmp_path):
    assert _handler_code(_run_argv(tmp_path / "bad", "--set", "dt_s=-1")) == 2
    assert gc.isenabled()
    gc.disable()
    try:
        code = _handler_code(_run_argv(tmp_path / "r"))
        assert code == 0 and not gc.isenabled()
    finally:
        gc.enable()
