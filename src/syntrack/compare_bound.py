"""`compare --bound DIR`: a `syntrack bound` output folder as the comparison's yardstick.

The bound is one realisation's optimum (its scenario's seed S, docs/optimal.md), so with
--bound compare runs each controller once on that realisation: seed S itself, as `bound` and
`syntrack run` use it (not montecarlo.run_seed(S, 0), compare's first seed otherwise). The
folder must have been made for the same scenario: its resolved scenario.toml, loaded again,
must equal compare's resolved scenario in every table but [controller] (which compare
replaces for each kind, and which changes only the bound's warm start, not its problem), the
seed included; the first key that differs is named. Each controller's "× bound" is its steady
position RMSE over the bound's (NaN for a kind on the kinematic plant, which neither feels
the torque limit nor the torque noise, and for a diverged run).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from syntrack.errors import UserError

BOUND_FILE = "bound.json"  # what `syntrack bound` writes (optimal.report.write_bound)
RESOLVED_FILE = "scenario.toml"
RATIOS_FILE = "ratio_to_bound.json"  # what compare --bound adds to its output folder
RATIO_COLUMN = "ratio_to_bound"  # comparison.csv's column, "× bound" in the tables
UNCOMPARED = ("controller",)  # the scenario's tables that may differ from the bound's


@dataclass(frozen=True)
class Yardstick:
    """A bound read for a comparison: its folder, its seed and its steady RMSE [m]."""

    folder: Path
    seed: int
    steady_rmse_m: float

    def ratio(self, steady_rmse_m: float) -> float:
        """A controller's steady RMSE over the bound's; NaN where it has none."""
        return steady_rmse_m / self.steady_rmse_m if math.isfinite(steady_rmse_m) else math.nan


def first_difference(ours, theirs, key: str = "") -> tuple[str, object, object] | None:
    """(dotted key, our value, theirs) of the first place two scenario dumps differ, or None."""
    if isinstance(ours, dict) and isinstance(theirs, dict):
        for name in sorted(set(ours) | set(theirs)):
            found = first_difference(ours.get(name), theirs.get(name),
                                     f"{key}.{name}" if key else name)
            if found is not None:
                return found
        return None
    return None if ours == theirs else (key, ours, theirs)


def read_yardstick(folder: Path, scenario) -> Yardstick:
    """The bound in folder, checked against compare's resolved scenario; UserError (one line)
    where it is no bound folder or was made for another scenario or seed."""
    from syntrack import scenario as sc

    where = f"compare --bound {folder}"
    if not (folder / BOUND_FILE).is_file() or not (folder / RESOLVED_FILE).is_file():
        raise UserError(f"{where}: no {BOUND_FILE} and {RESOLVED_FILE} there (the output "
                        "folder of `syntrack bound`)")
    try:
        content = json.loads((folder / BOUND_FILE).read_text())
        rmse = float(content["steady_rmse_m"])
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{where}: {BOUND_FILE} is not bound's ({exc})") from None
    if not (math.isfinite(rmse) and rmse > 0):
        raise UserError(f"{where}: {BOUND_FILE}: steady_rmse_m {rmse!r} is no yardstick")
    theirs, _ = sc.load(str(folder / RESOLVED_FILE))
    ours_dump, theirs_dump = scenario.model_dump(), theirs.model_dump()
    for table in UNCOMPARED:
        ours_dump.pop(table, None)
        theirs_dump.pop(table, None)
    found = first_difference(ours_dump, theirs_dump)
    if found is not None:
        key, mine, its = found
        raise UserError(f"{where}: made for another scenario: {key} = {its!r} there, {mine!r} "
                        "here (every table but [controller] must match, the seed included)")
    return Yardstick(folder, int(theirs.seed), rmse)


def ratio_cell(row: dict) -> str:
    """A table's "× bound" cell of a comparison row: 3 digits, "–" where there is none."""
    ratio = row[RATIO_COLUMN]
    return f"{ratio:.3g}" if math.isfinite(ratio) else "–"


def ratios_content(table: list[dict], yardstick: Yardstick, scenario_name: str) -> dict:
    """ratio_to_bound.json: the bound, and each controller's steady RMSE and ratio to it."""
    def finite(value):
        return float(value) if math.isfinite(value) else None

    return {
        "scenario": scenario_name, "seed": yardstick.seed, "bound": str(yardstick.folder),
        "bound_steady_rmse_m": yardstick.steady_rmse_m,
        "meaning": ("each controller's steady position RMSE on the bound's realisation over "
                    "the clairvoyant optimum's (a locally optimal, non-causal yardstick, not a "
                    "certified lower bound)"),
        "controllers": [{"controller": row["controller"],
                         "steady_rmse_m": finite(row["steady.rmse_position_m.mean"]),
                         RATIO_COLUMN: finite(row[RATIO_COLUMN])} for row in table],
    }
