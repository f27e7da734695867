"""A tune's outputs: tuned.toml (best-infeasible.toml when no gains met the constraints,
verdict.py), history.csv, candidates.csv, convergence.png, report.md and report.json (and
scenario.toml, the input scenario, as in every syntrack output folder)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from syntrack.counts import counted
from syntrack.tuning.generation import SELECTION
from syntrack.tuning.objective import STATS
from syntrack.tuning.pipeline import Tuned
from syntrack.tuning.validation import HeldOut, improvement_text
from syntrack.tuning.verdict import gains_file, gains_label, headline

HISTORY_COLUMNS = ("generation", "candidates_evaluated", "feasible", "best", "median", "sigma")


def _number(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return _number(obj)


def report_dict(t: Tuned, command: str) -> dict:
    """report.json's content."""
    p, s, h = t.prepared, t.search, t.held_out
    return _clean({
        "command": command,
        "feasible": t.feasible,
        "gains_file": gains_file(t),
        "headline": headline(t),
        "scenario": p.scenario.name,
        "controller": p.scenario.controller.kind,
        "seed": p.scenario.seed,
        "objective": {"metric": p.objective.metric, "stat": p.objective.stat},
        "constraints": [c.text for c in p.objective.constraints],
        "varied": [v.text for v in p.variations],
        "runs_per_candidate": p.request.runs_per_candidate,
        "population": len([e for e in s.evaluated if e.generation == 0]) or None,
        "generations_run": len(s.history),
        "stop_reason": s.stop_reason,
        "gains": [{"name": g.name, "unit": g.unit, "scale": g.scale, "range": [g.low, g.high],
                   "initial": g.start, "tuned": s.tuned.gains[g.name]} for g in p.space.gains],
        "final_choice": {"runs": p.request.runs_per_candidate,
                         "finalists": [{"gains": e.gains, "score": e.score.value,
                                        "feasible": e.score.feasible, "rank": e.rank}
                                       for e in s.finalists]},
        "held_out": {"runs": h.runs, "first_seeds": h.seeds[:5],
                     "initial": h.summaries["initial"],
                     "tuned": h.summaries["tuned"],
                     "improvement": {stat: h.improvement(stat) for stat in STATS}},
        "certificate": {name: c.to_dict() for name, c in h.certificates.items()},
        "checks": [{"check": c.text, "scenario": c.scenario.name, "runs": t.checks[c.text].runs,
                    **t.checks[c.text].summaries,
                    "certificate": {name: x.to_dict()
                                    for name, x in t.checks[c.text].certificates.items()}}
                   for c in p.checks],
        "tuned_scenario_run": t.nominal.to_dict(),
        "timing": {"search_s": s.search_s, "simulate_s": s.simulate_s},
    })


def _cell(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.4g}"


def _held_out_rows(h: HeldOut, label: str, first: str = "") -> list[str]:
    rows = []
    for name in ("initial", "tuned"):
        row = h.summaries[name]
        cells = [f"{_cell(row[st])} [{_cell(row[st + '_ci95'][0])}, "
                 f"{_cell(row[st + '_ci95'][1])}]" for st in STATS]
        rows.append(f"| {first}{name if name == 'initial' else label} | {row['diverged']} | "
                    + " | ".join(cells) + " |")
    return rows


def _checks_markdown(t: Tuned) -> list[str]:
    if not t.checks:
        return []
    metric, label = t.prepared.objective.metric, gains_label(t)
    constraints = t.prepared.objective.constraints
    lines = [f"## Checked on other scenarios: the same held-out runs, {metric}", "",
             "| --check | gains | diverged | " + " | ".join(f"{st} [95 % CI]" for st in STATS)
             + "".join(f" | breaks {c.text}" for c in constraints) + " |",
             "|---|---|---:|" + "---:|" * (len(STATS) + len(constraints))]
    for text, h in t.checks.items():
        for name, row in zip(("initial", "tuned"), _held_out_rows(h, label), strict=True):
            extra = "".join(f" {h.summaries[name][f'violating: {c.text}']} |"
                            for c in constraints)
            lines.append(f"| `{text}` " + row + extra)
    return [*lines, ""]


def report_markdown(t: Tuned, command: str) -> str:
    p, s, h = t.prepared, t.search, t.held_out
    metric, stat, label = p.objective.metric, p.objective.stat, gains_label(t)
    first = headline(t)
    lines = [f"# Tune of {p.scenario.name} ({p.scenario.controller.kind})", "",
             *(["```text", *first, "```", ""] if first else []),
             "```sh", command, "```", "",
             f"Objective: {stat} of {metric} over {counted(p.request.runs_per_candidate, 'run')} "
             f"per candidate (common random numbers per generation)"
             + (f"; constraints: {', '.join(c.text for c in p.objective.constraints)}"
                if p.objective.constraints else "") + ".",
             f"Varied: {', '.join(v.text for v in p.variations) or 'nothing'}.",
             f"{counted(len(s.history), 'generation')}, {counted(len(s.evaluated), 'candidate')}; "
             f"stopped: "
             f"{s.stop_reason}.", "",
             f"| gain | unit | scale | range | initial | {label} |", "|---|---|---|---|---:|---:|"]
    for g in p.space.gains:
        lines.append(f"| {g.name} | {g.unit} | {g.scale} | {g.low:.4g} .. {g.high:.4g} | "
                     f"{g.start:.4g} | {s.tuned.gains[g.name]:.4g} |")
    lines += ["", f"## Held out: {counted(h.runs, 'fresh run')}, {metric}", "",
              "| gains | diverged | " + " | ".join(f"{st} [95 % CI]" for st in STATS) + " |",
              "|---|---:|" + "---:|" * len(STATS), *_held_out_rows(h, label)]
    lines += ["", f"Improvement of the {stat}: {improvement_text(h, stat)} "
              f"(1 - {label} / initial).", "", *_checks_markdown(t),
              "## Certificate", "",
              f"- {label}: {h.certificates['tuned'].sentence()}.",
              f"- initial: {h.certificates['initial'].sentence()}.", "",
              "Intervals: percentile bootstrap (1000 resamples) over the held-out runs that did "
              "not diverge.", ""]
    return "\n".join(lines)


def write_history(t: Tuned, path: Path) -> None:
    names = t.prepared.space.names
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow([*HISTORY_COLUMNS, *(f"best.{n}" for n in names)])
        for row in t.search.history:
            w.writerow([_csv(row[c]) for c in HISTORY_COLUMNS]
                       + [_csv(row[f"best.{n}"]) for n in names])


def _csv(value):
    return "" if isinstance(value, float) and math.isnan(value) else value


def write_candidates(t: Tuned, path: Path) -> None:
    names = t.prepared.space.names
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["generation", "candidate", *names, "score", "diverged_runs",
                    "violating_runs", "feasible", "rank"])
        for e in [*t.search.evaluated, *t.search.finalists]:
            generation = "final" if e.generation == SELECTION else e.generation
            w.writerow([generation, e.index, *(e.gains[n] for n in names), _csv(e.score.value),
                        e.score.diverged_runs, e.score.violating_runs, e.score.feasible,
                        e.rank])


def save_convergence(t: Tuned, path: Path) -> None:
    """convergence.png: the search's history, the initial gains' score on the final choice's
    runs and the held-out result (`syntrack.plotting.convergence`)."""
    from syntrack.plotting.convergence import ConvergenceData, save_convergence_figure

    p, h = t.prepared, t.held_out
    start = p.space.start_values()
    initial = next((e.score.value for e in t.search.finalists if e.gains == start), math.nan)
    stat = p.objective.stat
    save_convergence_figure(ConvergenceData(
        history=t.search.history, objective_label=p.objective.label,
        title=f"{p.scenario.name}: tune of {p.scenario.controller.kind}",
        initial_score=initial, held_out_runs=h.runs,
        held_out_initial=h.summaries["initial"][stat], held_out_tuned=h.summaries["tuned"][stat],
        tuned_label=gains_label(t)), path)


def write_all(t: Tuned, folder: Path, command: str, plots: bool = True) -> None:
    """Every output of a tune into `folder` (a staging folder)."""
    (folder / "scenario.toml").write_text(t.prepared.scenario.to_toml())
    (folder / gains_file(t)).write_text(t.scenario.to_toml())
    write_history(t, folder / "history.csv")
    write_candidates(t, folder / "candidates.csv")
    (folder / "report.json").write_text(json.dumps(report_dict(t, command), indent=2) + "\n")
    (folder / "report.md").write_text(report_markdown(t, command))
    if plots and t.search.history:
        save_convergence(t, folder / "convergence.png")
