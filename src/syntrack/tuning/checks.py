"""`tune --check`: the held-out runs repeated on other scenarios, initial against tuned gains.

A check is `SCENARIO [--set KEY=VALUE ...]` (one command-line argument, split like a shell
line): a built-in name or a TOML file with its own overrides; the tune's --set, --seed and
--no-disturbance do not apply to it. Its controller must be the tuned kind; its other gains
stay as the check scenario has them. Both gain sets run on the tune's held-out runs (the same
seeds, so the same noise streams; each `--vary` is re-read against the check scenario, so a
relative spec is relative to its values there, and --vary-from's draws are the same), in one
batched call, like the tune's own held-out check (validation.held_out).
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass

from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.montecarlo.packing import check_first_run
from syntrack.montecarlo.sampling import Variation, parse_variation
from syntrack.scenario import Scenario, Setup, load
from syntrack.tuning.objective import Objective
from syntrack.tuning.validation import HeldOut, held_out


@dataclass(frozen=True)
class Check:
    """One --check: its text as given, the scenario, its Setup and the tune's --vary on it."""

    text: str
    scenario: Scenario
    setup: Setup
    variations: list[Variation]


def _split(text: str) -> tuple[str, list[str]]:
    where = f"--check {text!r}"
    try:
        words = shlex.split(text)
    except ValueError as exc:
        raise UserError(f"{where}: {exc}") from None
    if not words:
        raise UserError(f"{where}: expected SCENARIO [--set KEY=VALUE ...]")
    source, rest, overrides = words[0], words[1:], []
    while rest:
        if rest[0] != "--set" or len(rest) < 2:
            raise UserError(f"{where}: expected SCENARIO [--set KEY=VALUE ...], got "
                            f"{rest[0]!r}")
        overrides.append(rest[1])
        rest = rest[2:]
    return source, overrides


def load_check(text: str, kind: str, varies: tuple[str, ...], master_seed: int,
               learned: tuple[Variation, ...] = ()) -> Check:
    """Read and check one --check before anything runs (one-line UserError naming it);
    `learned`: the --vary-from variations, absolute, so the same on the check scenario."""
    source, overrides = _split(text)
    try:
        scenario, label = load(source, overrides)
        there = registry.get(scenario.controller.kind).name
        if there != registry.get(kind).name:
            raise UserError(f"its controller is {there}, not the tuned {kind}")
        setup = Setup.of(scenario, label)
        setup.transcendentals_used()
        variations = [parse_variation(v, scenario) for v in varies] + list(learned)
        check_first_run(setup, variations, master_seed)
    except UserError as exc:
        raise UserError(f"--check {text!r}: {exc}") from None
    return Check(text, scenario, setup, variations)


def run_check(check: Check, objective: Objective, master_seed: int, n_runs: int,
              gain_sets: dict[str, dict[str, float]], executor=None) -> HeldOut:
    """Every gain set on the check scenario's n_runs held-out runs (see the module docstring);
    with an (entered) executor, in slices there, as pipeline.tune does."""
    setup = check.setup
    if executor is not None:
        from syntrack.campaign.batches import OnExecutor

        setup = OnExecutor(setup, executor, f"--check {check.text}", raise_lost=False)
    return held_out(setup, check.variations, objective, master_seed, n_runs, gain_sets)
