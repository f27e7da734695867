"""A scenario cannot write outside runs/, and --force deletes nothing syntrack did not write:
the scenario's `name` is a plain token, and every output folder carries a manifest of its files
(issue 22, item 2)."""

import json
import os
import shlex
from datetime import datetime

import pytest
from pydantic import ValidationError

from syntrack import cli
from syntrack import scenario as sc
from syntrack.cli import main
from syntrack.errors import UserError

SHORT = ["--set", "duration_s=2", "--set", "metrics.steady_from_s=1"]
QUIET = [*SHORT, "--no-plots", "--quiet"]
COMMANDS = {  # a short run of each command that writes an output folder
    "run": ["run", "paper-eight", *QUIET],
    "montecarlo": ["montecarlo", "paper-eight", "--runs", "3", *QUIET],
    "compare": ["compare", "paper-eight", "--controllers", "cascade-pi", *QUIET],
}


def _tree(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in folder.rglob("*") if p.is_file()}


BAD_NAMES = {"parent": "../../escape", "absolute": None, "empty": "", "hidden": ".hidden",
             "too long": "a" * 65, "a path": "a/b", "a space": "my run"}


@pytest.mark.parametrize("how", ["file", "--set"])
@pytest.mark.parametrize("what", BAD_NAMES)
def test_a_name_that_is_not_a_plain_token_is_refused(how, what, tmp_path, monkeypatch, capsys):
    """`name = "../../escape"` wrote runs/../../escape, an absolute name wrote there, and
    `name = ""` wrote into runs/ itself: refused, one line naming `name`, nothing written."""
    work = tmp_path / "a" / "b" / "work"  # runs/../../escape would land inside tmp_path
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    name = BAD_NAMES[what] if BAD_NAMES[what] is not None else str(tmp_path / "abs")
    if how == "file":
        (work / "s.toml").write_text(f"name = {json.dumps(name)}\nduration_s = 2.0\n")
        argv = ["run", "s.toml", *QUIET[2:]]
    else:
        argv = ["run", "paper-eight", "--set", f"name={json.dumps(name)}", *QUIET]
    before = _tree(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    label = "s.toml" if how == "file" else "paper-eight"
    assert err.startswith(f"error: {label}: name: should be ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert _tree(tmp_path) == before


def test_the_name_rule_is_the_same_for_the_python_api():
    with pytest.raises(ValidationError, match="name"):
        sc.Scenario(name="../x")
    for name in ("", ".x", "/abs", "a" * 65):
        with pytest.raises(UserError, match=r"^api: name: should be "):
            sc.validate({"name": name}, "api")
    assert sc.validate({"name": "my-run_2.v1"}, "api").name == "my-run_2.v1"
    assert sc.Scenario(name="a" * 64).name == "a" * 64


def test_the_default_output_folder_is_a_child_of_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper-eight", "--set", "name=mine.v2", *QUIET]) == 0
    (folder,) = (tmp_path / "runs").iterdir()  # QUIET's --set adds -HASH (test_default_out)
    assert folder.name.startswith("mine.v2-")
    assert _tree(tmp_path / "runs") == [
        folder.name, *(f"{folder.name}/{n}" for n in
                       ("manifest.json", "metrics.json", "scenario.toml", "timeseries.csv"))]


def test_an_output_folder_has_a_manifest_of_what_wrote_it_and_its_files(tmp_path):
    out = tmp_path / "out"
    argv = [*COMMANDS["run"], "--out", str(out)]
    assert main(argv) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["syntrack_output"] == 1 and manifest["syntrack_version"] == cli.version()
    assert manifest["command"] == shlex.join(["syntrack", *argv])
    assert datetime.fromisoformat(manifest["written_at_utc"]).utcoffset().total_seconds() == 0
    assert manifest["files"] == [{"path": n, "bytes": (out / n).stat().st_size}
                                 for n in ("metrics.json", "scenario.toml", "timeseries.csv")]


@pytest.mark.parametrize("command", COMMANDS)
def test_force_replaces_a_genuine_output_folder(command, tmp_path):
    out = tmp_path / "out"
    assert main([*COMMANDS[command], "--out", str(out)]) == 0
    assert "manifest.json" in _tree(out)
    (out / "scenario.toml").unlink()  # a listed file that is missing is no reason to refuse
    (out / "manifest.json.tmp").write_text("{")  # nor what an interrupted manifest write left
    assert main([*COMMANDS[command], "--seed", "4", "--force", "--out", str(out)]) == 0
    assert "seed = 4" in (out / "scenario.toml").read_text()
    listed = {f["path"] for f in json.loads((out / "manifest.json").read_text())["files"]}
    assert listed == {n for n in _tree(out) if (out / n).is_file()} - {"manifest.json"}
    assert _tree(tmp_path) == ["out", *(f"out/{n}" for n in _tree(out))]


MINE = [("run", "notes.txt", "notes.txt"), ("run", "mine/x.txt", "mine/"), ("run", "link", "link"),
        ("montecarlo", "notes.txt", "notes.txt"), ("compare", "notes.txt", "notes.txt"),
        ("montecarlo", "worst/notes.txt", "worst/notes.txt")]  # inside a folder of its own


@pytest.mark.parametrize("command, mine, named", MINE)
def test_force_keeps_an_output_folder_with_a_file_of_the_users(command, mine, named, tmp_path,
                                                               capsys):
    """A syntrack output with a file added by hand: --force used to delete it with the rest."""
    out = tmp_path / "out"
    assert main([*COMMANDS[command], "--out", str(out)]) == 0
    path = out / mine
    path.parent.mkdir(exist_ok=True)
    if mine == "link":
        os.symlink(out / "metrics.json", path)
    else:
        path.write_text("mine")
    before = _files(out)
    capsys.readouterr()
    assert main([*COMMANDS[command], "--seed", "4", "--force", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"error: --out {out}: holds {named}, which syntrack did not write (not in its "
                   "manifest.json); --force only replaces syntrack's own files: move it out or "
                   "choose another --out\n")
    assert _files(out) == before and _tree(tmp_path)[0] == "out"
    assert [n for n in _tree(tmp_path) if not n.startswith("out")] == []


def test_force_keeps_a_hand_made_folder_with_a_scenario_toml(tmp_path, capsys):
    """`--force` replaced any folder with scenario.toml at its top."""
    out = tmp_path / "study"
    out.mkdir()
    (out / "scenario.toml").write_text('name = "my-study"\n')
    (out / "thesis.tex").write_text("years of work")
    assert main([*COMMANDS["run"], "--force", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: --out {out}: holds thesis.tex, ")
    assert f"(rm -r {out})" in err
    assert _files(out) == {"scenario.toml": b'name = "my-study"\n', "thesis.tex": b"years of work"}


def test_an_output_of_an_older_syntrack_says_how_to_remove_it(tmp_path, capsys):
    out = tmp_path / "old run"
    assert main([*COMMANDS["run"], "--out", str(out)]) == 0
    (out / "manifest.json").unlink()  # as written before manifests
    before = _files(out)
    assert main([*COMMANDS["run"], "--force", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"error: --out {out}: holds metrics.json, and no manifest.json says that syntrack "
        "wrote it (an output of an older syntrack, or files of yours); --force only replaces a "
        f"folder syntrack wrote: look inside, then remove it by hand (rm -r '{out}') or choose "
        "another --out\n")
    assert _files(out) == before


@pytest.mark.parametrize("manifest", ["not json", '{"files": []}',
                                      '{"syntrack_output": 1, "files": [{"path": "../x"}]}'])
def test_force_keeps_a_folder_whose_manifest_is_not_syntracks(manifest, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*COMMANDS["run"], "--out", str(out)]) == 0
    (out / "manifest.json").write_text(manifest)
    before = _files(out)
    assert main([*COMMANDS["run"], "--force", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"error: --out {out}: its manifest.json is not one syntrack wrote; --force only "
        "replaces a syntrack output folder: choose another --out\n")
    assert _files(out) == before


def test_a_movie_animated_into_an_output_folder_is_listed_and_replaced_by_force(tmp_path):
    """`syntrack animate FOLDER` adds animation.gif to a run folder: listed in its manifest
    with its size, so that the next --force (make demo) replaces it with the rest."""
    out = tmp_path / "out"
    assert main([*COMMANDS["run"], "--out", str(out)]) == 0
    assert main(["animate", str(out), "--format", "gif", "--size", "160x90", "--fps", "2",
                 "--quiet"]) == 0
    files = json.loads((out / "manifest.json").read_text())["files"]
    assert {"path": "animation.gif", "bytes": (out / "animation.gif").stat().st_size} in files
    assert main([*COMMANDS["run"], "--force", "--out", str(out)]) == 0
    assert not (out / "animation.gif").exists()
