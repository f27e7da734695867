"""Fuzzing the scenario loader, --set, --vary and `syntrack show`: every input either loads or
is refused with a one-line `UserError`; nothing else escapes.

Inputs are random TOML trees (every TOML type: integers beyond 64 bits, floats with nan and
inf, booleans, unicode strings, arrays, tables, dates, times, datetimes), mixed with the
schema's own keys, near-miss names and near-miss values. Hypothesis runs derandomized with no
example database, so a run reproduces on every machine; the budget is about 300 examples over
the file. Keys and command-line text are drawn without line-break characters in the main
tests, and with them in `test_line_breaks_*`. The explicit cases at the end are minimal
reproductions of what the fuzzing found (each fixed): user text with a line break split a
message over lines, a subnormal dt_s overflowed the step count, `--vary` took bounds that
overflow to inf, and `--set` dropped a second TOML line of its value.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import io
import math
import tempfile
import tomllib
import typing
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from syntrack import cli
from syntrack import montecarlo as mc
from syntrack import scenario as sc
from syntrack.errors import UserError

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"


def fuzz(examples: int) -> settings:
    """Reproducible fuzzing: derandomized, no example database, no deadline, one bug reported."""
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    report_multiple_bugs=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


class MultiLineMessage(AssertionError):
    """A UserError whose message spans more than one line."""


class NonFiniteAccepted(AssertionError):
    """An accepted input that would sample non-finite values."""


def assert_one_line(message: str) -> None:
    """A user error is one non-empty line: no line break of any kind (str.splitlines)."""
    assert message.strip(), "empty error message"
    if message.splitlines() != [message]:
        raise MultiLineMessage(f"not one line: {message!r}")


# --- TOML values of every type ---------------------------------------------------------------

LINE_BREAKS = "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"  # what str.splitlines splits on
TEXT = st.text(max_size=12)  # any unicode but lone surrogates (which TOML cannot hold)
LINE = st.text(st.characters(exclude_characters=LINE_BREAKS, exclude_categories=["Cs"]),
               max_size=12)
_OFFSETS = st.integers(-23 * 60 - 59, 23 * 60 + 59).map(
    lambda m: dt.timezone(dt.timedelta(minutes=m)))
LEAVES = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.integers(-(10**30), 10**30),  # beyond 64 bits: tomllib reads them, numba cannot
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    TEXT,
    st.datetimes(timezones=st.none() | _OFFSETS),
    st.dates(),
    st.times(),
)


def trees(keys: st.SearchStrategy[str]) -> st.SearchStrategy:
    """Nested TOML values: leaves, arrays and tables with keys from `keys`."""
    return st.recursive(
        LEAVES,
        lambda inner: st.lists(inner, max_size=3) | st.dictionaries(keys, inner, max_size=3),
        max_leaves=8,
    )


# Values a person might write for a number, a flag or a name, right or nearly right.
NUMBERS_NEAR_MISS = st.sampled_from([
    0, 1, -1, 2, 7, 10**6, 2**63, 0.0, -0.0, 1.0, -1.0, 0.5, 2.8, 0.005, 1e-9, 5e-324, 1e-300,
    1e300, 1.7976931348623157e308, math.inf, -math.inf, math.nan, True, False,
])
NEAR_MISS = NUMBERS_NEAR_MISS | st.sampled_from([
    "", "1.0", "nan", "inf", "true", "rk4", "euler", "dynamic", "kinematic", "mujoco",
    "estimate", "analytic", "finite-difference", "é", "\n", "x\ny", "\u2028", [], [1.0], {},
    {"kind": 1}, dt.date(2024, 2, 29),
])


def values(keys: st.SearchStrategy[str]) -> st.SearchStrategy:
    return st.one_of(NUMBERS_NEAR_MISS, NEAR_MISS, LEAVES, trees(keys))


# --- the schema's own keys --------------------------------------------------------------------


def _table(annotation) -> type[BaseModel] | None:
    """The pydantic table behind a field annotation (Optional and Annotated unwrapped)."""
    for arg in (annotation, *typing.get_args(annotation)):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None


def _typos(name: str, breaks: bool = False) -> st.SearchStrategy[str]:
    near = [name + "s", name[:-1], name.upper(), name.replace("_", "-"), name.replace("_", ""),
            " " + name, name + "\u00e9", name + "\u200b", name + "\t"]
    if breaks:
        near += [name + "\n", name[:2] + "\r" + name[2:], name + "\u2028"]
    return st.sampled_from(near)


LITERALS = {"integrator": ["rk4", "euler"], "plant": ["dynamic", "kinematic", "mujoco"],
            "source": ["true", "estimate"], "derivative": ["analytic", "finite-difference"]}


@st.composite
def field_values(draw, model: type[BaseModel], name: str, keys: st.SearchStrategy[str]):
    """Mostly a plausible value for the field (near its default, so that loading gets past it
    to the checks behind), one time in ten anything at all."""
    if not draw(st.integers(0, 9)):
        return draw(values(keys))
    default = model.model_fields[name].default
    if name in LITERALS:
        return draw(st.sampled_from(LITERALS[name]))
    if isinstance(default, bool):
        return draw(st.booleans())
    if isinstance(default, int):
        return draw(st.sampled_from([default, default + 1, 0, 1, 2, 10]))
    if isinstance(default, float) or default is None:
        base = default if default is not None and math.isfinite(default) else 1.0
        return draw(st.sampled_from([base, 2 * base, base / 2, -base, 0.0, math.inf])
                    | st.floats(-1e3, 1e3))
    if isinstance(default, str):
        return draw(TEXT)
    return draw(values(keys))


@st.composite
def tables(draw, model: type[BaseModel], keys: st.SearchStrategy[str], depth: int = 0) -> dict:
    """A raw table for `model`: some of its keys with near-miss values, typos, random keys."""
    breaks = keys is TEXT
    out: dict = {}
    fields = [n for n in model.model_fields if n != "kind"]
    for name in draw(st.lists(st.sampled_from(fields), max_size=4, unique=True) if fields
                     else st.just([])):
        sub = _table(model.model_fields[name].annotation)
        if sub is not None and depth < 2 and draw(st.integers(0, 4)):
            out[name] = draw(tables(sub, keys, depth + 1))
        else:
            out[name] = draw(field_values(model, name, keys))
    if fields and not draw(st.integers(0, 5)):
        out[draw(st.sampled_from(fields).flatmap(lambda n: _typos(n, breaks)))] = draw(
            values(keys))
    if not draw(st.integers(0, 9)):
        out[draw(keys)] = draw(values(keys))
    return out


@st.composite
def union_tables(draw, kinds: dict[str, type[BaseModel]], keys) -> dict:
    """[controller] or [trajectory]: a known, misspelt, missing or random kind and its keys."""
    kind = draw(st.sampled_from(sorted(kinds)))
    table = draw(tables(kinds[kind], keys))
    choice = draw(st.integers(0, 9))
    if choice < 7:
        table["kind"] = kind
    elif choice == 7:
        table["kind"] = draw(_typos(kind))
    elif choice == 8:
        table["kind"] = draw(values(keys))
    return table  # choice 9: no kind (the loader supplies the default)


NAMES = ["t", "pi", "e", "a", "b", "w", "0", "1", "2.5", "-1", "1e308", "1e-308", "1j", "é",
         "__import__", "x", "t.real", "[t]", "t if t else 1", "lambda: 1"]
FUNCTIONS = ["sin", "cos", "tan", "exp", "log", "sqrt", "sinh", "cosh", "tanh", "atan", "asin",
             "acos", "abs", "eval", "open"]
FORMULAS = st.one_of(
    st.recursive(
        st.sampled_from(NAMES),
        lambda inner: st.one_of(
            st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "**", "%", "//", " "]),
                      inner).map(lambda p: f"({p[0]} {p[1]} {p[2]})"),
            st.tuples(st.sampled_from(FUNCTIONS), inner).map(lambda p: f"{p[0]}({p[1]})"),
            inner.map(lambda x: f"-{x}"),
        ),
        max_leaves=8,
    ),
    TEXT,
)


@st.composite
def expression_tables(draw, keys) -> dict:
    table = {"kind": "expression", "x": draw(FORMULAS), "y": draw(FORMULAS)}
    if draw(st.booleans()):
        table["constants"] = draw(st.dictionaries(
            st.sampled_from(["a", "b", "w", "t", "pi", "sin", "é", "1a", ""]) | keys,
            NUMBERS_NEAR_MISS | st.floats() | NEAR_MISS, max_size=4))
    if not draw(st.integers(0, 5)):
        table.pop(draw(st.sampled_from(["x", "y"])))
    return table


@st.composite
def scenario_trees(draw, keys: st.SearchStrategy[str] = LINE) -> dict:
    """A raw scenario: known tables and keys with near-miss values, and random extras."""
    out: dict = {}
    fields = list(sc.Scenario.model_fields)
    for name in draw(st.lists(st.sampled_from(fields), max_size=6, unique=True)):
        if name == "controller":
            out[name] = draw(union_tables(sc.CONTROLLER_KINDS, keys))
        elif name == "trajectory":
            out[name] = draw(expression_tables(keys)
                             | union_tables(sc.TRAJECTORY_KINDS, keys))
        elif (sub := _table(sc.Scenario.model_fields[name].annotation)) is not None:
            out[name] = draw(tables(sub, keys) if draw(st.integers(0, 9)) else values(keys))
        else:
            out[name] = draw(field_values(sc.Scenario, name, keys))
    if not draw(st.integers(0, 5)):
        out[draw(st.sampled_from(fields).flatmap(_typos) | keys)] = draw(values(keys))
    return out


def _load_file(tree: dict, overrides: list[str] | None = None):
    """Write `tree` as TOML to a temporary file and load it (with --set overrides)."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_text(tomli_w.dumps(tree), encoding="utf-8")
        return sc.load(str(path), overrides)


def _loads_or_user_error(tree: dict, overrides: list[str] | None = None) -> None:
    try:
        scenario, label = _load_file(tree, overrides)
    except UserError as exc:
        assert_one_line(str(exc))
        return
    # what loads is consistent: its resolved TOML loads again to the same scenario
    again = sc.validate(tomllib.loads(scenario.to_toml()), label)
    assert again.to_toml() == scenario.to_toml()


# --- the loader -------------------------------------------------------------------------------


@fuzz(40)
@given(tree=st.dictionaries(LINE, trees(LINE), max_size=5))
def test_random_toml_trees_load_or_give_one_line_error(tree):
    _loads_or_user_error(tree)


@fuzz(90)
@given(tree=scenario_trees())
def test_schema_shaped_trees_load_or_give_one_line_error(tree):
    _loads_or_user_error(tree)


@fuzz(15)
@given(content=st.binary(max_size=60) | TEXT.map(str.encode))
def test_arbitrary_file_bytes_load_or_give_one_line_error(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_bytes(content)
        try:
            sc.load(str(path))
        except UserError as exc:
            assert_one_line(str(exc))


# --- --set ------------------------------------------------------------------------------------

KNOWN_KEYS = sorted(
    {f"{table}.{key}" for table, model in [
        ("robot", sc.RobotSpec), ("actuator", sc.ActuatorSpec), ("sensor", sc.SensorSpec),
        ("shaping", sc.ShapingSpec), ("initial", sc.InitialSpec), ("metrics", sc.MetricsSpec),
        ("mujoco", sc.MuJoCoSpec), ("disturbance.torque_noise", sc.TorqueNoiseSpec),
        ("disturbance.slip", sc.SlipSpec), ("controller.model", sc.RobotOverrides),
        *[("controller", m) for m in sc.CONTROLLER_KINDS.values()],
        *[("trajectory", m) for m in sc.TRAJECTORY_KINDS.values()]]
     for key in model.model_fields}
    | set(sc.Scenario.model_fields)
)
SET_LITERALS = ["", "[", "{", "{kind=\"kinematic\"}", "{kind=\"line\", speed_m_s=1.0}", "'x",
                "1 2", "=", "1_000", "0x10", "1979-05-27", "+inf", "{kind=\"expression\"}",
                "{kind=\"expression\", x=\"t\", y=\"sin(t)\"}", "[1, \"a\"]", "true", "nan"]


def assignments(text: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    """--set KEY=VALUE texts: known, misspelt and random keys; TOML values and plain text."""
    breaks = text is TEXT
    keys = st.one_of(
        st.sampled_from(KNOWN_KEYS),
        st.sampled_from(KNOWN_KEYS).flatmap(lambda k: _typos(k, breaks)),
        st.lists(text, min_size=1, max_size=3).map(".".join),
        text,
    )
    toml_values = values(text).map(lambda v: tomli_w.dumps({"v": v})[4:-1])
    if not breaks:  # multi-line arrays and strings (tomli_w writes both)
        toml_values = toml_values.filter(lambda v: not any(c in v for c in LINE_BREAKS))
    vals = st.one_of(toml_values, st.sampled_from(SET_LITERALS), text)
    return st.one_of(
        st.tuples(keys, st.sampled_from(["=", " = ", "=="]), vals).map("".join),
        text,
    )


@fuzz(35)
@given(base=st.sampled_from(["paper-square", "paper-eight", "mujoco-eight"]),
       overrides=st.lists(assignments(LINE), min_size=1, max_size=3))
def test_set_overrides_load_or_give_one_line_error(base, overrides):
    try:
        scenario, _ = sc.load(base, overrides)
    except UserError as exc:
        assert_one_line(str(exc))
        return
    assert isinstance(scenario, sc.Scenario)


@fuzz(20)
@given(tree=scenario_trees(), overrides=st.lists(assignments(LINE), max_size=2))
def test_set_overrides_on_fuzzed_files_load_or_give_one_line_error(tree, overrides):
    _loads_or_user_error(tree, overrides)


# --- --vary -----------------------------------------------------------------------------------

VARY_BASES = {
    "paper-square": sc.load("paper-square")[0],
    "mujoco-eight": sc.load("mujoco-eight")[0],  # shaped
    "kinematic": sc.load(str(EXAMPLES_DIR / "lissajous-expression.toml"))[0],
}
VARY_KEYS = sorted({k for s in VARY_BASES.values() for k in mc.variable_keys(s)})


def vary_assignments(text: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    """--vary KEY=SPEC texts: variable, misspelt and other keys; near-miss specs."""
    breaks = text is TEXT
    numbers = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(10**20), 10**20).map(str),
        st.sampled_from(["0", "-0", "+20%", "-20%", "0%", "1e999", "-1e999", ".5", "5.", "1e",
                         "nan", "inf", "%", "20 %", "1_0", "\u0661", "1e308", "-1e308",
                         "1e308%", "-1e308%"]),
        st.floats(-1e3, 1e3).map(lambda x: f"{x:+g}%"),
        text,
    )
    specs = st.one_of(
        st.tuples(numbers, numbers).map(lambda p: f"uniform:{p[0]},{p[1]}"),
        numbers.map(lambda n: f"normal:{n}"),
        st.tuples(st.sampled_from(["uniform", "normal", "Uniform", "gauss", ""]),
                  st.sampled_from([":", "", "::"]), text).map("".join),
        text,
    )
    keys = st.sampled_from(VARY_KEYS)
    key = st.one_of(keys, keys.flatmap(lambda k: _typos(k, breaks)), st.sampled_from(KNOWN_KEYS),
                    text)
    return st.one_of(st.tuples(key, st.sampled_from(["=", " = "]), specs).map("".join), text)


def _parses_or_user_error(assignment: str, scenario: sc.Scenario) -> None:
    try:
        v = mc.parse_variation(assignment, scenario)
    except UserError as exc:
        assert_one_line(str(exc))
        return
    if v.kind == "uniform":
        finite = math.isfinite(v.low) and math.isfinite(v.high) and v.low < v.high
    else:
        finite = math.isfinite(v.nominal) and math.isfinite(v.sigma) and v.sigma > 0
    if not finite:
        raise NonFiniteAccepted(f"{assignment!r} accepted as {v}")


@fuzz(45)
@example(base="paper-square", assignment="robot.mass_kg=uniform:1,1e999")
@given(base=st.sampled_from(sorted(VARY_BASES)), assignment=vary_assignments(LINE))
def test_vary_parses_or_gives_one_line_error(base, assignment):
    _parses_or_user_error(assignment, VARY_BASES[base])


# --- the command line -------------------------------------------------------------------------


def _main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def _show_exits_0_or_2(base: str, overrides: list[str], joined: bool) -> None:
    argv = ["show", base]
    for a in overrides:
        argv += [f"--set={a}"] if joined else ["--set", a]
    code, out, err = _main(argv)
    assert code in (0, 2), (code, err)
    if code == 2:
        assert err.startswith("error: ") and err.endswith("\n"), err
        assert_one_line(err[:-1])
        assert out == ""
    else:
        assert err == ""
        sc.validate(tomllib.loads(out), "shown")  # what show prints is a valid scenario


@fuzz(30)
@given(base=st.sampled_from(["paper-square", "paper-eight", "mujoco-square"]),
       overrides=st.lists(assignments(LINE), min_size=1, max_size=2), joined=st.booleans())
def test_cli_show_with_random_set_exits_0_or_2_with_one_line(base, overrides, joined):
    _show_exits_0_or_2(base, overrides, joined)


# --- line breaks in user text -----------------------------------------------------------------


@fuzz(25)
@example(surface="file", tree={"\r": []}, text="", base="paper-square")
@given(surface=st.sampled_from(["file", "set", "vary", "show"]),
       tree=scenario_trees(TEXT), text=assignments(TEXT) | vary_assignments(TEXT),
       base=st.sampled_from(["paper-square", "mujoco-eight"]))
def test_line_breaks_in_user_text_still_give_one_line(surface, tree, text, base):
    if surface == "file":
        _loads_or_user_error(tree)
    elif surface == "set":
        try:
            sc.load(base, [text])
        except UserError as exc:
            assert_one_line(str(exc))
    elif surface == "vary":
        with contextlib.suppress(NonFiniteAccepted):  # test_vary_refuses_... covers it
            _parses_or_user_error(text, VARY_BASES[base])
    else:
        _show_exits_0_or_2(base, [text], joined=False)


# --- what the fuzzing found (minimal reproductions) -------------------------------------------


def _outcome(action) -> str:
    """'loaded', or the one-line UserError's message; anything else propagates."""
    try:
        action()
    except UserError as exc:
        assert_one_line(str(exc))
        return str(exc)
    return "loaded"


@pytest.mark.parametrize("raw", [
    pytest.param({"duration_s": 1e308, "dt_s": 1e-10}, id="steps-overflow"),
    pytest.param({"dt_s": 5e-324}, id="subnormal-dt"),
])
def test_step_count_beyond_float_range_is_a_user_error(raw):
    message = _outcome(lambda: sc.validate(raw, "f.toml"))
    assert message.startswith("f.toml: ") and ("dt_s" in message or "duration_s" in message)


@pytest.mark.parametrize("raw", [
    pytest.param({"a\nb": 1}, id="top-level"),
    pytest.param({"robot": {"ma\nss_kg": 1.0}}, id="in-table"),
    pytest.param({"controller": {"kind": "cascade-pi", "k\u2028x": 1.0}}, id="line-separator"),
])
def test_unknown_key_with_a_line_break_is_named_on_one_line(raw):
    assert "unknown key" in _outcome(lambda: sc.validate(raw, "f.toml"))


@pytest.mark.parametrize("assignment", [
    pytest.param("robot.mass\nkg=1", id="unknown-key"),
    pytest.param("name.x=1\n2", id="not-a-table"),
])
def test_set_with_a_line_break_is_refused_on_one_line(assignment):
    assert _outcome(lambda: sc.load("paper-square", [assignment])) != "loaded"


def test_set_value_with_a_second_toml_line_is_not_silently_dropped():
    assert _outcome(lambda: sc.load("paper-square", ["seed=1\nname = 'other'"])) != "loaded"


@pytest.mark.parametrize("assignment", [
    "robot.mass_kg=uniform:1,1e999",
    "robot.mass_kg=uniform:-1e999,1",
    "robot.mass_kg=normal:1e999",
])
def test_vary_refuses_bounds_that_are_not_finite(assignment):
    _parses_or_user_error(assignment, VARY_BASES["paper-square"])
    assert _outcome(lambda: mc.parse_variation(assignment, VARY_BASES["paper-square"])) != (
        "loaded")


@pytest.mark.parametrize("assignment", [
    "robot.mass_kg=uniform:x\n,2",
    "robot.mass_kg=normal:x\ny",
    "robot.mass\nkg=normal:1",
])
def test_vary_with_a_line_break_is_refused_on_one_line(assignment):
    assert _outcome(lambda: mc.parse_variation(assignment, VARY_BASES["paper-square"])) != (
        "loaded")
