"""Output folders: checked before any work, staged beside --out, renamed into place whole."""

import os

import pytest

from syntrack.errors import UserError
from syntrack.outputs import StagedFolder, check_out


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_non_empty_folder_refused_without_force(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text("{}")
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
    assert _tree(out) == ["metrics.json"]
    assert _tree(out.parent) == ["out", "out/metrics.json"]  # nothing left beside it


def test_empty_existing_folder_is_used(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with StagedFolder(check_out(out, False), force=False) as stage:
        (stage.path / "a.txt").write_text("a")
        stage.publish()
    assert _tree(out) == ["a.txt"]


def test_force_replaces_the_folder_as_a_whole(tmp_path):
    out = tmp_path / "out"
    (out / "old").mkdir(parents=True)
    (out / "trajectory.png").write_text("old figure")
    (out / "old" / "x").write_text("old")
    with StagedFolder(check_out(out, True), force=True) as stage:
        (stage.path / "metrics.json").write_text("new")
        assert (out / "trajectory.png").exists()  # untouched until published
        stage.publish()
    assert _tree(out) == ["metrics.json"] and (out / "metrics.json").read_text() == "new"
    assert _tree(tmp_path) == ["out", "out/metrics.json"]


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
    assert _tree(tmp_path) == ["out"]
