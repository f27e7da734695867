"""scripts/docs_check.py: the numbers in the docs' tables against the commands behind them.

The checker runs on tiny markdown fixtures whose commands write a JSON or CSV file in a
moment; the last tests parse the real README.md and docs/*.md (markers only, no commands).
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

_spec = importlib.util.spec_from_file_location("docs_check", ROOT / "scripts" / "docs_check.py")
docs_check = sys.modules.setdefault("docs_check", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(docs_check)

WRITE = ("run: cd {out} && python -c \"import json; json.dump({'a': {'b': 0.5812}, 'n': 3, "
         "'t': None}, open('m.json', 'w'))\" && printf 'k,v,w\\nx,1.5,2\\ny,-4.25,3\\n' > t.csv")


def page(rows: str, sources: str, extra: str = "") -> str:
    return (f"Text before.\n\n<!-- docs-check\n{WRITE}\n{extra}{sources}\n-->\n"
            f"| row | value | note |\n|---|---:|---|\n{rows}\nText after.\n")


def check(tmp_path, text: str, fast: bool = False):
    doc = tmp_path / "doc.md"
    doc.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    return docs_check.check_files([doc], out, fast=fast)


GOOD_SOURCES = "| one | m.json:a/b | - |\n| two | m.json:a/b / m.json:n | ~ |"


def test_a_table_that_agrees_passes(tmp_path):
    n, errors = check(tmp_path, page("| one | 0.581 m | words 12 |\n| two | 0.194 | 3.2 ms |",
                                     GOOD_SOURCES))
    assert (n, errors) == (2, [])


def test_a_wrong_number_is_reported_with_its_row_column_and_value(tmp_path):
    n, errors = check(tmp_path, page("| one | 0.591 m | words |\n| two | 0.194 | 3.2 ms |",
                                     GOOD_SOURCES))
    assert n == 2 and len(errors) == 1
    assert re.search(r"doc\.md:\d+: row 'one', column 'value': the table says 0\.591, "
                     r"m\.json:a/b gives 0\.5812", errors[0])


@pytest.mark.parametrize("shown, ok", [
    ("0.581 m", True), ("0.5812 m", True), ("0.58 m", True), ("0.6 m", True), ("581.2 mm", True),
    ("581 mm", True), ("0.582 m", False), ("0.5813 m", False), ("580 mm", False),
    ("5.812e-1 m", True), ("5.81e-1 m", True), ("5.82e-1 m", False),
])
def test_the_digits_shown_set_the_tolerance(tmp_path, shown, ok):
    _, errors = check(tmp_path, page(f"| one | {shown} | – |", "| one | m.json:a/b | - |"))
    assert (errors == []) is ok


@pytest.mark.parametrize("tol, ok", [("rel 0.05", True), ("rel 0.01", False),
                                     ("abs 0.02", True), ("abs 0.01", False)])
def test_a_stated_tolerance(tmp_path, tol, ok):
    _, errors = check(tmp_path, page("| one | 0.60 m | – |", "| one | m.json:a/b | - |",
                                     f"tol: {tol}\n"))
    assert (errors == []) is ok


def test_csv_sources_select_a_row_or_aggregate_a_column(tmp_path):
    rows = "| one | 1.5, 3 | -4.25 |\n| two | 4.25 | 1.5 |"
    sources = ("| one | t.csv[k=x]:v, t.csv:max(w) | t.csv[k=y]:v |\n"
               "| two | t.csv:absmax(v) | t.csv:max(v * w / w) |")
    assert check(tmp_path, page(rows, sources)) == (5, [])


def test_a_timing_cell_must_show_a_number(tmp_path):
    _, errors = check(tmp_path, page("| one | 0.581 m | |", "| one | m.json:a/b | ~ |"))
    assert len(errors) == 1 and "a number should be shown" in errors[0]


def test_a_missing_value_never_agrees(tmp_path):
    _, errors = check(tmp_path, page("| one | 0 | – |", "| one | m.json:t | - |"))
    assert len(errors) == 1


def test_a_cell_must_name_as_many_sources_as_it_shows_numbers(tmp_path):
    _, errors = check(tmp_path, page("| one | 0.581 m, 3 | – |", "| one | m.json:a/b | - |"))
    assert len(errors) == 1 and "shows 2 number(s)" in errors[0]


def test_an_unknown_key_is_reported(tmp_path):
    _, errors = check(tmp_path, page("| one | 0.581 m | – |", "| one | m.json:a/c | - |"))
    assert len(errors) == 1 and "no key 'c'" in errors[0]


def test_a_failing_command_is_reported(tmp_path):
    text = page("| one | 0.581 m | – |", "| one | m.json:a/b | - |", "run: exit 3\n")
    _, errors = check(tmp_path, text)
    assert len(errors) == 1 and "`exit 3` exited with 3" in errors[0]


@pytest.mark.parametrize("rows, sources, message", [
    ("| one | 0.581 m | – |\n| two | 1 | – |", "| one | m.json:a/b | - |",
     "row 'two' has no source row"),
    ("| one | 0.581 m | – |", "| one | m.json:a/b | - |\n| three | m.json:n | - |",
     "names a row 'three'"),
    ("| one | 0.581 m | – |", "| one | m.json:a/b |", "has 2 cells after the first"),
])
def test_rows_and_sources_correspond_one_to_one(tmp_path, rows, sources, message):
    with pytest.raises(docs_check.MarkerError, match=message):
        check(tmp_path, page(rows, sources))


def test_fast_leaves_out_slow_tables(tmp_path):
    text = page("| one | 0.591 m | – |", "| one | m.json:a/b | - |", "slow: a minute\n")
    assert check(tmp_path, text, fast=True) == (0, [])


def test_exit_status(tmp_path, capsys):
    doc = tmp_path / "doc.md"
    doc.write_text(page("| one | 0.581 m | – |", "| one | m.json:a/b | - |"))
    assert docs_check.main([str(doc)]) == 0
    doc.write_text(page("| one | 0.591 m | – |", "| one | m.json:a/b | - |"))
    assert docs_check.main([str(doc)]) == 1
    doc.write_text(page("| one | 0.591 m | – |", "| one | m.json:a/b | - |", "tol: loose\n"))
    assert docs_check.main([str(doc)]) == 2
    assert "error: " in capsys.readouterr().err


def tables(path: Path):
    """(line, data rows) of every markdown table in a file."""
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].lstrip().startswith("|") and i + 1 < len(lines) \
                and re.match(r"^\s*\|[\s:|-]+\|\s*$", lines[i + 1]):
            start, i = i, i + 2
            rows = []
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                rows.append(lines[i])
                i += 1
            yield start + 1, rows
        else:
            i += 1


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_table_of_numbers_in_the_docs_is_checked(path):
    marked = {c.line for c in docs_check.parse(path)}
    unmarked = [line for line, rows in tables(path)
                if line not in marked
                and any(re.search(r"\d", "|".join(docs_check.split_row(r)[1:])) for r in rows)]
    assert unmarked == [], f"{path.name}: tables without a docs-check marker at lines {unmarked}"
