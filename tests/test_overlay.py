"""--overlay FILE: a TOML scenario fragment merged onto the scenario before --set, deeply, in
order, its keys refused as a scenario file's; on every command that takes a scenario."""

from __future__ import annotations

import json
import tomllib

import pytest

from syntrack import scenario as sc
from syntrack.cli import build_parser, main, ros_controller, ros_sim
from syntrack.cli.common import load_scenario, out_name, scenario_arguments
from syntrack.cli.ros_run import reexec_words
from syntrack.errors import UserError

MODEL = "[controller.model]\nmass_kg = 31.5\n"


@pytest.fixture
def files(tmp_path):
    """Overlay files in tmp_path: model (a mass), gains, later (the mass again), typo,
    broken."""
    texts = {"model": MODEL, "gains": "[controller]\nk_x = 3.5\nT_v_s = 0.2\n",
             "later": "[controller.model]\nmass_kg = 29.0\n",
             "typo": "[controller.model]\nmas_kg = 30.0\n", "broken": "x = [\n",
             "short": "duration_s = 2.0\n[metrics]\nsteady_from_s = 1.0\n"}
    paths = {}
    for name, text in texts.items():
        paths[name] = tmp_path / f"{name}.toml"
        paths[name].write_text(text)
    return paths


def test_an_overlay_merges_deeply_in_order_before_the_sets(files):
    base, _ = sc.load("paper-eight")
    one, label = sc.load("paper-eight", [], [files["model"]])
    assert label == "paper-eight"
    assert one.controller.model.mass_kg == 31.5
    # only that key: the rest of controller.model and of the controller is the scenario's
    assert one.controller.model.model_dump() == {**base.controller.model.model_dump(),
                                                 "mass_kg": 31.5}
    assert one.controller.k_x == base.controller.k_x and one.robot == base.robot
    both, _ = sc.load("paper-eight", [], [files["model"], files["gains"], files["later"]])
    assert both.controller.model.mass_kg == 29.0  # the later overlay wins
    assert (both.controller.k_x, both.controller.T_v_s) == (3.5, 0.2)
    with_set, _ = sc.load("paper-eight", ["controller.model.mass_kg=20"], [files["model"]])
    assert with_set.controller.model.mass_kg == 20.0  # --set after the overlays


@pytest.mark.parametrize("name, expected", [
    ("typo", r"^--overlay .*typo\.toml: controller\.model\.mas_kg: unknown key \(did you mean "
             r"'mass_kg'\?\)$"),
    ("broken", r"^--overlay .*broken\.toml: TOML syntax error: "),
    ("missing", r"^--overlay .*missing\.toml: no such file$"),
])
def test_a_bad_overlay_is_one_line_naming_the_file(files, tmp_path, name, expected):
    path = files.get(name, tmp_path / f"{name}.toml")
    with pytest.raises(UserError, match=expected) as refused:
        sc.load("paper-eight", [], [path])
    assert "\n" not in str(refused.value)


def test_an_overlay_that_is_a_folder_or_not_text_is_refused(tmp_path):
    with pytest.raises(UserError, match="is a directory, not a TOML file"):
        sc.load("paper-eight", [], [tmp_path])
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(UserError, match=r"binary\.toml: cannot read: "):
        sc.load("paper-eight", [], [tmp_path / "binary.toml"])


def test_an_error_names_the_source_of_its_key(files, tmp_path):
    """The overlay that set the key at fault; the scenario for a key the scenario or a --set
    gave."""
    with pytest.raises(UserError, match=r"^--overlay .*typo\.toml: "):
        sc.load("paper-eight", [], [files["model"], files["typo"]])
    with pytest.raises(UserError, match=r"^paper-eight: controller\.k_y: "):
        sc.load("paper-eight", ["controller.k_y=-1"], [files["gains"]])
    bad_value = tmp_path / "bad_value.toml"
    bad_value.write_text("[robot]\nmass_kg = -3.0\n")
    with pytest.raises(UserError, match=r"^--overlay .*bad_value\.toml: robot\.mass_kg: "):
        sc.load("paper-eight", [], [bad_value])
    with pytest.raises(UserError, match=r"^paper-eight: robot\.mass_kg: "):
        sc.load("paper-eight", ["robot.mass_kg=-3"], [bad_value])  # the --set's, given last


# every command that takes a scenario, as its words before the scenario (and after it)
COMMANDS = {
    "run": (["run"], []),
    "montecarlo": (["montecarlo"], ["--runs", "2"]),
    "compare": (["compare"], []),
    "tune": (["tune"], []),
    "animate": (["animate"], []),
    "export-c": (["export-c"], ["--out", "x"]),
    "export-vectors": (["export-vectors"], ["--out", "x"]),
    "show": (["show"], []),
    "score": (["score", "bag", "--scenario"], []),
    "ros controller": (["ros", "controller"], []),
    "ros sim": (["ros", "sim"], []),
    "ros run": (["ros", "run"], []),
}


@pytest.mark.parametrize("command", COMMANDS)
def test_every_scenario_command_takes_overlays_in_order(command, files):
    before, after = COMMANDS[command]
    argv = [*before, "paper-eight", "--overlay", str(files["model"]), *after, "--overlay",
            str(files["later"]), "--set", "controller.k_x=2"]
    args = build_parser().parse_args(argv)
    assert args.overlays == [str(files["model"]), str(files["later"])]
    if command == "animate":
        args.scenario = args.source
    scenario, _ = load_scenario(args)
    assert scenario.controller.model.mass_kg == 29.0 and scenario.controller.k_x == 2.0


@pytest.mark.parametrize("parse", [
    lambda argv: ros_controller.parse(argv)[0],
    lambda argv: ros_sim.parser().parse_args(argv),
])
def test_the_ros_nodes_take_the_overlays_they_are_given(parse, files):
    args = parse(["paper-eight", "--overlay", str(files["model"])])
    assert load_scenario(args)[0].controller.model.mass_kg == 31.5


def test_the_command_words_carry_the_overlays(files, tmp_path):
    argv = ["ros", "run", "paper-eight", "--overlay", "model.toml", "--set", "seed=3"]
    args = build_parser().parse_args(argv)
    assert scenario_arguments(args) == ["paper-eight", "--overlay", "model.toml", "--set",
                                        "seed=3"]
    again = build_parser().parse_args(reexec_words(args, tmp_path / "x"))
    assert again.overlays == ["model.toml"]


def test_an_overlay_gives_the_default_folder_its_hash(files):
    args = build_parser().parse_args(["run", "paper-eight", "--overlay", str(files["model"])])
    scenario, _ = load_scenario(args)
    plain = build_parser().parse_args(["run", "paper-eight"])
    assert out_name(plain, load_scenario(plain)[0]) == "paper-eight"
    assert out_name(args, scenario).startswith("paper-eight-") and out_name(args, scenario) != (
        out_name(args, load_scenario(build_parser().parse_args(
            ["run", "paper-eight", "--overlay", str(files["later"])]))[0]))


def test_run_writes_the_overlays_effect_in_its_resolved_scenario(files, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "paper-eight", "--overlay", str(files["short"]), "--overlay",
                 str(files["model"]), "--no-plots", "--quiet", "--out", str(out)])
    assert code == 0
    written = tomllib.loads((out / "scenario.toml").read_text())
    assert written["controller"]["model"]["mass_kg"] == 31.5 and written["duration_s"] == 2.0
    # the folder reproduces the run without the overlays
    again = tmp_path / "again"
    assert main(["run", str(out / "scenario.toml"), "--no-plots", "--quiet", "--out",
                 str(again)]) == 0
    assert (again / "metrics.json").read_bytes() == (out / "metrics.json").read_bytes()


def test_montecarlo_takes_overlays_and_its_replay_names_them(files, tmp_path, capsys):
    out = tmp_path / "mc"
    code = main(["montecarlo", "paper-eight", "--overlay", str(files["short"]), "--overlay",
                 str(files["model"]), "--runs", "2", "--no-plots", "--quiet", "--out",
                 str(out)])
    assert code == 0
    written = tomllib.loads((out / "scenario.toml").read_text())
    assert written["controller"]["model"]["mass_kg"] == 31.5
    replay = json.loads((out / "summary.json").read_text())["worst_run"]["replay"]
    assert replay[:7] == ["syntrack", "run", "paper-eight", "--overlay", str(files["short"]),
                          "--overlay", str(files["model"])]


@pytest.mark.parametrize("command", ["run", "compare", "show"])
def test_a_bad_overlay_on_the_command_line_is_one_line_exit_2(command, files, tmp_path,
                                                              capsys):
    code = main([command, "paper-eight", "--overlay", str(files["typo"]), "--out",
                 str(tmp_path / "x")] if command != "show" else
                [command, "paper-eight", "--overlay", str(files["typo"])])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "typo.toml: controller.model.mas_kg: unknown key" in err
    assert not (tmp_path / "x").exists()


def test_animate_refuses_overlays_on_a_folder(files, tmp_path, capsys):
    folder = tmp_path / "run"
    assert main(["run", "paper-eight", "--overlay", str(files["short"]), "--no-plots",
                 "--quiet", "--out", str(folder)]) == 0
    code = main(["animate", str(folder), "--overlay", str(files["model"])])
    assert code == 2
    assert "--overlay, --set, --seed and --no-disturbance apply to a scenario" in (
        capsys.readouterr().err)
