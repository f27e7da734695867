import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
EXAMPLES = ROOT / "examples"

# CI (.ci/run, `make test`) installs every extra, so a skip there means a test did not run:
# with this variable set, any skipped test or module fails the session, and so does an
# expected failure (an xfail is a known bug or a test that cannot pass). A developer running
# `pytest` directly without the mujoco extra gets ordinary skips with their reasons.
FORBID_SKIPS = "SYNTRACK_FORBID_SKIPS"
# `make test-core` (the suite on the dev extra alone) allows the skips under these folders only
# (comma- or colon-separated)
SKIPS_ONLY_UNDER = "SYNTRACK_SKIPS_ONLY_UNDER"
_skipped: list[tuple[str, str]] = []


def _skip_reason(report) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _guarded() -> bool:
    return bool(os.environ.get(FORBID_SKIPS) or os.environ.get(SKIPS_ONLY_UNDER))


def _allowed_folders() -> tuple[str, ...]:
    text = os.environ.get(SKIPS_ONLY_UNDER) or ""
    return tuple(p.strip() for p in text.replace(":", ",").split(",") if p.strip())


def _record_skip(report) -> None:
    allowed = _allowed_folders()
    if allowed and report.skipped and report.nodeid.startswith(allowed):
        return
    if report.skipped and hasattr(report, "wasxfail"):
        _skipped.append((report.nodeid, f"xfail: {report.wasxfail}"))
    elif report.skipped:
        _skipped.append((report.nodeid, _skip_reason(report)))


def pytest_runtest_logreport(report):
    _record_skip(report)


def pytest_collectreport(report):
    _record_skip(report)


def pytest_sessionfinish(session, exitstatus):
    passing = (pytest.ExitCode.OK, pytest.ExitCode.NO_TESTS_COLLECTED)
    if _guarded() and _skipped and exitstatus in passing:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter):
    if _guarded() and _skipped:
        terminalreporter.section("skips are failures here", sep="=", red=True, bold=True)
        allowed = os.environ.get(SKIPS_ONLY_UNDER)
        why = (f"{SKIPS_ONLY_UNDER}={allowed} set (only tests there may skip)" if allowed else
               f"{FORBID_SKIPS} set (every extra is installed, so nothing may be skipped)")
        terminalreporter.line(f"{len(_skipped)} test(s) skipped or xfailed with {why}:")
        for nodeid, reason in _skipped:
            terminalreporter.line(f"  {nodeid}: {reason}")


@pytest.fixture
def syntrack_cmd():
    """The installed `syntrack` console script (same environment as the tests)."""
    exe = Path(sys.executable).parent / "syntrack"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "syntrack"]


@pytest.fixture
def cli_env():
    env = dict(os.environ)
    env.pop("PYTHONWARNINGS", None)
    return env
