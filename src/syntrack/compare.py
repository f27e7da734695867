"""Controllers side by side: the same scenario, seeds and torque budget for each.

Each controller keeps the scenario's kinematic gains (k_x, k_y, k_theta) and model overrides,
so only the inner loop differs; its own inner-loop gains take their documented defaults
(docs/baselines.md). `kinematic-ideal` runs on the kinematic plant, without torque noise (it
applies no torques); every other controller on the scenario's plant (the dynamic model, or
MuJoCo: `--set plant=mujoco`). Run i of every controller uses the seed
`montecarlo.run_seed(S, i)`, S the scenario's seed, so each row aggregates runs that
`syntrack run SCENARIO --set controller.kind=K --seed SEED` repeats one by one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from syntrack.censoring import NOT_RECOVERED
from syntrack.controllers import registry
from syntrack.counts import counted
from syntrack.errors import UserError
from syntrack.metrics import METRIC_NAMES, WINDOWS
from syntrack.montecarlo.sampling import run_seed
from syntrack.name_lists import parse_names
from syntrack.results import RunResult
from syntrack.scenario import CONTROLLER_KINDS, Scenario, Setup, validate

CONTROLLERS = tuple(registry.compared())  # each registered kind's compare_name, in its order
SUMMARY_METRICS = (
    ("steady.rmse_position_m", "steady RMSE [m]"),
    ("steady.max_position_error_m", "steady max error [m]"),
    ("steady.rmse_heading_rad", "steady heading RMSE [rad]"),
    ("whole.max_abs_wheel_torque_Nm", "max torque [N m]"),
    ("whole.control_effort_N2m2s", "effort [N^2 m^2 s]"),
    ("max_recovery_time_s", "slowest recovery [s]"),
)


def _refused_when_shaped(name: str) -> bool:
    """A kind that fixes finite-difference derivatives: on a shaped scenario the inner loop
    takes the shaped command's exact rate, so it would be another kind under its own name (and
    the scenario refuses it)."""
    return registry.get(name).fixed.get("derivative") == "finite-difference"


def default_controllers(scenario: Scenario) -> list[str]:
    """CONTROLLERS, less those refused on a shaped scenario (cascade-synergetic-fd)."""
    return [n for n in CONTROLLERS if not (scenario.shaping.enabled and _refused_when_shaped(n))]


def controllers_help() -> str:
    """The --controllers help: the default set, from the registry."""
    names = ", ".join(f"{n} (not on a shaped scenario)" if _refused_when_shaped(n) else n
                      for n in CONTROLLERS)
    return f"controller kinds, comma-separated (default: all of {names})"


def parse_controllers(text: str | None) -> list[str] | None:
    """`a,b,...` -> names, each a known controller; None -> None (default_controllers)."""
    if text is None:
        return None
    return parse_names(text, "--controllers", "controller kinds", "controller",
                       lambda n: None if n in CONTROLLER_KINDS
                       else f"is not one of {', '.join(CONTROLLERS)}")


def title(scenario: Scenario) -> str:
    """The comparison's title: the scenario's name and its wheel-torque limit (or none)."""
    limit_Nm = scenario.robot.max_wheel_torque_Nm
    limit = f"wheel-torque limit {limit_Nm:g} N m" if math.isfinite(limit_Nm) else "no torque limit"
    return f"{scenario.name}, {limit}"


def scenario_for(scenario: Scenario, name: str, label: str) -> Scenario:
    """The scenario with controller `name` (common gains and model kept) and its plant: the
    kinematic plant, without torque noise, for `kinematic-ideal`, else the scenario's (dynamic
    if it was kinematic)."""
    raw = scenario.model_dump()
    old = raw["controller"]
    new = {"kind": name, "k_x": old["k_x"], "k_y": old["k_y"], "k_theta": old["k_theta"]}
    kinematic = not registry.get(name).produces_torque
    if not kinematic and "model" in old:
        new["model"] = {k: v for k, v in old["model"].items() if v is not None}
    raw["controller"] = new
    if kinematic:
        raw["plant"] = "kinematic"
        # it never applies torques, so torque noise would do nothing (and is refused there)
        raw["disturbance"]["torque_noise"]["enabled"] = False
    elif raw["plant"] == "kinematic":
        raw["plant"] = "dynamic"
    return validate(raw, label)


@dataclass(frozen=True)
class Comparison:
    """Per controller: the rows of its runs, and its first run recorded (for figures)."""

    names: list[str]
    seeds: list[int]
    rows: dict[str, list[dict]]
    examples: dict[str, RunResult]
    torque_free: set[str]  # controllers on the kinematic plant: no torque metrics

    def table(self) -> list[dict]:
        """One row per controller: mean and std over the runs of every metric."""
        out = []
        for name in self.names:
            rows = self.rows[name]
            row = {"controller": name, "runs": len(rows),
                   "diverged": sum(r["diverged"] for r in rows)}
            ok = [r for r in rows if not r["diverged"]]
            for key in [f"{w}.{m}" for w in WINDOWS for m in METRIC_NAMES] + [
                    "max_recovery_time_s"]:
                if name in self.torque_free and ("torque" in key or "effort" in key):
                    row[f"{key}.mean"] = row[f"{key}.std"] = math.nan  # no torques there
                    continue
                values = np.array([np.nan if r[key] is None else r[key] for r in ok], float)
                values = values[np.isfinite(values)]
                row[f"{key}.mean"] = float(values.mean()) if values.size else math.nan
                row[f"{key}.std"] = float(values.std(ddof=1)) if values.size > 1 else 0.0
            row["unrecovered_slips"] = int(sum(r["unrecovered_slips"] for r in ok))
            row["unrecovered_runs"] = sum(r["unrecovered_slips"] > 0 for r in ok)
            if row["unrecovered_runs"]:  # censored: a mean of the recovered ones looks better
                row["max_recovery_time_s.mean"] = row["max_recovery_time_s.std"] = math.nan
            out.append(row)
        return out


def run_comparison(scenario: Scenario, label: str, names: list[str], n_runs: int,
                   executor=None) -> Comparison:
    """Simulate n_runs seeds of the scenario for each controller (metrics in the loop). With
    an (entered) executor (campaign.executor), every controller's runs after the first (which
    is recorded here, for the figures) are slices run there together: the same rows."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise UserError(f"--runs: expected an integer >= 1, got {n_runs!r}")
    seeds = [run_seed(scenario.seed, i) for i in range(n_runs)]
    rows, examples, torque_free = {}, {}, set()
    setups = {name: Setup.of(scenario_for(scenario, name, label), label) for name in names}
    for name, setup in setups.items():  # "poly" where a controller's runs cannot: before any
        try:
            setup.transcendentals_used()
        except UserError as exc:
            raise UserError(f"{name}: {exc}") from None
    for name, setup in setups.items():
        first = setup.simulate_batch(record=True, seed=seeds[0])  # recorded for the figures
        examples[name] = first.run(0)
        rows[name] = first.metric_rows()
        if not setup.controller.produces_torque:
            torque_free.add(name)
    if n_runs > 1:
        rest = [{"seed": seeds[1:]} for _ in names]
        if executor is None:
            batches = [setups[n].simulate_batch(record=False, **c)
                       for n, c in zip(names, rest, strict=True)]
        else:
            from syntrack.campaign.batches import simulate

            batches = simulate(executor, [setups[n] for n in names], rest, lambda b, part: (
                f"the comparison of {scenario.name} with seed {scenario.seed}: {names[b]}, runs "
                f"{part.start + 1}..{part.stop}"))
        for name, batch in zip(names, batches, strict=True):
            rows[name] += batch.metric_rows()
    return Comparison(names, seeds, rows, examples, torque_free)


def _fmt(row: dict, key: str) -> str:
    """A table cell: the metric's mean ± std over the row's runs, "not recovered" for a
    recovery time some runs never reached, "–" for none."""
    if key == "max_recovery_time_s" and row["unrecovered_runs"]:
        return NOT_RECOVERED
    mean, std = row[f"{key}.mean"], row[f"{key}.std"]
    if not math.isfinite(mean):
        return "–"
    return f"{mean:.4g} ± {std:.2g}" if row["runs"] > 1 else f"{mean:.4g}"


def markdown(comparison: Comparison, title: str) -> str:
    """The comparison as a markdown table: one row per controller, every metric's mean ± std."""
    table = comparison.table()
    keys = [f"{w}.{m}" for w in WINDOWS for m in METRIC_NAMES] + ["max_recovery_time_s"]
    lines = [f"# {title}", "",
             f"{counted(len(comparison.seeds), 'run')} per controller, seeds "
             f"{comparison.seeds[:3]}{' ...' if len(comparison.seeds) > 3 else ''}; "
             "mean ± std over the runs that did not diverge.", "",
             "| controller | diverged | unrecovered slips | " + " | ".join(keys) + " |",
             "|---|---:|---:|" + "---:|" * len(keys)]
    for row in table:
        cells = [_fmt(row, k) for k in keys]
        lines.append(f"| {row['controller']} | {row['diverged']} | {row['unrecovered_slips']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def summary_lines(comparison: Comparison) -> list[str]:
    """A compact text table of the main metrics, for the terminal."""
    table = comparison.table()
    width = max(len(n) for n in comparison.names)
    head = f"  {'controller':<{width}}" + "".join(f" {label:>26}" for _, label in SUMMARY_METRICS)
    lines = [head]
    for row in table:
        cells = "".join(f" {_fmt(row, k):>26}" for k, _ in SUMMARY_METRICS)
        flag = f"  ({row['diverged']} diverged)" if row["diverged"] else ""
        lines.append(f"  {row['controller']:<{width}}{cells}{flag}")
    return lines


# --- compare --tune: each controller tuned with the same budget, then held out together ----


def tunable(scenario: Scenario, names: list[str]) -> list[str]:
    """The controllers `compare --tune` tunes: those that apply torques (kinematic-ideal runs
    on another plant, without torque noise, limits or masses, so no common budget reaches it)."""
    return [n for n in names if registry.get(n).produces_torque]


@dataclass(frozen=True)
class TunedComparison:
    """Per controller, its whole tune (syntrack.tuning.pipeline.Tuned), in `names` order."""

    names: list[str]
    tunes: dict

    def table(self) -> list[dict]:
        """One row per controller: the held-out statistics of the objective, initial and
        tuned, the certificate's bound and the tuned gains."""
        rows = []
        for name in self.names:
            t = self.tunes[name]
            h = t.held_out
            row = {"controller": name, "metric": t.prepared.objective.metric,
                   "held_out_runs": h.runs, "generations": len(t.search.history)}
            for which in ("initial", "tuned"):
                s = h.summaries[which]
                row[f"{which}.diverged"] = s["diverged"]
                for stat in ("mean", "p50", "p95", "max"):
                    row[f"{which}.{stat}"] = s[stat]
                row[f"{which}.certified_bound"] = h.certificates[which].bound
            row["improvement.p95"] = h.improvement("p95")
            for gain, value in t.search.tuned.gains.items():
                row[f"gain.{gain}"] = value
            rows.append(row)
        return rows


def run_tuned_comparison(scenario: Scenario, label: str, names: list[str], request,
                         progress=None, interrupts: tuple = (KeyboardInterrupt,),
                         executor=None) -> TunedComparison:
    """Tune each controller of `names` on its compare scenario (scenario_for) with the same
    request (objective, constraints, --vary, budget) and seed, so the same generations' runs
    and the same held-out runs; all its gains are tuned. Every request is checked before the
    first tune starts. `progress(name, row)` after each generation; `executor`: see
    pipeline.tune."""
    from syntrack.tuning import pipeline

    prepared = {}
    for n in names:  # every request, "poly" where a controller's runs cannot included
        try:
            prepared[n] = pipeline.prepare(scenario_for(scenario, n, label), label, request)
        except UserError as exc:
            raise UserError(f"{n}: {exc}") from None
    tunes = {}
    for n in names:
        show = None if progress is None else (lambda row, n=n: progress(n, row))
        tunes[n] = pipeline.tune(prepared[n], show, interrupts, executor)
        if tunes[n].search.interrupted is not None:
            raise tunes[n].search.interrupted
    return TunedComparison(list(names), tunes)


def tuned_markdown(comparison: TunedComparison, title: str) -> str:
    """The tuned comparison as a markdown table."""
    first = comparison.tunes[comparison.names[0]]
    r, metric = first.prepared.request, first.prepared.objective.metric
    lines = [f"# {title}, each controller tuned", "",
             f"Each controller's gains tuned by `syntrack tune`: {r.stat} of {metric}, "
             f"{counted(r.generations, 'generation')} at most x "
             f"{counted(r.runs_per_candidate, 'run')} per candidate, the same seeds; then "
             f"initial and tuned gains on the same {counted(first.held_out.runs, 'held-out run')}"
             " (the certified bound: in at least 95 % of "
             "runs at 99 % confidence, Clopper-Pearson).", "",
             "| controller | initial p95 | tuned mean | tuned p50 | tuned p95 | tuned max | "
             "certified bound | diverged (tuned) | tuned gains |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|"]

    def cell(v):
        return "–" if v is None or not math.isfinite(v) else f"{v:.4g}"

    for row in comparison.table():
        gains = ", ".join(f"{k[5:]} = {v:.3g}" for k, v in row.items() if k.startswith("gain."))
        lines.append(f"| {row['controller']} | {cell(row['initial.p95'])} | "
                     f"{cell(row['tuned.mean'])} | {cell(row['tuned.p50'])} | "
                     f"{cell(row['tuned.p95'])} | {cell(row['tuned.max'])} | "
                     f"{cell(row['tuned.certified_bound'])} | {row['tuned.diverged']} | "
                     f"{gains} |")
    return "\n".join(lines) + "\n"
