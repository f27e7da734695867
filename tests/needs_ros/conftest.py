"""Tests that need the `ros` extra (ROS 2 Kilted from PyPI), each run inside the network sandbox.

Without the extra they are skipped, each with a reason. With it, a test here never runs in the
ordinary test process: pytest_runtest_protocol re-executes it, alone, in a fresh sandbox
(syntrack.ros.sandbox.sandboxed: `python -m pytest -q -p no:cacheprovider NODEID`, the
environment kept) and reports the child's result and output as its own. Inside the sandbox the
test runs as usual. A test that cannot create the namespaces (not root, no `unshare` or `ip`)
fails; it is not skipped.

A hook, not an autouse fixture, does the re-execution: a fixture would run after the test's
other fixtures had been set up in the ordinary process (`ros_context` among them), and it could
end the test there only by skipping it. Tests marked `ros_host` run in the ordinary process (to
check the sandbox from outside) and must not touch rclpy. Modules here import rclpy and the
messages inside their tests (or through the fixtures), never at module level, so that they are
collected, and reported as skipped, without the extra.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _pytest.reports import TestReport

from syntrack.ros.sandbox import NETWORK_VAR, in_sandbox, require_sandbox, sandboxed

# a real robot's opt-out of the sandbox (SYNTRACK_ROS_NETWORK=host) never reaches a test, nor
# the nodes they start: every ROS process of the suite runs in the network sandbox
os.environ.pop(NETWORK_VAR, None)

HERE = Path(__file__).resolve().parent
REASON = "needs the ros extra: pip install 'syntrack[ros]'"
HOST_MARK = "ros_host"
CHILD_TIMEOUT_S = 600


def ros_installed() -> bool:
    """Whether rclpy can be imported (found without importing it)."""
    return importlib.util.find_spec("rclpy") is not None


def pytest_configure(config):
    config.addinivalue_line(
        "markers", f"{HOST_MARK}: runs in the ordinary test process, outside the ROS sandbox")


def pytest_collection_modifyitems(config, items):
    """Skip the items of this folder, and only those, when the ros extra is missing."""
    if ros_installed():
        return
    skip = pytest.mark.skip(reason=REASON)
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)


def _child_report(item, when: str, outcome: str, longrepr, duration_s: float, output: str):
    return TestReport(item.nodeid, item.location, {k: 1 for k in item.keywords}, outcome,
                      longrepr, when, sections=[("Captured output in the sandbox", output)]
                      if output else [], duration=duration_s, start=time.time(), stop=time.time())


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_protocol(item, nextitem):
    """Outside a sandbox, run the item in a fresh one and report the child's outcome. (pytest
    calls this hook for every item of the session, so the items of other folders are left
    alone here.)"""
    if HERE not in item.path.resolve().parents:
        return None
    if in_sandbox() or not ros_installed() or item.get_closest_marker(HOST_MARK):
        return None
    item.ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
    argv = sandboxed([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                      item.nodeid])
    start = time.perf_counter()
    try:
        done = subprocess.run(argv, cwd=item.config.rootpath, capture_output=True, text=True,
                              timeout=CHILD_TIMEOUT_S)
        code, output = done.returncode, done.stdout + done.stderr
    except (OSError, subprocess.TimeoutExpired) as error:
        code, output = -1, f"{type(error).__name__}: {error}"
    duration_s = time.perf_counter() - start
    passed = code == 0
    why = None if passed else (f"the test failed in the ROS sandbox (exit {code}): "
                               f"{' '.join(argv[:3])} ... {item.nodeid}\n{output}")
    for when in ("setup", "call", "teardown"):
        outcome = "failed" if when == "call" and not passed else "passed"
        report = _child_report(item, when, outcome, why if outcome == "failed" else None,
                               duration_s if when == "call" else 0.0,
                               output if when == "call" and passed else "")
        item.ihook.pytest_runtest_logreport(report=report)
    # what runtestprotocol's teardown would do: finish the fixtures of modules the next item
    # leaves (the child ran this item's own), so a host test after it starts clean
    item.session._setupstate.teardown_exact(nextitem)
    item.ihook.pytest_runtest_logfinish(nodeid=item.nodeid, location=item.location)
    return True


@pytest.fixture
def ros_context():
    """An initialised rclpy Context of its own, shut down after the test; refuses (raises
    NotSandboxedError) outside the sandbox, before rclpy is touched."""
    require_sandbox()
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


@pytest.fixture
def peers_cmd():
    """argv prefix of tests/needs_ros/ros_peers.py (run it in the test's own sandbox)."""
    return [sys.executable, str(HERE / "ros_peers.py")]
