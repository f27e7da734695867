"""`syntrack scenarios` and `syntrack show`: the built-in scenarios, and one resolved."""

from __future__ import annotations

import sys

from syntrack.cli.common import EXIT_OK, add_command, add_scenario_options, load_scenario


def add_parsers(sub) -> None:
    add_command(sub, "scenarios", cmd_scenarios, "list the built-in scenarios",
                "List the built-in scenarios with their descriptions.")
    show = add_command(sub, "show", cmd_show, "print a scenario fully resolved, as TOML",
                       "Print a scenario with every key resolved, as TOML.")
    add_scenario_options(show)


def cmd_scenarios(args) -> int:
    from syntrack.scenario import builtin_scenarios

    items = builtin_scenarios()
    width = max(map(len, items))
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def cmd_show(args) -> int:
    scenario, _ = load_scenario(args)
    sys.stdout.write(scenario.to_toml())
    return EXIT_OK
