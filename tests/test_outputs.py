"""Output folders: checked before any work, staged beside --out, renamed into place whole."""

import os
import signal
import threading
import time

import pytest

from syntrack.errors import UserError
from syntrack.outputs import MANIFEST, StagedFolder, check_out, write_manifest


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _output_folder(out, *files):
    """A folder as syntrack writes them: scenario.toml and `files`, listed in its manifest."""
    out.mkdir(parents=True)
    for name in ("scenario.toml", *files):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(f"old {name}")
    write_manifest(out, "syntrack run old")
    return out


def test_non_empty_folder_refused_without_force(tmp_path):
    out = _output_folder(tmp_path / "out", "metrics.json")
    with pytest.raises(UserError, match=r"--out .*out: exists and is not empty; --force replaces"):
        check_out(out, force=False)
    assert check_out(out, force=True) == out
    assert check_out(tmp_path / "empty", force=False) == tmp_path / "empty"


@pytest.mark.parametrize("force", [False, True])
def test_a_file_is_refused_even_with_force(tmp_path, force):
    (tmp_path / "f").write_text("x")
    with pytest.raises(UserError, match="is a file, not a folder"):
        check_out(tmp_path / "f", force=force)
    with pytest.raises(UserError, match="is a file, not a folder"):
        check_out(tmp_path / "f" / "sub", force=force)


def test_the_current_folder_is_refused(tmp_path, monkeypatch):
    (tmp_path / "x").write_text("x")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(UserError, match="holds the current folder"):
        check_out(tmp_path, force=True)


def test_staged_folder_appears_only_when_published(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with StagedFolder(check_out(out, False), force=False) as stage:
        (stage.path / "metrics.json").write_text("{}")
        assert stage.path.parent == out.parent and stage.path.name.startswith(".out.partial-")
        assert not out.exists()
        stage.publish()
    assert _tree(out) == [MANIFEST, "metrics.json"]
    assert _tree(out.parent) == ["out", f"out/{MANIFEST}", "out/metrics.json"]  # nothing beside


def test_empty_existing_folder_is_used(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with StagedFolder(check_out(out, False), force=False) as stage:
        (stage.path / "a.txt").write_text("a")
        stage.publish()
    assert _tree(out) == ["a.txt", MANIFEST]


def test_force_replaces_the_folder_as_a_whole(tmp_path):
    out = _output_folder(tmp_path / "out", "trajectory.png", "old/x")
    with StagedFolder(check_out(out, True), force=True) as stage:
        (stage.path / "metrics.json").write_text("new")
        assert (out / "trajectory.png").exists()  # untouched until published
        stage.publish()
    assert _tree(out) == [MANIFEST, "metrics.json"]
    assert (out / "metrics.json").read_text() == "new"
    assert _tree(tmp_path) == ["out", f"out/{MANIFEST}", "out/metrics.json"]


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_failure_or_interruption_leaves_nothing(tmp_path, exc):
    out = tmp_path / "new" / "deeper" / "out"
    with pytest.raises(type(exc)), StagedFolder(check_out(out, False), force=False) as stage:
        (stage.path / "metrics.json").write_text("{}")
        raise exc
    assert _tree(tmp_path) == []  # not even the parents it created


def test_interruption_under_force_keeps_the_old_folder_intact(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text("old")
    with pytest.raises(KeyboardInterrupt), StagedFolder(out, force=True) as stage:
        (stage.path / "metrics.json").write_text("new, half written")
        raise KeyboardInterrupt
    assert _tree(tmp_path) == ["out", "out/metrics.json"]
    assert (out / "metrics.json").read_text() == "old"


def test_a_folder_that_appears_meanwhile_is_not_overwritten(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(UserError, match="appeared while this command ran; its results are in"):
        with StagedFolder(check_out(out, False), force=False) as stage:
            (stage.path / "metrics.json").write_text("mine")
            out.mkdir()
            (out / "theirs.txt").write_text("theirs")
            stage.publish()
    assert _tree(out) == ["theirs.txt"]
    assert (stage.path / "metrics.json").read_text() == "mine"  # kept where the message says


def test_a_stale_staging_folder_of_the_same_process_id_is_replaced(tmp_path):
    out = tmp_path / "out"
    stale = tmp_path / f".out.partial-{os.getpid()}"
    stale.mkdir()
    (stale / "old.txt").write_text("old")
    with StagedFolder(check_out(out, False), force=False) as stage:
        stage.publish()
    assert _tree(tmp_path) == ["out", f"out/{MANIFEST}"]


@pytest.mark.parametrize("what", ["documents", "a folder inside", "a manifest.json folder"])
def test_force_refuses_a_folder_that_is_not_a_syntrack_output(tmp_path, what):
    """`--out ~/Documents --force` must not delete it: --force replaces only a folder with
    a manifest that syntrack wrote at its top."""
    out = tmp_path / "Documents"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    if what == "a folder inside":
        (out / "sub").mkdir()
        (out / "sub" / MANIFEST).write_text("deeper down: not this folder's")
    elif what == "a manifest.json folder":
        (out / MANIFEST).mkdir()
    before = _tree(tmp_path)
    with pytest.raises(UserError) as err:
        check_out(out, force=True)
    assert str(err.value) == (f"--out {out}: exists and is not a syntrack output folder (no "
                              "manifest.json in it); --force only replaces a syntrack output "
                              "folder: choose another --out")
    assert _tree(tmp_path) == before


def test_force_does_not_replace_a_foreign_folder_that_appears_meanwhile(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(UserError, match="appeared while this command ran; its results are in"):
        with StagedFolder(check_out(out, True), force=True) as stage:
            (stage.path / "metrics.json").write_text("mine")
            out.mkdir()
            (out / "theirs.txt").write_text("theirs")
            stage.publish()
    assert _tree(out) == ["theirs.txt"]
    assert (stage.path / "metrics.json").read_text() == "mine"


def _signal_at_rename(monkeypatch, which: int, how: str, sig=signal.SIGINT):
    """Make the `which`-th os.rename of the outputs module (0: the first) send `sig` right
    after it: to the main thread ("thread") or to the process with another thread running
    that does not block it, as numba's workers are ("process")."""
    real, calls = os.rename, []

    def rename(src, dst):
        real(src, dst)
        calls.append((src, dst))
        if len(calls) - 1 == which:
            if how == "thread":
                signal.pthread_kill(threading.main_thread().ident, sig)
            else:
                os.kill(os.getpid(), sig)
                time.sleep(0.2)  # Python runs a handler that is not held here

    monkeypatch.setattr("syntrack.outputs.os.rename", rename)
    return calls


@pytest.fixture
def other_thread():
    """A thread that does not block signals, as numba's workers are."""
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    yield thread
    stop.set()
    thread.join()


@pytest.mark.parametrize("how", ["thread", "process"])
def test_a_signal_during_publish_under_force_is_raised_after_it_complete(
        tmp_path, monkeypatch, other_thread, how):
    """A Ctrl-C after the rename into place: the earlier folder is removed all the same (it
    used to survive as .out.replaced-PID), and the exception says the output is complete."""
    out = _output_folder(tmp_path / "out", "old-figure.png")
    with StagedFolder(check_out(out, True), force=True) as stage:
        (stage.path / "scenario.toml").write_text("new")
        calls = _signal_at_rename(monkeypatch, 1, how)  # the staging folder into place
        with pytest.raises(KeyboardInterrupt) as exc:
            stage.publish()
    assert _tree(tmp_path) == ["out", f"out/{MANIFEST}", "out/scenario.toml"]
    assert (out / "scenario.toml").read_text() == "new"
    assert len(calls) == 2 and stage.published and exc.value.published_out == out


def test_a_signal_between_the_renames_is_held_whatever_thread_takes_it(
        tmp_path, monkeypatch, other_thread):
    """Blocking SIGINT in the main thread alone let the kernel hand it to another thread and
    Python raise it between the two renames: the old folder hidden, no --out at all."""
    out = _output_folder(tmp_path / "out")
    with StagedFolder(check_out(out, True), force=True) as stage:
        (stage.path / "scenario.toml").write_text("new")
        calls = _signal_at_rename(monkeypatch, 0, "process")  # the old folder aside
        with pytest.raises(KeyboardInterrupt):
            stage.publish()
    assert len(calls) == 2 and stage.published
    assert _tree(tmp_path) == ["out", f"out/{MANIFEST}", "out/scenario.toml"]
    assert (out / "scenario.toml").read_text() == "new"


def test_a_sigterm_during_publish_goes_to_its_own_handler_after_it(tmp_path, monkeypatch):
    class Stop(BaseException):
        pass

    def stop(signum, frame):
        raise Stop()

    before = signal.signal(signal.SIGTERM, stop)
    try:
        with StagedFolder(check_out(tmp_path / "out", False), force=False) as stage:
            (stage.path / "scenario.toml").write_text("new")
            _signal_at_rename(monkeypatch, 0, "thread", signal.SIGTERM)
            with pytest.raises(Stop) as exc:
                stage.publish()
        assert signal.getsignal(signal.SIGTERM) is stop  # put back before it ran
    finally:
        signal.signal(signal.SIGTERM, before)
    assert exc.value.published_out == tmp_path / "out"
    assert _tree(tmp_path) == ["out", f"out/{MANIFEST}", "out/scenario.toml"]


def test_force_keeps_a_file_added_to_the_output_folder_while_the_command_ran(tmp_path):
    """check_out allowed the folder; a file the user put there meanwhile is not deleted at
    publish, and the results stay in the staging folder, where the message says."""
    out = _output_folder(tmp_path / "out", "metrics.json")
    with pytest.raises(UserError) as err:
        with StagedFolder(check_out(out, True), force=True) as stage:
            (stage.path / "metrics.json").write_text("new")
            (out / "notes.txt").write_text("mine")
            stage.publish()
    assert str(err.value) == (f"--out {out}: holds notes.txt, which syntrack did not write (not "
                              "in its manifest.json); --force only replaces syntrack's own "
                              f"files: move it out or choose another --out; this command's "
                              f"results are in {stage.path}")
    assert _tree(out) == [MANIFEST, "metrics.json", "notes.txt", "scenario.toml"]
    assert (out / "metrics.json").read_text() == "old metrics.json"
    assert _tree(stage.path) == [MANIFEST, "metrics.json"]
