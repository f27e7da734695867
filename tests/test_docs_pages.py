"""scripts/docs_pages.py: the site's generated pages against the code they come from, and the
site's own rules (every page in the nav and in the docs check, README.md short, its links
alive). Nothing here needs mkdocs: the generators import syntrack only."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

from syntrack.controllers import registry
from syntrack.robot import FRICTION_FIELDS
from syntrack.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = sys.modules.setdefault(name, importlib.util.module_from_spec(spec))
    spec.loader.exec_module(module)
    return module


pages = _load("docs_pages")
docs_check = _load("docs_check")


def sections(markdown: str) -> dict[str, list[list[str]]]:
    """`### title` -> the rows of its tables, each as its cells (header rows left out); the
    same title twice (`[controller]` of each kind) gathers both sections' rows."""
    out: dict[str, list[list[str]]] = {}
    title = ""
    for line in markdown.splitlines():
        if line.startswith("### "):
            title = line[4:]
            out.setdefault(title, [])
        elif line.startswith("| ") and not line.startswith(("| key |", "| gain |",
                                                             "| setting |", "| kind |")):
            out.setdefault(title, []).append(docs_check.split_row(line))
    return out


@pytest.fixture(scope="module")
def controllers_md() -> str:
    return pages.controllers()


@pytest.fixture(scope="module")
def schema_md() -> str:
    return pages.schema()


@pytest.mark.parametrize("kind", registry.kinds(), ids=lambda k: k.name)
def test_every_kind_lists_every_gain_with_its_unit_and_default(controllers_md, kind):
    rows = {r[0]: r for r in sections(controllers_md)[f"`{kind.name}`"]}
    assert kind.gains
    for g in kind.gains:
        assert rows[f"`{g.name}`"][1:3] == [g.unit, pages.value_text(g.default)]
    summary = next(line for line in controllers_md.splitlines()
                   if line.startswith(f"| `{kind.name}`"))
    assert all(f"`{name}`" in summary for name in kind.names)


def test_the_summary_says_what_the_c_library_and_the_lanes_run(controllers_md):
    summary = controllers_md.split("\n\n")[0].splitlines()  # the first table
    cells = {docs_check.split_row(line)[0]: docs_check.split_row(line) for line in summary[2:]}
    assert len(cells) == len(registry.kinds())
    header = docs_check.split_row(summary[0])
    c_col, lanes_col = header.index("C library"), header.index("SIMD lanes")
    assert cells["`cascade-synergetic`"][lanes_col] == "yes"  # the paper's loop
    assert cells["`cascade-synergetic-fd`"][lanes_col] == "no"  # finite differences: scalar
    assert {row[c_col] for row in cells.values()} <= {"yes", "no"}


def _leaf_keys(markdown: str) -> set[tuple[str, str]]:
    out = set()
    for title, rows in sections(markdown).items():
        m = re.search(r"\[([a-z_.]+)\]", title)
        path = m.group(1) if m else ""
        out |= {(path, row[0].strip("`")) for row in rows}
    return out


def test_every_schema_key_appears(schema_md):
    listed = _leaf_keys(schema_md)
    keys = pages.schema_keys()
    assert len(keys) > 60
    for key in keys:
        path, _, leaf = key.rpartition(".")
        assert (path, leaf) in listed, key


def test_schema_defaults_units_and_rules_are_the_codes(schema_md):
    rows = {r[0]: r for r in sections(schema_md)["`[robot]`"]}
    robot = Scenario().robot
    for name in type(robot).model_fields:
        _, typ, unit, default, rule = rows[f"`{name}`"]
        assert default == pages.value_text(getattr(robot, name))
        assert typ == "float" and unit and ("≥ 0" if name in FRICTION_FIELDS else "> 0") in rule
    assert rows["`mass_kg`"][2:] == ["kg", "27.0", "number, > 0, finite; plausible 0.001 .. 1e5 kg"]
    gains = {r[0]: r for r in sections(schema_md)['`[controller]` with `kind = "cascade-pi"`']}
    assert gains["`k_y`"][2] == "m^2/s"  # the registry's unit, not the name's
    top = {r[0]: r for r in sections(schema_md)["top level"]}
    assert top["`integrator`"][4] == "one of `euler`, `rk4`"


def test_each_kind_has_its_controller_table(schema_md):
    titles = set(sections(schema_md))
    for kind in registry.kinds():
        assert f'`[controller]` with `kind = "{kind.name}"`' in titles


def test_generation_is_deterministic(controllers_md, schema_md):
    assert pages.controllers() == controllers_md and pages.schema() == schema_md
    code = ("import sys; sys.path.insert(0, 'scripts'); import docs_pages; "
            "sys.stdout.write(docs_pages.help_text('montecarlo'))")
    outs = {subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                           text=True, check=True, env={**_env(), "COLUMNS": cols}).stdout
            for cols in ("40", "250")}
    assert len(outs) == 1  # the terminal's width does not reach the page
    assert outs.pop() == pages.help_text("montecarlo")


def _env() -> dict:
    import os

    return {k: v for k, v in os.environ.items() if k != "COLUMNS"}


def test_expand_puts_each_part_in_place_and_refuses_unknown_ones():
    text = "before\n<!-- generated: help run -->\nafter\n"
    out = pages.expand(text)
    assert out.startswith("before\n```text\n$ syntrack run --help\nusage: syntrack run")
    assert out.endswith("```\nafter\n") and "generated:" not in out
    with pytest.raises(ValueError, match="no generated part"):
        pages.expand("<!-- generated: nothing -->")
    with pytest.raises(ValueError, match="no command"):
        pages.expand("<!-- generated: help fly -->")


def test_every_command_has_a_page_with_its_options():
    text = "\n".join(p.read_text() for p in (DOCS / "commands").glob("*.md"))
    commands = pages.commands()
    assert {"run", "compare", "montecarlo", "tune", "animate", "export-c"} <= set(commands)
    for command in commands:
        assert f"<!-- generated: help {command} -->" in text, command


def test_every_page_expands():
    for path in sorted(DOCS.rglob("*.md")):
        out = pages.expand(path.read_text())
        assert "<!-- generated:" not in out, path


def _nav_pages() -> list[str]:
    text = (ROOT / "mkdocs.yml").read_text()
    return re.findall(r"^\s*- (?:[^:\n]+: )?([\w/.-]+\.md)\s*$", text, re.MULTILINE)


def test_the_nav_lists_every_page_once():
    nav = _nav_pages()
    on_disk = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md"))
    assert sorted(nav) == on_disk
    assert "hooks:\n  - scripts/docs_pages.py" in (ROOT / "mkdocs.yml").read_text()


def test_the_docs_check_covers_every_page():
    makefile = (ROOT / "Makefile").read_text()
    patterns = re.search(r"^DOCS := (.+)$", makefile, re.MULTILINE).group(1).split()
    covered = {p for pattern in patterns for p in ROOT.glob(pattern)}
    assert set(DOCS.rglob("*.md")) | {ROOT / "README.md"} <= covered


def test_the_readme_is_short_and_its_links_resolve():
    assert docs_check.readme_problems(ROOT / "README.md") == []
    text = (ROOT / "README.md").read_text()
    assert "make test" in text and "make demo" in text
    assert re.search(r"\]\(docs/[\w/-]+\.md\)", text)  # it links into the site


def test_a_long_readme_and_a_dead_link_are_found(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "here.md").write_text("x\n")
    readme = tmp_path / "README.md"
    readme.write_text("[ok](docs/here.md#part) [web](https://example.org) [self](#top)\n")
    assert docs_check.readme_problems(readme) == []
    readme.write_text("[gone](docs/gone.md)\n" + "line\n" * docs_check.README_MAX_LINES)
    problems = docs_check.readme_problems(readme)
    assert len(problems) == 2
    assert "201 lines" in problems[0] and "'docs/gone.md' names no file" in problems[1]
