"""The controller node's ROS parameters: its own (topic names, wheel order, watchdog, idle
timeout, a received path's largest start gap) and, one to one, the scenario's keys.

Every parameter the node is given (`--ros-args -p NAME:=VALUE` or `--params-file FILE`) that is
not one of NODE_PARAMETERS (nor one ROS declares itself, ROS_OWN) is a scenario key, dotted as
`--set` takes it (`controller.k_x`, `controller.kind`, `dt_s`): it is applied to the scenario
after the command line's --set, through the very path --set takes (scenario.apply_overrides,
then scenario.validate), so a wrong name or type is the scenario's own one-line UserError.

Nothing here imports rclpy: the values come in as plain Python values (bool, int, float, str or
a list of them), as rclpy.Parameter.value gives them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import tomli_w

from syntrack.errors import UserError
from syntrack.ros import interface

# the node's own parameters and their defaults (a parameter's type is its default's)
NODE_PARAMETERS = {
    "topics.odom": interface.ODOM,
    "topics.effort": interface.EFFORT,
    "topics.cmd_vel": interface.CMD_VEL,
    "topics.control": interface.CONTROL,
    "topics.reference": interface.REFERENCE,
    "topics.path": interface.PATH,
    "wheel_order": list(interface.WHEEL_ORDER),
    # odometry older than this many control periods, by the node's clock -> zero effort
    "watchdog_periods": 3,
    # no odometry received for this long on the wall (steady) clock -> zero effort; 0: off
    "watchdog_wall_s": 1.0,
    # the stamp of the reference's t = 0: "stamp_zero" (a simulator's clock, which starts at 0)
    # or "first_odometry" (a real robot's clock: the first odometry's stamp, and again after
    # time jumps back)
    "reference_origin": "stamp_zero",
    # exit 0 when neither odometry nor the clock moved for this long (wall clock); 0: never
    "idle_timeout_s": 0.0,
    # a received path that starts farther than this from the robot is ignored [m]
    "path_max_start_gap_m": 1.0,
}
# parameters every rclpy node declares itself
ROS_OWN = ("use_sim_time", "start_type_description_service")
WHEELS = ("left", "right")
ORIGINS = ("stamp_zero", "first_odometry")
TYPE_NAMES = {int: "an integer", float: "a number", str: "a string", list: "a list of strings"}


@dataclass(frozen=True)
class NodeSettings:
    """The node's own parameters, checked: topic names, wheel order (a permutation of WHEELS,
    the effort array's order), the watchdog's limits and the idle timeout."""

    odom_topic: str
    effort_topic: str
    cmd_vel_topic: str
    control_topic: str
    reference_topic: str
    path_topic: str
    wheel_order: tuple[str, ...]
    reference_origin: str
    watchdog_periods: int
    watchdog_wall_s: float
    idle_timeout_s: float
    path_max_start_gap_m: float


def toml_value(name: str, value) -> str:
    """A ROS parameter's value as the TOML text of `--set NAME=TEXT`."""
    if isinstance(value, (list, tuple)):
        value = list(value)
    try:
        return tomli_w.dumps({"v": value})[4:].strip()
    except TypeError:
        raise UserError(f"parameter {name}: {value!r} is not a scenario value") from None


def split(values: dict) -> tuple[dict, list[str]]:
    """(the node's own parameters, with defaults filled in; the scenario's as --set
    assignments, sorted by name) from every parameter given, name -> value."""
    own = dict(NODE_PARAMETERS)
    assignments = []
    for name, value in sorted(values.items()):
        if name in ROS_OWN:
            continue
        if name in NODE_PARAMETERS:
            own[name] = value
        else:
            assignments.append(f"{name}={toml_value(name, value)}")
    return own, assignments


def _typed(name: str, value, kind: type):
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind is list and isinstance(value, tuple):
        value = list(value)
    wrong = not isinstance(value, kind) or (kind is int and isinstance(value, bool))
    if kind is list and not wrong:
        wrong = not all(isinstance(item, str) for item in value)
    if wrong:
        raise UserError(f"parameter {name}: expected {TYPE_NAMES[kind]}, got {value!r}")
    return value


def settings_of(own: dict) -> NodeSettings:
    """The NodeSettings of the node's own parameters (split's first value); a wrong type or
    value is a one-line UserError naming the parameter."""
    v = {name: _typed(name, own[name], type(default))
         for name, default in NODE_PARAMETERS.items()}
    for name in NODE_PARAMETERS:
        if name.startswith("topics.") and not v[name]:
            raise UserError(f"parameter {name}: a topic name cannot be empty")
    order = tuple(v["wheel_order"])
    if sorted(order) != sorted(WHEELS):
        raise UserError(f"parameter wheel_order: {list(order)!r} is not an order of "
                        f"{list(WHEELS)!r}")
    if v["reference_origin"] not in ORIGINS:
        raise UserError(f"parameter reference_origin: {v['reference_origin']!r} is not one of "
                        f"{', '.join(ORIGINS)}")
    if v["watchdog_periods"] < 1:
        raise UserError(f"parameter watchdog_periods: expected an integer >= 1, got "
                        f"{v['watchdog_periods']}")
    for name in ("watchdog_wall_s", "idle_timeout_s"):
        if not (math.isfinite(v[name]) and v[name] >= 0.0):
            raise UserError(f"parameter {name}: expected a number >= 0 (0: off), got {v[name]}")
    gap = v["path_max_start_gap_m"]
    if not (math.isfinite(gap) and gap > 0.0):
        raise UserError(f"parameter path_max_start_gap_m: expected a number > 0, got {gap}")
    return NodeSettings(v["topics.odom"], v["topics.effort"], v["topics.cmd_vel"],
                        v["topics.control"], v["topics.reference"], v["topics.path"], order,
                        v["reference_origin"],
                        v["watchdog_periods"], v["watchdog_wall_s"], v["idle_timeout_s"], gap)
