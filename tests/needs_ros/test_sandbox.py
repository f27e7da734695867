"""The ROS 2 network sandbox (syntrack.ros.sandbox, scripts/ros_sandbox): checked from outside
(tests marked ros_host, in the ordinary process) and from inside, and the re-execution of this
folder's tests in it (conftest.py). None of these tests imports rclpy."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from syntrack.ros import sandbox
from syntrack.ros.sandbox import NotSandboxedError, in_sandbox, require_sandbox, sandboxed

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "ros_sandbox"
# arguments a shell would split, expand or choke on; the sandbox passes them on verbatim
AWKWARD_ARGS = ["a b", "$HOME", "it's", "*", '"; exit 3', "", "--", "-c"]
REPORT = ("import json, os, sys; from syntrack.ros.sandbox import in_sandbox; "
          "print(json.dumps([sys.argv[1:], in_sandbox(), sorted(os.listdir('/dev/shm'))]))")


def _run(argv: list[str]) -> list:
    done = subprocess.run(argv, capture_output=True, text=True, check=True, timeout=60)
    return json.loads(done.stdout)


@pytest.mark.ros_host
def test_the_test_process_is_not_in_a_sandbox_and_refuses():
    assert not in_sandbox()
    with pytest.raises(NotSandboxedError) as refused:
        require_sandbox()
    message = str(refused.value)
    assert "scripts/ros_sandbox" in message and "\n" not in message


@pytest.mark.ros_host
def test_importing_the_sandbox_does_not_import_rclpy():
    code = "import sys, syntrack.ros.sandbox; print('rclpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "False"


# what other packages may import of syntrack.ros: the bag reader (rosbags, never rclpy), which
# `syntrack identify` reads bags with
ROS_FOR_OTHERS = {"syntrack.ros.bag_log"}


@pytest.mark.ros_host
def test_only_the_ros_package_and_the_cli_import_it_but_for_the_bag_reader():
    spec = importlib.util.spec_from_file_location("import_graph_check",
                                                  ROOT / "tests" / "test_import_graph.py")
    graph_module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(graph_module)
    others = {module: {m for m in imported if m == "syntrack.ros" or m.startswith("syntrack.ros.")}
              for module, imported in graph_module.import_graph().items()
              if not module.startswith(("syntrack.ros", "syntrack.cli"))}
    assert {m: ros for m, ros in others.items() if ros - ROS_FOR_OTHERS} == {}


@pytest.mark.ros_host
def test_the_bag_reader_and_identification_do_not_import_rclpy():
    code = ("import sys, syntrack.identify.readers, syntrack.ros.bag_log; "
            "print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


@pytest.mark.ros_host
@pytest.mark.parametrize("how", ["sandboxed", "script", "module"])
def test_a_command_runs_in_a_sandbox_with_its_arguments_verbatim(how):
    command = [sys.executable, "-c", REPORT, *AWKWARD_ARGS]
    argv = {"sandboxed": sandboxed(command), "script": [str(SCRIPT), *command],
            "module": [sys.executable, "-m", "syntrack.ros.sandbox", *command]}[how]
    args, sandboxed_now, shm = _run(argv)
    assert args == AWKWARD_ARGS
    assert sandboxed_now is True
    assert shm == []  # a private, empty /dev/shm


@pytest.mark.ros_host
def test_the_script_runs_the_same_line_as_the_module():
    assert f"'{sandbox.SANDBOX_SCRIPT}' ros_sandbox \"$@\"" in SCRIPT.read_text()
    assert os.access(SCRIPT, os.X_OK)


@pytest.mark.ros_host
def test_the_script_without_a_command_is_a_usage_error():
    done = subprocess.run([str(SCRIPT)], capture_output=True, text=True)
    assert done.returncode == 2 and "usage: scripts/ros_sandbox" in done.stderr


@pytest.mark.ros_host
def test_the_sandbox_dev_shm_is_private():
    marker = "syntrack-sandbox-probe"
    done = subprocess.run(sandboxed(["sh", "-c", f"touch /dev/shm/{marker} && ls /dev/shm"]),
                          capture_output=True, text=True, check=True)
    assert done.stdout.split() == [marker]
    assert not (Path("/dev/shm") / marker).exists()


@pytest.mark.ros_host
@pytest.mark.parametrize("inner", [
    # the line without `ip link set lo up`: loopback down
    "exec env ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \"$@\"",
    # loopback up but the discovery range unset
    "ip link set lo up; unset ROS_AUTOMATIC_DISCOVERY_RANGE; exec \"$@\"",
    # loopback up but the discovery range wider
    "ip link set lo up; export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; exec \"$@\"",
])
def test_half_a_sandbox_is_not_one(inner):
    argv = ["unshare", "--net", "--", "sh", "-c", inner, "x", sys.executable, "-c", REPORT]
    assert _run(argv)[1] is False


def test_this_test_runs_inside_a_sandbox():
    assert in_sandbox()
    require_sandbox()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


REEXEC_TESTS = """
import pytest
from syntrack.ros.sandbox import in_sandbox

def test_inside():
    assert in_sandbox()

def test_fails_inside():
    assert in_sandbox()
    raise AssertionError("boom-in-sandbox")

@pytest.mark.ros_host
def test_outside():
    assert not in_sandbox()
"""


@pytest.mark.ros_host
def test_the_folder_reexecutes_each_test_and_reports_its_outcome(pytester):
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makepyfile(test_reexec=REEXEC_TESTS)
    result = pytester.runpytest_subprocess("-q", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines(["*failed in the ROS sandbox*test_reexec.py::test_fails_inside*",
                                 "*boom-in-sandbox*"])
