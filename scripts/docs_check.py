"""Check every table of numbers in the docs against the commands that produce it.

    .venv/bin/python scripts/docs_check.py [--fast] [--keep DIR] README.md docs/*.md docs/*/*.md

Each checked table has, just above it, a marker comment that names the commands and, per cell,
where the number comes from. The marker holds a table of its own, one row per row of the
table, matched by the first cell:

    <!-- docs-check
    run: syntrack run paper-eight --no-plots --quiet --out {out}/eight
    tol: digits
    | paper-eight | eight/metrics.json:whole/rmse_position_m | - | ~ |
    -->

`note:` lines are for the reader (e.g. why a column is not compared). `run:` lines are shell
commands, run once per check from the repository root with the
environment's `bin/` first on PATH; `{out}` is a scratch folder (kept with --keep). `slow:`
(with a reason) marks a table that --fast leaves out. A cell's source is one of:

- `-`: not a number to check (words, citations, a dash);
- `~`: a number that is not reproducible here (a timing): it must be present, its value is
  not compared;
- `FILE:PATH` in a JSON or TOML file, PATH split on `/` (`summary.json:metrics/x.y/p50`);
- `FILE.csv[COL=VALUE]:COLUMN`, the row where COL is VALUE, or `FILE.csv:AGG(EXPR)` with AGG
  one of max, min, absmax, mean, last over a pandas expression of the columns;
- `A / B` or `A * B`, the ratio or product of two sources; several numbers in one cell take
  sources separated by `, ` in the order they appear.

Sources are in SI units; a number shown in mm, µm or ms is converted. Tolerances (`tol:`):
`digits` (the default: the value rounded to the digits shown must be the number shown, i.e.
within half a unit of its last digit), `rel X` or `abs X`. Every row and every cell must have a
source, so a table cannot grow a number nobody checks.

A file named README.md is checked as the front page too (`readme_problems`): at most
README_MAX_LINES lines (the rest belongs in docs/, the site), and every relative link in it
names a file or folder that exists. Exit status 0 when everything agrees, 1 when a number
differs, a command fails or the README breaks those rules, 2 for a malformed marker.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README_MAX_LINES = 200
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")  # [text](target), ![alt](target)
MARKER_START = "<!-- docs-check"
MARKER_END = "-->"
NUMBER = re.compile(r"(?<![\w.])([-−+]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:[eE][-+−]?\d+)?)"
                    r"\s*(mm|µm|um|ms|µs)?(?!(?!x\b)\w)")  # 350x is a number, k1 is not
UNIT_SCALE = {None: 1.0, "mm": 1e-3, "µm": 1e-6, "um": 1e-6, "ms": 1e-3, "µs": 1e-6}
AGGREGATES = {"max": lambda s: s.max(), "min": lambda s: s.min(),
              "absmax": lambda s: s.abs().max(), "mean": lambda s: s.mean(),
              "last": lambda s: s.iloc[-1]}


class MarkerError(Exception):
    """A marker or its table is malformed (exit status 2)."""


@dataclass
class Check:
    """One marked table: where it is, what to run, and the source of every cell."""

    path: Path
    line: int                       # 1-based line of the table's header
    commands: list[str]
    tol: tuple[str, float]
    slow: str | None
    header: list[str]
    rows: list[tuple[int, list[str]]]                       # (line, cells)
    sources: dict[str, list[str]] = field(default_factory=dict)


def split_row(line: str) -> list[str]:
    """Cells of a markdown table row (`\\|` is a literal bar)."""
    body = line.strip()
    if body.startswith("|"):
        body = body[1:]
    if body.endswith("|") and not body.endswith("\\|"):
        body = body[:-1]
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def row_key(cell: str) -> str:
    return re.sub(r"[*`]", "", cell).strip()


def parse(path: Path) -> list[Check]:
    """Every marked table of a markdown file."""
    lines = path.read_text().splitlines()
    checks, i = [], 0
    while i < len(lines):
        if not lines[i].strip().startswith(MARKER_START):
            i += 1
            continue
        start = i
        commands, tol, slow, sources = [], ("digits", 0.0), None, {}
        i += 1
        while i < len(lines) and lines[i].strip() != MARKER_END:
            text = lines[i].strip()
            where = f"{path}:{i + 1}"
            if text.startswith("run:"):
                commands.append(text[4:].strip())
            elif text.startswith("tol:"):
                tol = parse_tol(text[4:].strip(), where)
            elif text.startswith("note:"):
                pass  # for the reader: why a table or a column is not compared
            elif text.startswith("slow:"):
                slow = text[5:].strip() or "slow"
            elif text.startswith("|"):
                cells = split_row(text)
                sources[row_key(cells[0])] = cells[1:]
            elif text:
                raise MarkerError(f"{where}: unknown marker line {text!r}")
            i += 1
        if i == len(lines):
            raise MarkerError(f"{path}:{start + 1}: marker not closed by {MARKER_END!r}")
        i += 1
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i + 1 >= len(lines) or not lines[i].lstrip().startswith("|"):
            raise MarkerError(f"{path}:{start + 1}: no table right after the marker")
        header_line = i
        header = split_row(lines[i])
        i += 2  # the header and the |---| line
        rows = []
        while i < len(lines) and lines[i].lstrip().startswith("|"):
            rows.append((i + 1, split_row(lines[i])))
            i += 1
        check = Check(path, header_line + 1, commands, tol, slow, header, rows, sources)
        validate(check)
        checks.append(check)
    return checks


def parse_tol(text: str, where: str) -> tuple[str, float]:
    parts = text.split()
    if parts == ["digits"]:
        return ("digits", 0.0)
    if len(parts) == 2 and parts[0] in ("rel", "abs"):
        try:
            return (parts[0], float(parts[1]))
        except ValueError:
            pass
    raise MarkerError(f"{where}: tol must be 'digits', 'rel X' or 'abs X', not {text!r}")


def validate(check: Check) -> None:
    """Rows and sources correspond one to one, with a source for every cell."""
    keys = [row_key(cells[0]) for _, cells in check.rows]
    for line, cells in check.rows:
        key = row_key(cells[0])
        if key not in check.sources:
            raise MarkerError(f"{check.path}:{line}: row {key!r} has no source row in its marker")
        if len(check.sources[key]) != len(cells) - 1:
            raise MarkerError(f"{check.path}:{line}: row {key!r} has {len(cells) - 1} cells "
                              f"after the first, its marker row {len(check.sources[key])}")
    for key in check.sources:
        if key not in keys:
            raise MarkerError(f"{check.path}:{check.line}: the marker names a row {key!r} that "
                              "the table does not have")


def numbers_in(cell: str) -> list[tuple[float, float, str]]:
    """(value in SI, half a unit of the last digit shown in SI, text) of each number shown."""
    cell = re.sub(r"`[^`]*`", "", cell).replace("*", "")
    out = []
    for m in NUMBER.finditer(cell):
        text = m.group(1).replace("−", "-").replace(",", "")
        mantissa, _, exponent = text.lower().partition("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        scale = UNIT_SCALE[m.group(2)]
        half_unit = 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))
        out.append((float(text) * scale, half_unit * scale, m.group(0).strip()))
    return out


def load(path: Path):
    if path.suffix == ".json":
        return json.loads(path.read_text())
    if path.suffix == ".toml":
        return tomllib.loads(path.read_text())
    if path.suffix == ".csv":
        import pandas as pd

        return pd.read_csv(path)
    raise MarkerError(f"{path}: only .json, .toml and .csv sources are read")


def resolve(source: str, out: Path, cache: dict) -> float:
    """The number a source names (see the module docstring)."""
    depth = 0
    for i, ch in enumerate(source):  # A / B at the top level, not inside AGG(...)
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0 and source.startswith(" / ", i):
            return resolve(source[:i], out, cache) / resolve(source[i + 3:], out, cache)
        if depth == 0 and source.startswith(" * ", i):
            return resolve(source[:i], out, cache) * resolve(source[i + 3:], out, cache)
    m = re.fullmatch(r"([^:\[\]]+?)(?:\[([^=\]]+)=([^\]]+)\])?:(.+)", source)
    if not m:
        raise MarkerError(f"source {source!r} is not FILE:PATH or FILE.csv[COL=VALUE]:COLUMN")
    name, col, value, key = m.groups()
    file = out / name
    if file not in cache:
        if not file.exists():
            raise LookupError(f"{name} was not written by the marker's commands")
        cache[file] = load(file)
    data = cache[file]
    if file.suffix == ".csv":
        if col is not None:
            rows = data[data[col].astype(str) == value]
            if len(rows) != 1:
                raise LookupError(f"{name}: {len(rows)} rows with {col} = {value}")
            return float(rows.iloc[0][key])
        agg = re.fullmatch(r"(\w+)\((.+)\)", key)
        if agg and agg.group(1) in AGGREGATES:
            return float(AGGREGATES[agg.group(1)](data.eval(agg.group(2))))
        raise MarkerError(f"source {source!r}: a CSV source needs [COL=VALUE] or AGG(EXPR)")
    for part in key.split("/"):
        if isinstance(data, list):
            data = data[int(part)]
        elif isinstance(data, dict) and part in data:
            data = data[part]
        else:
            raise LookupError(f"{name}: no key {part!r} (in {key!r})")
    if data is None:
        return math.nan
    return float(data)


def agrees(shown: float, half_unit: float, value: float, tol: tuple[str, float]) -> bool:
    kind, x = tol
    if not math.isfinite(value):
        return False
    if kind == "digits":
        return abs(value - shown) <= half_unit * (1 + 1e-9) + 1e-15
    if kind == "rel":
        return abs(value - shown) <= x * abs(shown)
    return abs(value - shown) <= x


def tol_text(tol: tuple[str, float], half_unit: float) -> str:
    kind, x = tol
    return {"digits": f"±{half_unit:.3g}", "rel": f"±{x:.3g} relative", "abs": f"±{x:g}"}[kind]


def run_commands(check: Check, out: Path, done: set[str], env: dict) -> list[str]:
    """Run the check's commands not yet run; the failures as messages."""
    errors = []
    for command in check.commands:
        expanded = command.replace("{out}", shlex.quote(str(out)))
        if expanded in done:
            continue
        done.add(expanded)
        t0 = time.perf_counter()
        proc = subprocess.run(["bash", "-c", expanded], cwd=ROOT, env=env, text=True,
                              capture_output=True)
        print(f"  ran in {time.perf_counter() - t0:5.1f} s: {command}", flush=True)
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            errors.append(f"{check.path}:{check.line}: `{command}` exited with "
                          f"{proc.returncode}: {' / '.join(tail)}")
    return errors


def compare(check: Check, out: Path, cache: dict) -> tuple[int, list[str]]:
    """(numbers compared, mismatch messages) of one table whose commands have run."""
    n, errors = 0, []
    for line, cells in check.rows:
        key = row_key(cells[0])
        for column, cell, source in zip(check.header[1:], cells[1:], check.sources[key],
                                        strict=True):
            where = f"{check.path}:{line}: row {key!r}, column {column!r}"
            shown = numbers_in(cell)
            if source == "-":
                continue
            if source == "~":
                if not shown:
                    errors.append(f"{where}: a number should be shown, the cell is {cell!r}")
                continue
            parts = [s.strip() for s in source.split(", ")]
            if len(parts) != len(shown):
                errors.append(f"{where}: the cell {cell!r} shows {len(shown)} number(s), its "
                              f"source names {len(parts)}")
                continue
            for part, (value, half_unit, text) in zip(parts, shown, strict=True):
                n += 1
                try:
                    got = resolve(part, out, cache)
                except (LookupError, KeyError, ValueError) as exc:
                    errors.append(f"{where}: {part}: {exc}")
                    continue
                if not agrees(value, half_unit, got, check.tol):
                    errors.append(f"{where}: the table says {text}, {part} gives {got:.6g} "
                                  f"({tol_text(check.tol, half_unit)} in SI units)")
    return n, errors


def readme_problems(path: Path) -> list[str]:
    """What breaks the front page's rules: too many lines, a relative link to nothing."""
    text = path.read_text()
    problems = []
    n_lines = len(text.splitlines())
    if n_lines > README_MAX_LINES:
        problems.append(f"{path}: {n_lines} lines, more than {README_MAX_LINES}: move a section "
                        "into docs/")
    for m in LINK.finditer(text):
        target = m.group(1)
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL, or an anchor of the page itself
        file = target.split("#", 1)[0]
        if not (path.parent / file).exists():
            line = text.count("\n", 0, m.start()) + 1
            problems.append(f"{path}:{line}: the link {target!r} names no file")
    return problems


def environment() -> dict:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def check_files(paths: list[Path], out: Path, fast: bool = False) -> tuple[int, list[str]]:
    """(numbers compared, messages of everything that disagrees or failed)."""
    checks = [c for p in paths for c in parse(p)]
    done: set[str] = set()
    env = environment()
    total = 0
    errors = [p for path in paths if path.name == "README.md" for p in readme_problems(path)]
    for check in checks:
        label = f"{check.path}:{check.line}"
        if fast and check.slow:
            print(f"{label}: left out by --fast ({check.slow})")
            continue
        print(f"{label}: {len(check.rows)} rows", flush=True)
        failed = run_commands(check, out, done, env)
        if failed:
            errors += failed
            continue
        n, wrong = compare(check, out, {})
        total += n
        errors += wrong
        print(f"{label}: {n} numbers compared, {len(wrong)} differ", flush=True)
    return total, errors


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path, help="markdown files")
    ap.add_argument("--fast", action="store_true", help="leave out the tables marked slow")
    ap.add_argument("--keep", type=Path, help="write the commands' outputs here and keep them")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        if args.keep:
            args.keep.mkdir(parents=True, exist_ok=True)
            total, errors = check_files(args.files, args.keep.resolve(), args.fast)
        else:
            with tempfile.TemporaryDirectory(prefix="docs-check-") as out:
                total, errors = check_files(args.files, Path(out), args.fast)
    except MarkerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for message in errors:
        print(message, file=sys.stderr)
    print(f"docs-check: {total} numbers compared in {time.perf_counter() - t0:.0f} s, "
          f"{len(errors)} problem(s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
