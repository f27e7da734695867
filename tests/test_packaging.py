"""Installs anywhere: nothing the build reads points at one machine; CI allows no skips.

The lock pins every package by name and version only (hashes allowed), so pip resolves it from
the public index; the lock, pyproject.toml, the Makefile and .ci/run name no local path, no
`file:` URL and no machine-specific folder. The skip guard of tests/conftest.py is tested with
pytester on a throw-away test file.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]
BUILD_FILES = ("requirements.lock", "pyproject.toml", "Makefile", ".ci/run")

# name==version, then optionally --hash=ALGO:HEX options (pip's hash-checking mode)
LOCK_LINE = re.compile(r"^[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?==[A-Za-z0-9.+!_-]+"
                       r"(?:\s+--hash=[a-z0-9]+:[0-9a-f]+)*$")
MACHINE_PATH = re.compile(
    r"file:"                                          # file: URLs, any form
    r"|(?<![\w.$}-])/(?:tmp|root|home|Users|opt|var|mnt|srv|media|private|work|nix|scratch)"
    r"(?:/|\b)"                                       # absolute machine folders
    r"|(?<![\w])~/|\$HOME\b|\$\{HOME\}"               # a user's home
    r"|\b[A-Za-z]:\\"                                 # Windows drives
    r"|(?:^|[\s'\"=])\.\./"                           # paths above the checkout
    r"|--find-links|--no-index|\bPIP_FIND_LINKS="     # local wheel folders for pip
)


def lock_problems(text: str) -> list[str]:
    """Lines of a requirements lock that are not `name==version` (with optional hashes)."""
    joined = re.sub(r"\\\n\s*", " ", text)  # pip's line continuations
    out = []
    for n, line in enumerate(joined.splitlines(), 1):
        line = re.sub(r"(?:^|\s)#.*$", "", line).strip()  # comments, not a URL's #fragment
        if line and not LOCK_LINE.match(line):
            out.append(f"line {n}: {line!r} is not name==version")
    return out


def machine_path_problems(text: str) -> list[str]:
    """Lines that point at a local path, a file: URL or a machine-specific folder."""
    return [f"line {n}: {line.strip()!r}" for n, line in enumerate(text.splitlines(), 1)
            if MACHINE_PATH.search(line)]


def direct_references(pyproject: dict) -> list[str]:
    """Requirements of pyproject.toml installed from a URL or path (`name @ ...`), not the index."""
    project = pyproject.get("project", {})
    reqs = list(pyproject.get("build-system", {}).get("requires", []))
    reqs += project.get("dependencies", [])
    for extra in project.get("optional-dependencies", {}).values():
        reqs += extra
    return [r for r in reqs if "@" in r]


OLD_LOCK_LINES = (  # three lines of the lock before the fix (df28906), shortened hashes
    "control @ file:///tmp/dl/control-0.10.2-py3-none-any.whl#sha256=8f7b5c58f5ccd761a6",
    "scipy @ file:///tmp/dl/scipy-1.17.1-cp311-cp311-manylinux_2_28_x86_64.whl#sha256=43af8d",
    "tqdm @ file:///tmp/dl/tqdm-4.70.1-py3-none-any.whl#sha256=c293e525e6fef9c20e8728fd46",
)


def test_lock_pins_name_and_version_only():
    assert lock_problems((ROOT / "requirements.lock").read_text()) == []


@pytest.mark.parametrize("name", BUILD_FILES)
def test_build_files_point_at_no_machine(name):
    assert machine_path_problems((ROOT / name).read_text()) == []


def test_pyproject_installs_everything_from_the_index():
    assert direct_references(tomllib.loads((ROOT / "pyproject.toml").read_text())) == []


def test_lock_pins_every_package_the_project_names():
    """Every dependency of pyproject.toml (all extras) has a pin: nothing floats in CI."""
    def norm(name):
        return re.sub(r"[-_.]+", "-", name).lower()

    pinned = {norm(line.split("==")[0]) for line in
              (ROOT / "requirements.lock").read_text().splitlines() if "==" in line}
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = project["dependencies"] + sum(project["optional-dependencies"].values(), [])
    names = {norm(re.match(r"[A-Za-z0-9._-]+", r).group(0)) for r in reqs}
    assert names - pinned == set()


def test_the_ros_extra_pins_exact_versions():
    """The ROS 2 wheels exist under the same names for several distributions (ros-rclpy 7.1.6 is
    Jazzy, 9.1.2 Kilted): only `==` keeps the extra on one distribution."""
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]["ros"]
    exact = re.compile(r"[A-Za-z0-9._\[\]-]+==[0-9.]+")
    assert extra and [r for r in extra if not exact.fullmatch(r)] == []


def test_the_core_suite_may_skip_under_every_needs_folder_and_only_there():
    """`make test-core` allows skips under each tests/needs_*/ folder (one per optional extra)."""
    line = next(x for x in (ROOT / "Makefile").read_text().splitlines()
                if "SYNTRACK_SKIPS_ONLY_UNDER=" in x and not x.lstrip().startswith("#"))
    allowed = re.search(r"SYNTRACK_SKIPS_ONLY_UNDER=(\S+)", line).group(1).split(",")
    folders = sorted(f"tests/{p.name}/" for p in (ROOT / "tests").glob("needs_*") if p.is_dir())
    assert sorted(allowed) == folders


@pytest.mark.parametrize("line", OLD_LOCK_LINES)
def test_the_old_file_url_lines_are_refused(line):
    assert lock_problems(line) and machine_path_problems(line)


@pytest.mark.parametrize("line", [
    "numpy==2.4.6", "typing_extensions==4.16.0", "tzdata==2026.6",
    "numpy==2.4.6 --hash=sha256:0123abcd", "numpy==2.4.6 \\\n    --hash=sha256:0123abcd",
    "# a comment", "",
])
def test_lock_accepts_plain_pins(line):
    assert lock_problems(line) == []


@pytest.mark.parametrize("line", [
    "numpy>=2.0", "numpy", "-e .", "./wheels/numpy-2.4.6.whl", "numpy @ https://example.org/x.whl",
    "--find-links wheels", "-r other.txt",
])
def test_lock_refuses_anything_but_pins(line):
    assert lock_problems(line)


@pytest.mark.parametrize("line", [
    "\tpip install --find-links /opt/wheels -e .", "VENV := /home/alice/venvs/syntrack",
    "cp ~/wheels/x.whl .", "cd ../other-checkout", "export PIP_FIND_LINKS=/srv/wheels",
    "pip install C:\\wheels\\x.whl", 'dependencies = ["tqdm @ file:/tmp/tqdm.whl"]',
])
def test_machine_paths_are_found(line):
    assert machine_path_problems(line)


@pytest.mark.parametrize("line", [
    "#!/usr/bin/env bash", "\t$(PY) -m pytest -q", "VENV ?= .venv", 'cd "$(dirname "$0")/.."',
    "work=$(mktemp -d)", "unset PIP_FIND_LINKS",
])
def test_ordinary_build_lines_pass(line):
    assert machine_path_problems(line) == []


def test_license_is_the_declared_mit():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"]
    text = (ROOT / "LICENSE").read_text()
    assert declared == "MIT"
    assert text.startswith("MIT License") and "Copyright (c) 2026 the syntrack developers" in text


# -- the CI skip guard (tests/conftest.py) ----------------------------------------------------

SKIPPING_TESTS = """
import pytest

def test_runs():
    pass

def test_skips():
    pytest.skip("needs the mujoco extra")

@pytest.mark.skipif(True, reason="marked skip")
def test_marked():
    pass
"""


@pytest.fixture
def guarded(pytester, monkeypatch):
    """A pytester folder with the project's conftest (and so its skip guard), with neither of
    the guard's variables set (the tests set what they test)."""
    monkeypatch.delenv("SYNTRACK_FORBID_SKIPS", raising=False)
    monkeypatch.delenv("SYNTRACK_SKIPS_ONLY_UNDER", raising=False)
    pytester.makeconftest((ROOT / "tests" / "conftest.py").read_text())
    return pytester


def test_skips_fail_the_session_in_ci(guarded, monkeypatch):
    monkeypatch.setenv("SYNTRACK_FORBID_SKIPS", "1")
    guarded.makepyfile(test_some=SKIPPING_TESTS)
    result = guarded.runpytest("-q")
    result.assert_outcomes(passed=1, skipped=2)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*2 test(s) skipped*SYNTRACK_FORBID_SKIPS*",
                                 "*test_skips*needs the mujoco extra*",
                                 "*test_marked*marked skip*"])


def test_a_skipped_module_fails_the_session_in_ci(guarded, monkeypatch):
    monkeypatch.setenv("SYNTRACK_FORBID_SKIPS", "1")
    guarded.makepyfile(test_mod='import pytest\npytest.importorskip("no_such_module_xyz")\n'
                                'def test_x():\n    pass\n')
    result = guarded.runpytest("-q")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*test_mod.py*no_such_module_xyz*"])


def test_an_expected_failure_fails_the_session_in_ci(guarded, monkeypatch):
    monkeypatch.setenv("SYNTRACK_FORBID_SKIPS", "1")
    guarded.makepyfile(test_x='import pytest\n@pytest.mark.xfail(reason="known bug")\n'
                              'def test_x():\n    assert False\n')
    result = guarded.runpytest("-q")
    result.assert_outcomes(xfailed=1)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*test_x*xfail: known bug*"])


def test_the_core_suite_may_skip_only_under_the_named_folder(guarded, monkeypatch):
    monkeypatch.delenv("SYNTRACK_FORBID_SKIPS", raising=False)
    monkeypatch.setenv("SYNTRACK_SKIPS_ONLY_UNDER", "needs_extra/")
    guarded.mkpydir("needs_extra")
    (guarded.path / "needs_extra" / "test_extra.py").write_text(
        'import pytest\ndef test_e():\n    pytest.skip("needs the extra")\n')
    guarded.makepyfile(test_core="def test_ok():\n    pass\n")
    assert guarded.runpytest("-q").ret == pytest.ExitCode.OK
    guarded.makepyfile(test_other='import pytest\ndef test_s():\n    pytest.skip("no")\n')
    result = guarded.runpytest("-q")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*SYNTRACK_SKIPS_ONLY_UNDER=needs_extra/ set*",
                                 "*test_other.py::test_s: Skipped: no*"])


def test_skips_are_clean_skips_for_a_developer(guarded, monkeypatch):
    monkeypatch.delenv("SYNTRACK_FORBID_SKIPS", raising=False)
    guarded.makepyfile(test_some=SKIPPING_TESTS)
    result = guarded.runpytest("-q", "-rs")
    result.assert_outcomes(passed=1, skipped=2)
    assert result.ret == pytest.ExitCode.OK
    result.stdout.fnmatch_lines(["*SKIPPED*needs the mujoco extra*"])


def test_a_clean_session_passes_in_ci(guarded, monkeypatch):
    monkeypatch.setenv("SYNTRACK_FORBID_SKIPS", "1")
    guarded.makepyfile(test_ok="def test_ok():\n    pass\n")
    assert guarded.runpytest("-q").ret == pytest.ExitCode.OK


@pytest.mark.parametrize("target", ["test", "test-core", "lint", "docs", "docs-check"])
def test_ci_script_runs_the_checks(target):
    """.ci/run calls each stage literally, with the pip cache bypassed and skips forbidden."""
    text = (ROOT / ".ci" / "run").read_text()
    code = [line.split("#", 1)[0] for line in text.splitlines()]
    assert any(re.search(rf"\bmake {target}(?:\s|$)", line) for line in code)
    assert "PIP_NO_CACHE_DIR=1" in text and "SYNTRACK_FORBID_SKIPS=1" in text
