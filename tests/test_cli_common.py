"""cli.common's helpers that every command uses: its parser, its command words and the writing
of its results."""

from __future__ import annotations

import argparse
import errno
from pathlib import Path

import pytest

from syntrack.cli.common import (
    Parser,
    add_command,
    add_scenario_options,
    scenario_arguments,
    writing,
)
from syntrack.errors import UserError


def _handler(args) -> int:
    return 0


def test_add_command_declares_the_parser_and_its_handler():
    parser = Parser(prog="syntrack")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = add_command(sub, "thing", _handler, "do a thing", "Do a thing, at length.")
    add_scenario_options(p)
    assert p.description == "Do a thing, at length."
    assert "do a thing" in parser.format_help()
    assert parser.parse_args(["thing", "paper-eight"]).handler is _handler


def test_scenario_arguments_as_given():
    args = argparse.Namespace(scenario="my run.toml", overrides=["a=1", "b=x y"], seed=7,
                              no_disturbance=True)
    assert scenario_arguments(args) == ["my run.toml", "--set", "a=1", "--set", "b=x y",
                                        "--seed", "7", "--no-disturbance"]
    args = argparse.Namespace(scenario="paper-eight", overrides=[], seed=None,
                              no_disturbance=False)
    assert scenario_arguments(args) == ["paper-eight"]


def test_writing_says_an_oserror_in_one_line_and_lets_the_rest_through():
    with pytest.raises(UserError) as refused:
        with writing(Path("runs/x")):
            raise OSError(errno.ENOSPC, "No space left on device")
    assert str(refused.value) == "--out runs/x: cannot write: No space left on device"
    assert refused.value.__cause__ is None and refused.value.__suppress_context__
    with pytest.raises(KeyboardInterrupt), writing(Path("runs/x")):
        raise KeyboardInterrupt
