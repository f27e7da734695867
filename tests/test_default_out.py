"""Without --out, a command that changes the scenario (--no-disturbance, --seed, --set) writes
into a folder of its own under runs/, and the same command into the same one (issue 23)."""

import hashlib

from syntrack.campaign import executor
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


class InterruptedAfter(executor.InProcess):
    """In this process, then a Ctrl-C once `n` chunks are done."""

    def __init__(self, n: int):
        self.n = n

    def run(self, task, items, *args, describe=str):
        for k, done in enumerate(super().run(task, items, *args, describe=describe)):
            if k == self.n:
                raise KeyboardInterrupt
            yield done


def test_montecarlo_resume_finds_the_interrupted_studys_default_folder(tmp_path, monkeypatch):
    tiny = _tiny(tmp_path, monkeypatch)
    study = ["montecarlo", tiny, "--runs", "4", "--seed", "5", *QUIET]
    monkeypatch.setattr(executor, "executor", lambda workers, scheduler: InterruptedAfter(1))
    assert main([*study, "--workers", "2", "--chunk-runs", "2"]) == 130
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert _folders(tmp_path) == ["tiny-seed-5-montecarlo"]
    assert main([*study, "--resume"]) == 0
    assert _folders(tmp_path) == ["tiny-seed-5-montecarlo"]
    assert (tmp_path / "runs/tiny-seed-5-montecarlo/summary.json").read_text().count(
        '"complete": true') == 1
