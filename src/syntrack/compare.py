"""Controllers side by side: the same scenario, seeds and torque budget for each.

Each controller keeps the scenario's kinematic gains (k_x, k_y, k_theta) and model overrides,
so only the inner loop differs; its own inner-loop gains take their documented defaults
(docs/baselines.md). `kinematic-ideal` runs on the kinematic plant, without torque noise (it
applies no torques); every other controller on the scenario's plant (the dynamic model, or
MuJoCo: `--set plant=mujoco`). Run i of every controller uses the seed
`montecarlo.run_seed(S, i)`, S the scenario's seed, so each row aggregates runs that
`syntrack run SCENARIO --set controller.kind=K --seed SEED` repeats one by one.

A kind stepped from Python (the registry's `python_period`: cascade-nmpc, not in the default
set, asked for with --controllers) runs its seeds in syntrack.nmpc.loop, on the same packed
batch, plant, noise, slips and metrics; its rows add the median and p99 wall time of one solve
(`Comparison.compute`, written to compute.json too), and say that it is not in the C library
or the fast loop. The table gains those columns only when such a kind is compared.
With --bound DIR (compare_bound.py), the table gains "× bound", on the bound's realisation.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np

from syntrack.censoring import NOT_RECOVERED
from syntrack.compare_bound import RATIO_COLUMN, ratio_cell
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
COMPUTE_KEYS = ("solve_time_ms.p50", "solve_time_ms.p99", "solves", "failed_solves")
PYTHON_STEPPED = "stepped from Python each period: not in the C library or the fast loop"


def python_stepped(name: str) -> bool:
    """Whether kind `name` runs in Python (registry python_period), not the compiled loop."""
    return not registry.get(name).in_fast_loop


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


def parse_gains(items: list[str] | None, names: list[str]) -> dict[str, dict]:
    """--gain KIND.NAME=VALUE items -> {kind: {gain name: value}}, each kind one of `names`
    (the compared ones); the values are checked when the kind's scenario is (scenario_for)."""
    out: dict[str, dict] = {}
    for item in items or ():
        key, eq, text = item.partition("=")
        kind, dot, gain_name = key.rpartition(".")
        if not (eq and dot and kind and gain_name):
            raise UserError(f"--gain: expected KIND.NAME=VALUE, got {item!r}")
        if kind not in names:
            raise UserError(f"--gain: {kind!r} is not one of the compared controllers "
                            f"({', '.join(names)})")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        out.setdefault(kind, {})[gain_name] = value
    return out


def scenario_for(scenario: Scenario, name: str, label: str, gains: dict | None = None
                 ) -> Scenario:
    """The scenario with controller `name` (common gains and model kept, `gains` its own
    table's values) and its plant: the kinematic plant, without torque noise, for
    `kinematic-ideal`, else the scenario's (dynamic if it was kinematic)."""
    raw = scenario.model_dump()
    old = raw["controller"]
    new = {"kind": name, "k_x": old["k_x"], "k_y": old["k_y"], "k_theta": old["k_theta"],
           **(gains or {})}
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
    compute: dict[str, dict] = dataclasses.field(default_factory=dict)  # COMPUTE_KEYS, by name
    yardstick: object = None  # compare --bound: a compare_bound.Yardstick, else None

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
            if self.compute:  # only then: the compiled kinds' table stays as it was
                times = self.compute.get(name, {})
                row |= {k: times.get(k, math.nan) for k in COMPUTE_KEYS}
                row["runs_in"] = PYTHON_STEPPED if name in self.compute else "compiled loop"
            if self.yardstick is not None:  # not for the kinematic plant: no torque limit there
                row[RATIO_COLUMN] = math.nan if name in self.torque_free else (
                    self.yardstick.ratio(row["steady.rmse_position_m.mean"]))
            out.append(row)
        return out


def run_comparison(scenario: Scenario, label: str, names: list[str], n_runs: int,
                   executor=None, gains: dict | None = None, yardstick=None) -> Comparison:
    """Simulate n_runs seeds of the scenario for each controller (metrics in the loop). With
    an (entered) executor (campaign.executor), every controller's runs after the first (which
    is recorded here, for the figures) are slices run there together: the same rows. gains:
    parse_gains', each kind's own gains set. yardstick (compare_bound.read_yardstick): one
    run, on its seed (the scenario's own), and the "× bound" column."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 1:
        raise UserError(f"--runs: expected an integer >= 1, got {n_runs!r}")
    if yardstick is not None and n_runs != 1:
        raise UserError(f"compare --bound: the bound is one realisation (seed "
                        f"{yardstick.seed}): one run per controller, not --runs {n_runs}")
    seeds = [yardstick.seed] if yardstick else [run_seed(scenario.seed, i) for i in range(n_runs)]
    rows, examples = {}, {}
    gains = gains or {}
    setups = {name: Setup.of(scenario_for(scenario, name, label, gains.get(name)), label)
              for name in names}
    for name, setup in setups.items():  # "poly" where a controller's runs cannot: before any
        try:
            setup.transcendentals_used()
        except UserError as exc:
            raise UserError(f"{name}: {exc}") from None
    stepped = [n for n in names if python_stepped(n)]
    compiled = [n for n in names if n not in stepped]
    compute = {}
    if stepped:  # refused before anything runs where the optimal extra is missing
        from syntrack.casadi_plant import import_casadi
        from syntrack.nmpc import EXTRA_MISSING
        from syntrack.nmpc.loop import simulate_setup

        import_casadi(EXTRA_MISSING)
    for name in stepped:  # every seed here, one after the other
        batch, times = simulate_setup(setups[name], record=True, seed=seeds)
        examples[name], rows[name] = batch.run(0), batch.metric_rows()
        compute[name] = times.summary()
    for name in compiled:
        first = setups[name].simulate_batch(record=True, seed=seeds[0])  # for the figures
        examples[name] = first.run(0)
        rows[name] = first.metric_rows()
    torque_free = {n for n in names if not setups[n].controller.produces_torque}
    if n_runs > 1 and compiled:
        rest = [{"seed": seeds[1:]} for _ in compiled]
        if executor is None:
            batches = [setups[n].simulate_batch(record=False, **c)
                       for n, c in zip(compiled, rest, strict=True)]
        else:
            from syntrack.campaign.batches import simulate

            batches = simulate(executor, [setups[n] for n in compiled], rest, lambda b, part: (
                f"the comparison of {scenario.name} with seed {scenario.seed}: {compiled[b]}, "
                f"runs {part.start + 1}..{part.stop}"))
        for name, batch in zip(compiled, batches, strict=True):
            rows[name] += batch.metric_rows()
    examples = {n: examples[n] for n in names}  # the figures' order
    return Comparison(names, seeds, rows, examples, torque_free, compute, yardstick)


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
    y = comparison.yardstick
    lines = [f"# {title}", "",
             f"{counted(len(comparison.seeds), 'run')} per controller, seeds "
             f"{comparison.seeds[:3]}{' ...' if len(comparison.seeds) > 3 else ''}; "
             "mean ± std over the runs that did not diverge."
             + ("" if y is None else f" × bound: the steady RMSE over {y.steady_rmse_m:.4g} m, "
                f"the clairvoyant optimum of this realisation ({y.folder})."), "",
             "| controller | diverged | unrecovered slips | " + " | ".join(keys)
             + (" | × bound" if y else "") + " |",
             "|---|---:|---:|" + "---:|" * (len(keys) + bool(y))]
    for row in table:
        cells = [_fmt(row, k) for k in keys] + ([ratio_cell(row)] if y else [])
        lines.append(f"| {row['controller']} | {row['diverged']} | {row['unrecovered_slips']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines + compute_lines(comparison)) + "\n"


def compute_lines(comparison: Comparison) -> list[str]:
    """The markdown section on the kinds stepped from Python: their solve times; [] if none."""
    if not comparison.compute:
        return []
    lines = ["", f"Kinds {PYTHON_STEPPED}; wall time of one solve on this machine:", "",
             "| controller | median solve [ms] | p99 solve [ms] | solves | failed solves |",
             "|---|---:|---:|---:|---:|"]
    for name, t in comparison.compute.items():
        lines.append(f"| {name} | {t['solve_time_ms.p50']:.3g} | {t['solve_time_ms.p99']:.3g} | "
                     f"{t['solves']} | {t['failed_solves']} |")
    return lines


def summary_lines(comparison: Comparison) -> list[str]:
    """A compact text table of the main metrics, for the terminal."""
    table = comparison.table()
    width = max(len(n) for n in comparison.names)
    head = f"  {'controller':<{width}}" + "".join(f" {label:>26}" for _, label in SUMMARY_METRICS)
    timed, bounded = bool(comparison.compute), comparison.yardstick is not None
    lines = [head + (f" {'× bound':>8}" if bounded else "")
             + (f" {'solve p50 / p99 [ms]':>22}" if timed else "")]
    for row in table:
        cells = "".join(f" {_fmt(row, k):>26}" for k, _ in SUMMARY_METRICS)
        cells += f" {ratio_cell(row):>8}" if bounded else ""
        if timed:
            t = comparison.compute.get(row["controller"])
            cells += f" {'–' if t is None else _solve_cell(t):>22}"
        flag = f"  ({row['diverged']} diverged)" if row["diverged"] else ""
        lines.append(f"  {row['controller']:<{width}}{cells}{flag}")
    if timed:
        lines.append(f"  ({', '.join(comparison.compute)}: {PYTHON_STEPPED})")
    return lines


def _solve_cell(times: dict) -> str:
    return f"{times['solve_time_ms.p50']:.3g} / {times['solve_time_ms.p99']:.3g}"


# --- compare --tune: each controller tuned with the same budget, then held out together ----


def tunable(scenario: Scenario, names: list[str]) -> list[str]:
    """The controllers `compare --tune` tunes: those that apply torques (kinematic-ideal runs
    on another plant, without torque noise, limits or masses, so no common budget reaches it).
    A kind stepped from Python (cascade-nmpc, never in the default set) is refused: a tune
    runs thousands of runs, each a solve per period."""
    for n in names:
        if python_stepped(n):
            raise UserError(f"compare --tune: {n} is {PYTHON_STEPPED}, too slow to tune; "
                            "compare it without --tune")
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
