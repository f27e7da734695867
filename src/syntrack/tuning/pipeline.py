"""A whole tune: the request checked up front, the search, the held-out check (and the same
runs on each --check scenario, checks.py) and the tuned scenario with its own nominal run
(what `syntrack run tuned.toml` reproduces)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from syntrack.controllers import registry
from syntrack.errors import UserError
from syntrack.montecarlo.packing import check_first_run
from syntrack.montecarlo.sampling import Variation, parse_variation
from syntrack.results import RunMetrics
from syntrack.scenario import Scenario, Setup, validate
from syntrack.tuning.checks import Check, load_check, run_check
from syntrack.tuning.generation import MAX_GENERATIONS
from syntrack.tuning.objective import Objective, check_metric, check_stat, parse_constraint
from syntrack.tuning.search import SearchResult, search
from syntrack.tuning.space import SearchSpace, parse_gain_names, parse_ranges, search_space
from syntrack.tuning.validation import HeldOut, held_out
from syntrack.tuning.vary_from import variations_from_report


@dataclass(frozen=True)
class TuneRequest:
    """What the command line asks for (texts as given; `prepare` checks them)."""

    gains: str | None = None
    ranges: tuple[str, ...] = ()
    metric: str = "steady.rmse_position_m"
    stat: str = "p95"
    constraints: tuple[str, ...] = ()
    varies: tuple[str, ...] = ()
    runs_per_candidate: int = 32
    generations: int = 60
    candidates: int | None = None  # pycma's population size (None: its default)
    holdout: int = 1000
    checks: tuple[str, ...] = ()  # --check: SCENARIO [--set KEY=VALUE ...] (checks.py)
    vary_from: str | None = None  # --vary-from DIR/report.json (vary_from.py)


@dataclass(frozen=True)
class Prepared:
    scenario: Scenario
    label: str
    setup: Setup
    space: SearchSpace
    objective: Objective
    variations: list[Variation]
    request: TuneRequest
    checks: tuple[Check, ...] = ()
    notes: tuple[str, ...] = ()  # what --vary-from left out or found amiss, one sentence each


@dataclass(frozen=True)
class Tuned:
    prepared: Prepared
    search: SearchResult
    held_out: HeldOut
    scenario: Scenario  # the input scenario with the tuned gains
    nominal: RunMetrics  # its own run (seed, nominal robot), as `syntrack run` makes it
    checks: dict[str, HeldOut] = field(default_factory=dict)  # per --check text, in order

    @property
    def feasible(self) -> bool:
        """Whether the chosen gains met every constraint, with no run diverged, on the final
        choice's runs; if not, no gains are called tuned (tuned.toml is not written)."""
        return self.search.tuned.score.feasible


def _at_least(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise UserError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return value


def prepare(scenario: Scenario, label: str, request: TuneRequest) -> Prepared:
    """Check everything before anything is simulated (one-line UserError otherwise)."""
    r = request
    _at_least("--runs-per-candidate", r.runs_per_candidate, 1)
    _at_least("--generations", r.generations, 1)
    if r.generations >= MAX_GENERATIONS:
        raise UserError(f"--generations: at most {MAX_GENERATIONS - 1}")
    _at_least("--holdout", r.holdout, 1)
    if r.candidates is not None:
        _at_least("--candidates", r.candidates, 2)
    kind = registry.get(scenario.controller.kind)
    names = parse_gain_names(r.gains, kind)
    start = {n: float(getattr(scenario.controller, n)) for n in names}
    space = search_space(kind, names, parse_ranges(list(r.ranges), names), start)
    objective = Objective(check_metric(r.metric, "--objective"), check_stat(r.stat),
                          tuple(parse_constraint(c) for c in r.constraints))
    setup = Setup.of(scenario, label)
    setup.transcendentals_used()  # "poly" where the lanes would not run: refused now
    variations = [parse_variation(v, scenario) for v in r.varies]
    learned, notes = ([], []) if r.vary_from is None else variations_from_report(
        r.vary_from, scenario)
    keys = [v.key for v in variations]
    for v in learned:
        if v.key in keys:
            raise UserError(f"--vary {v.key}: --vary-from {r.vary_from} varies it too")
    variations += learned
    keys = [v.key for v in variations]
    for key in keys:
        if keys.count(key) > 1:
            raise UserError(f"--vary {key}: given more than once")
        if key.startswith("controller.") and key.split(".", 1)[1] in names:
            raise UserError(f"--vary {key}: a tuned gain cannot also be varied")
    check_first_run(setup, variations, scenario.seed)
    for text in r.checks:
        if r.checks.count(text) > 1:
            raise UserError(f"--check {text!r}: given more than once")
    checks = tuple(load_check(text, kind.name, r.varies, scenario.seed, tuple(learned))
                   for text in r.checks)
    return Prepared(scenario, label, setup, space, objective, variations, request, checks,
                    tuple(notes))


def tuned_scenario(scenario: Scenario, gains: dict[str, float], label: str) -> Scenario:
    """The scenario with `gains` in its [controller] table."""
    raw = scenario.model_dump()
    raw["controller"].update(gains)
    return validate(raw, label)


def holdout_estimate_s(p: Prepared, result: SearchResult) -> float | None:
    """Seconds the held-out runs of both gain sets (and of each --check) should take at the
    search's measured rate of run steps per second; None before a generation was measured."""
    if not result.evaluated or not result.simulate_s > 0:
        return None
    steps_per_s = (len(result.evaluated) * p.request.runs_per_candidate * p.setup.n_steps
                   / result.simulate_s)
    steps = 2 * p.request.holdout * (p.setup.n_steps + sum(c.setup.n_steps for c in p.checks))
    return steps / steps_per_s


def tune(p: Prepared, progress: Callable[[dict], None] | None = None,
         interrupts: tuple = (KeyboardInterrupt,), executor=None,
         holding_out: Callable[[float | None], None] | None = None) -> Tuned:
    """Search, choose, check on the held-out runs, and run the tuned scenario once. With an
    (entered) executor (campaign.executor), each generation's, the final choice's and the
    held-out batch are split into slices run there: the same results bit for bit.
    `holding_out(holdout_estimate_s(...))` as the held-out runs start."""
    r = p.request
    searching = after = p.setup
    if executor is not None:
        from syntrack.campaign.batches import OnExecutor

        what = f"the tune of {p.scenario.name} with seed {p.scenario.seed}"
        # a lost scheduler stops the search (an interrupt); after it, the rest runs here
        searching = OnExecutor(p.setup, executor, what)
        after = OnExecutor(p.setup, executor, what, raise_lost=False)
    result = search(searching, p.space, p.objective, p.variations, p.scenario.seed,
                    r.generations, r.runs_per_candidate, r.candidates, progress, interrupts,
                    final_setup=after)
    gains = {"initial": p.space.start_values(), "tuned": result.tuned.gains}
    if holding_out is not None:
        holding_out(holdout_estimate_s(p, result))
    check = held_out(after, p.variations, p.objective, p.scenario.seed, r.holdout, gains)
    checks = {c.text: run_check(c, p.objective, p.scenario.seed, r.holdout, gains, executor)
              for c in p.checks}
    scenario = tuned_scenario(p.scenario, result.tuned.gains, p.label)
    nominal = Setup.of(scenario, p.label).simulate_batch(record=False).run_metrics(0)
    return Tuned(p, result, check, scenario, nominal, checks)
