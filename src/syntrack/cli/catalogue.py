"""`syntrack scenarios` and `syntrack show`: the built-in scenarios, and one resolved."""

from __future__ import annotations

import sys

from syntrack.cli.common import EXIT_OK, add_scenario_options, load_scenario


def add_parsers(sub) -> None:
    lst = sub.add_parser("scenarios", help="list the built-in scenarios",
                         description="List the built-in scenarios with their descriptions.")
    lst.set_defaults(handler=cmd_scenarios)

    show = sub.add_parser("show", help="print a scenario fully resolved, as TOML",
                          description="Print a scenario with every key resolved, as TOML.")
    add_scenario_options(show)
    show.set_defaults(handler=cmd_show)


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
