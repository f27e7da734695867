"""Without --out, a command that changes the scenario (--no-disturbance, --seed, --set) writes
into a folder of its own under runs/, and the same command into the same one (the --resume of
a sharded study's default folder is in tests/needs_cluster/test_resume.py)."""

import hashlib

from syntrack.cli import main

QUIET = ["--no-plots", "--quiet"]
TINY = 'name = "tiny"\nduration_s = 2.0\n[metrics]\nsteady_from_s = 1.0\n'


def _tiny(tmp_path, monkeypatch) -> str:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY)
    return "tiny.toml"


def _folders(tmp_path):
    return sorted(p.name for p in (tmp_path / "runs").iterdir())


def test_paper_square_without_disturbance_does_not_collide_with_paper_square(
        tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper-square", *QUIET]) == 0
    assert main(["run", "paper-square", "--no-disturbance", *QUIET]) == 0
    assert _folders(tmp_path) == ["paper-square", "paper-square-no-disturbance"]


def test_the_same_command_twice_maps_to_the_same_folder(tmp_path, monkeypatch, capsys):
    tiny = _tiny(tmp_path, monkeypatch)
    assert main(["run", tiny, "--seed", "3", *QUIET]) == 0
    capsys.readouterr()
    assert main(["run", tiny, "--seed", "3", *QUIET]) == 2
    assert "runs/tiny-seed-3" in capsys.readouterr().err
    assert main(["run", tiny, "--seed", "3", "--force", *QUIET]) == 0
    assert _folders(tmp_path) == ["tiny-seed-3"]


def test_seed_and_set_variants_get_distinct_folders(tmp_path, monkeypatch):
    tiny = _tiny(tmp_path, monkeypatch)
    for extra in ([], ["--seed", "3"], ["--seed", "4"], ["--no-disturbance", "--seed", "3"],
                  ["--set", "controller.k_x=2.0"], ["--set", "controller.k_x=3.0"],
                  ["--set", "name=other"]):
        assert main(["run", tiny, *extra, *QUIET]) == 0, extra
    hashed = [n for n in _folders(tmp_path) if n.startswith("tiny-") and "seed" not in n
              and "disturbance" not in n]
    assert len(hashed) == 2
    for name in hashed:  # the suffix is the sha256 of the folder's scenario.toml
        toml = (tmp_path / "runs" / name / "scenario.toml").read_bytes()
        assert name == "tiny-" + hashlib.sha256(toml).hexdigest()[:8]
    assert sorted(set(_folders(tmp_path)) - set(hashed)) == [
        "other", "tiny", "tiny-no-disturbance-seed-3", "tiny-seed-3", "tiny-seed-4"]


def test_compare_folders_follow_the_rule_too(tmp_path, monkeypatch):
    tiny = _tiny(tmp_path, monkeypatch)
    assert main(["compare", tiny, "--controllers", "cascade-pi", *QUIET]) == 0
    assert main(["compare", tiny, "--controllers", "cascade-pi", "--seed", "2", *QUIET]) == 0
    assert _folders(tmp_path) == ["tiny-compare", "tiny-seed-2-compare"]
