"""What a tune says first (stdout and report.md): whether any gains met the constraints, and
the warnings of its held-out runs and of each --check scenario.

No candidate feasible on the final choice's runs (pipeline.Tuned.feasible): the tune is not
called tuned; the command exits 4, the best candidate goes to best-infeasible.toml instead of
tuned.toml, and the first lines name each constraint the best candidate broke, how many
candidates met it, and by how much the best missed (Constraint.excess, the metric's unit).
"""

from __future__ import annotations

from syntrack.counts import counted
from syntrack.tuning.pipeline import Tuned
from syntrack.tuning.validation import HeldOut

TUNED_FILE, INFEASIBLE_FILE = "tuned.toml", "best-infeasible.toml"


def gains_file(t: Tuned) -> str:
    """The file the chosen gains go to."""
    return TUNED_FILE if t.feasible else INFEASIBLE_FILE


def gains_label(t: Tuned) -> str:
    """What the chosen gains are called in the report: tuned, or the best infeasible ones."""
    return "tuned" if t.feasible else "best (infeasible)"


def infeasible_lines(t: Tuned) -> list[str]:
    """Why no gains are tuned (nothing when the chosen gains are feasible)."""
    if t.feasible:
        return []
    s, objective = t.search, t.prepared.objective
    best, n = s.tuned.score, t.prepared.request.runs_per_candidate
    everyone = [*s.evaluated, *s.finalists]
    lines = [f"not tuned: no gains meet the constraints; the best candidate is in "
             f"{INFEASIBLE_FILE}, not {TUNED_FILE}"]
    for i, c in enumerate(objective.constraints):
        if best.violations[i] == 0:
            continue
        met = sum(e.score.diverged_runs == 0 and e.score.violations[i] == 0 for e in everyone)
        who = "no candidate" if met == 0 else f"{met} of {counted(len(everyone), 'candidate')}"
        worst = c.bound + best.worst_excess[i] if c.op == "<=" else (
            c.bound - best.worst_excess[i])
        lines.append(f"  {c.text}: met by {who}; the best missed it by {best.worst_excess[i]:.4g}"
                     f" ({c.metric} {worst:.4g} in its worst run), breaking it in "
                     f"{best.violations[i]} of {counted(n, 'final-choice run')}")
    if best.diverged_runs:
        lines.append(f"  the best candidate diverged in {best.diverged_runs} of "
                     f"{counted(n, 'final-choice run')}")
    return lines


def _run_warnings(where: str, h: HeldOut, t: Tuned, compare: bool) -> list[str]:
    """Warnings on one set of held-out runs: the chosen gains diverged, broke a constraint,
    or (`compare`) did worse than the initial gains."""
    label, stat, metric = gains_label(t), t.prepared.objective.stat, t.prepared.objective.metric
    tuned, initial = h.summaries["tuned"], h.summaries["initial"]
    out = []
    if tuned["diverged"]:
        out.append(f"warning: {where}: the {label} gains diverged in {tuned['diverged']} of "
                   f"{counted(h.runs, 'run')} (the initial gains in {initial['diverged']})")
    elif compare and tuned[stat] > initial[stat]:
        out.append(f"warning: {where}: the {label} gains do worse there: {stat} {metric} "
                   f"{initial[stat]:.4g} (initial) -> {tuned[stat]:.4g}")
    for c in t.prepared.objective.constraints:
        key = f"violating: {c.text}"
        if tuned[key] > (initial[key] if compare else 0):
            out.append(f"warning: {where}: the {label} gains break {c.text} in {tuned[key]} "
                       f"of {counted(h.runs, 'run')} (the initial gains in {initial[key]})")
    return out


def headline(t: Tuned) -> list[str]:
    """The first lines of the summary and of report.md (nothing for a clean tune)."""
    lines = infeasible_lines(t) + _run_warnings("held out", t.held_out, t, compare=False)
    for text, h in t.checks.items():
        lines += _run_warnings(f"--check {text}", h, t, compare=True)
    return lines
