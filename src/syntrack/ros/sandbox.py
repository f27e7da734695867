"""The network sandbox for every process that calls `rclpy.init` in tests, CI, benchmarks and
docs-check: a fresh network namespace with only loopback up, and ROS_AUTOMATIC_DISCOVERY_RANGE
set to LOCALHOST, so DDS discovery (multicast on every interface by default) sends nothing
beyond this machine.

Run a command in one with `scripts/ros_sandbox CMD...` (bash, for people and CI) or
`python -m syntrack.ros.sandbox CMD...`; from Python, `subprocess.run(sandboxed(argv))`.
Processes that talk to each other must start inside the same sandbox (children of one CMD): two
sandboxes cannot reach each other. Creating the namespaces needs root (CAP_SYS_ADMIN), which CI
has; `unshare` comes from util-linux and `ip` from iproute2.

The sandbox is `unshare --net --mount`: besides the network it gets a private /dev/shm (a fresh
tmpfs, mounted in its own mount namespace, so the host's /dev/shm is untouched). Fast DDS keeps
its shared-memory transport there: per participant `fastdds_<16 hex>` (about 540 kB) and its
`fastdds_<16 hex>_el` lock, per port `fastdds_port7000`, `fastdds_port7411` (52 kB each) with
their `_el` locks and `sem.fastdds_port*_mutex`, and the tracer's `lttng-ust-wait-*`. A run
killed with SIGKILL leaves every one of them behind, and on the host they would pile up; in the
sandbox they vanish with the tmpfs when its last process exits, killed or not, so there is
nothing to clean up.

in_sandbox() reads the interfaces of this process's own network namespace from the kernel
(socket.if_nameindex and the SIOCGIFFLAGS ioctl), not from /sys/class/net: after a bare
`unshare -n` that folder still lists the host's interfaces (sysfs shows the namespace of whoever
mounted it), so it cannot tell a sandbox from the host.
"""

from __future__ import annotations

import fcntl
import os
import socket
import struct
import sys

# The environment variable and value that keep ROS 2 discovery on this host.
DISCOVERY_RANGE_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DISCOVERY_RANGE = "LOCALHOST"
# What runs inside the new namespaces, with the command as "$@" (no quoting of it anywhere).
# scripts/ros_sandbox holds the same line (tests/needs_ros/test_sandbox.py checks it).
SANDBOX_SCRIPT = ('set -e; ip link set lo up; mount -t tmpfs -o mode=1777 tmpfs /dev/shm; '
                  f'export {DISCOVERY_RANGE_VAR}={DISCOVERY_RANGE}; exec "$@"')
_IFF_UP = 0x1
_SIOCGIFFLAGS = 0x8913


class NotSandboxedError(RuntimeError):
    """This process would run ROS 2 outside the network sandbox."""


def _interface_flags(name: str) -> int:
    """The kernel's flags (IFF_*) of the interface `name` in this process's network namespace."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        request = struct.pack("16sH14x", name.encode()[:15], 0)
        return struct.unpack("16sH14x", fcntl.ioctl(sock, _SIOCGIFFLAGS, request))[1]


def in_sandbox() -> bool:
    """True when this process's network namespace has exactly one interface, `lo`, and it is up
    (IFF_UP), and ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST; False otherwise."""
    if os.environ.get(DISCOVERY_RANGE_VAR) != DISCOVERY_RANGE:
        return False
    if [name for _, name in socket.if_nameindex()] != ["lo"]:
        return False
    return bool(_interface_flags("lo") & _IFF_UP)


def sandboxed(argv: list[str]) -> list[str]:
    """The argv that runs `argv` (a list of strings, not a shell line) in a fresh sandbox."""
    if not argv:
        raise ValueError("sandboxed() needs a command to run")
    return ["unshare", "--net", "--mount", "--", "sh", "-c", SANDBOX_SCRIPT, "ros_sandbox",
            *map(str, argv)]


def require_sandbox() -> None:
    """Raise NotSandboxedError (one line) unless in_sandbox(); call it before rclpy.init."""
    if not in_sandbox():
        raise NotSandboxedError(
            "refusing to start ROS 2 outside the network sandbox (loopback only, "
            f"{DISCOVERY_RANGE_VAR}={DISCOVERY_RANGE}): run it as `scripts/ros_sandbox CMD...`")


NETWORK_VAR = "SYNTRACK_ROS_NETWORK"
HOST_NETWORK = "host"  # NETWORK_VAR's value that lets a node run on the host's network


def require_network() -> None:
    """What a syntrack node calls before rclpy.init: require_sandbox(), unless the user says
    explicitly, with SYNTRACK_ROS_NETWORK=host, that it runs on a real robot's network
    (docs/ros2.md); tests, CI, benchmarks and the docs never set it."""
    if os.environ.get(NETWORK_VAR) != HOST_NETWORK:
        try:
            require_sandbox()
        except NotSandboxedError as exc:
            raise NotSandboxedError(f"{exc}; on a real robot's network set "
                                    f"{NETWORK_VAR}={HOST_NETWORK}") from None


def main(argv: list[str]) -> int:
    """`python -m syntrack.ros.sandbox CMD...`: replace this process with CMD in a sandbox."""
    if not argv:
        print("usage: python -m syntrack.ros.sandbox CMD [ARG...]", file=sys.stderr)
        return 2
    command = sandboxed(argv)
    os.execvp(command[0], command)
    return 127  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
