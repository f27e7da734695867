"""Where a syntrack ROS 2 node may talk: in the network sandbox (sandbox.require_sandbox, the
default, for tests, CI, benchmarks and docs), or on the host's network for a real robot, when
the user says so explicitly with SYNTRACK_ROS_NETWORK=host (docs/ros2.md)."""

from __future__ import annotations

import os

from syntrack.ros.sandbox import NotSandboxedError, require_sandbox

NETWORK_VAR = "SYNTRACK_ROS_NETWORK"
HOST_NETWORK = "host"  # the value that lets a node run outside the sandbox


def require_network() -> None:
    """Before rclpy.init: require_sandbox() unless NETWORK_VAR is HOST_NETWORK."""
    if os.environ.get(NETWORK_VAR) != HOST_NETWORK:
        try:
            require_sandbox()
        except NotSandboxedError as exc:
            raise NotSandboxedError(f"{exc}; on a real robot's network set "
                                    f"{NETWORK_VAR}={HOST_NETWORK}") from None
