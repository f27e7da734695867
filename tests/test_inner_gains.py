"""The packed inner gains, named once (registry.InnerGains): each kind's pack() puts each gain
in the slot of its name, the packed row is the one the layout defines (computed here the way
each pack() computed it by position before the names), and the C configuration's names come
from the same declaration."""

from __future__ import annotations

import numpy as np
import pytest

from syntrack.controllers import registry
from syntrack.controllers.baselines import BANDWIDTH_RAD_S
from syntrack.controllers.layout import (
    C_DERIVATIVE,
    C_G0,
    C_K_THETA,
    C_K_X,
    C_K_Y,
    C_MODEL,
    C_SHAPE,
    DERIVATIVES,
    N_CTRL_PARAMS,
    N_INNER_GAINS,
)
from syntrack.controllers.registry import InnerGains, PackedOptions
from syntrack.controllers.shaping import Shaping
from syntrack.deploy import config
from syntrack.errors import UserError
from syntrack.robot import RobotParams

KINDS = registry.kinds()
IDS = [k.name for k in KINDS]


def _pi(c):
    m, bw = c.model, c.bandwidth_rad_s
    kp_v = m.wheel_radius_m * m.linear_inertia_kg * bw
    kp_omega = m.wheel_radius_m / m.half_track_m * m.angular_inertia_kgm2 * bw
    ki = bw * c.integral_ratio
    return [("kp_v", kp_v), ("kp_omega", kp_omega), ("ki_v", kp_v * ki),
            ("ki_omega", kp_omega * ki), ("feedforward", float(c.feedforward))]


def _integral(c):
    return [("T_v_s", c.T_v_s), ("T_omega_s", c.T_omega_s),
            ("lambda_v_rad_s", c.integral_ratio / c.T_v_s),
            ("lambda_omega_rad_s", c.integral_ratio / c.T_omega_s)]


# each kind's inner gains as (slot, value) in packing order, from the controller's fields: the
# tuples each pack() passed by position before the slots had names (the C library's order)
SLOTS = {
    "kinematic": lambda c: [],
    "cascade-synergetic": lambda c: [("T_v_s", c.T_v_s), ("T_omega_s", c.T_omega_s)],
    "cascade-synergetic-fd": lambda c: [("T_v_s", c.T_v_s), ("T_omega_s", c.T_omega_s)],
    "cascade-pi": _pi,
    "cascade-computed-torque": lambda c: [("K_v_rad_s", c.K_v_rad_s),
                                          ("K_omega_rad_s", c.K_omega_rad_s)],
    "cascade-smc": lambda c: [(n, getattr(c, n)) for n in (
        "lambda_rad_s", "eta_v_m_s2", "eta_omega_rad_s2", "boundary_v_m_s",
        "boundary_omega_rad_s")],
    "cascade-synergetic-integral": lambda c: _integral(c) + [("anti_windup",
                                                              float(c.anti_windup))],
    "cascade-synergetic-bounded": lambda c: _integral(c) + [
        ("options", float(c.anti_windup) + 2.0 * (c.attractor == "rational"))],
    "cascade-nmpc": lambda c: [(n, float(getattr(c, n))) for n in (  # read in Python only
        "horizon_s", "nodes", "hold_periods", "heading_weight_m2", "torque_weight_m2_per_Nm2")],
}


def _settings(kind) -> list[dict]:
    """Defaults, every gain off its default with another model, and the other settings."""
    gains = {g.name: g.default * (1.1 + 0.013 * i) if not g.rule.integer else g.default + 1
             for i, g in enumerate(kind.gains)}
    if kind.produces_torque:
        gains["model"] = RobotParams(max_wheel_torque_Nm=12.5, wheel_radius_m=0.04)
    out = [{}, gains]
    options = set(kind.options)
    if "feedforward" in options:
        out.append({**gains, "feedforward": False})
    if "derivative" in options:
        out.append({**gains, "derivative": "finite-difference"})
    if "anti_windup" in options:
        out.append({**gains, "anti_windup": False})
    if "attractor" in options:
        out += [{"attractor": "rational"}, {"anti_windup": False, "attractor": "rational"}]
    if not kind.fixed:
        out.append({"shaping": Shaping(enabled=True, max_speed_m_s=1.5)})
    return out


def _expected_row(kind, ctrl) -> np.ndarray:
    """The packed row the layout (layout.py) defines, built here value by value."""
    p = np.zeros(N_CTRL_PARAMS)
    p[C_K_X], p[C_K_Y], p[C_K_THETA] = ctrl.k_x, ctrl.k_y, ctrl.k_theta
    for j, (_, value) in enumerate(SLOTS[kind.name](ctrl)):
        p[C_G0 + j] = value
    p[C_DERIVATIVE] = DERIVATIVES[getattr(ctrl, "derivative", "analytic")]
    if kind.produces_torque:
        p[C_MODEL:C_SHAPE] = ctrl.model.pack()
    p[C_SHAPE:] = ctrl.shaping.pack()
    return p


def test_every_kind_has_its_expected_slots():
    assert {k.name for k in KINDS} == set(SLOTS)


@pytest.mark.parametrize("kind", KINDS, ids=IDS)
def test_pack_places_each_gain_in_the_slot_of_its_name(kind):
    for values in _settings(kind):
        ctrl = kind.build(**values)
        row = ctrl.pack()
        expected = SLOTS[kind.name](ctrl)
        assert kind.inner_gains.slots == tuple(name for name, _ in expected)
        for name, value in expected:
            assert row[kind.inner_gains.column(name)] == value, (name, values)
        assert row.shape == (N_CTRL_PARAMS,) and row.dtype == np.float64
        assert row.tobytes() == _expected_row(kind, ctrl).tobytes(), values


def test_the_defaults_are_the_papers_and_the_tuning_rules():
    """A few packed numbers written out: the paper's T = 0.1 s and the baselines' bandwidth."""
    synergetic = registry.get("cascade-synergetic").build().pack()
    assert list(synergetic[C_K_X:C_G0 + 2]) == [2.8, 0.1, 0.1, 0.1, 0.1]
    smc = registry.get("cascade-smc").build().pack()
    assert list(smc[C_G0:C_DERIVATIVE]) == [BANDWIDTH_RAD_S, 0.16, 5.4, 0.02, 0.5]
    bounded = registry.get("cascade-synergetic-bounded").build(attractor="rational").pack()
    assert list(bounded[C_G0:C_DERIVATIVE]) == [0.1, 0.1, 20.0, 20.0, 3.0]


@pytest.mark.parametrize("kind", KINDS, ids=IDS)
def test_the_c_configuration_names_the_declared_slots(kind):
    gains = kind.inner_gains
    if not kind.in_c_library:  # cascade-nmpc, stepped from Python: refused, one line
        assert kind.code not in config.c_ports() and not kind.in_fast_loop
        with pytest.raises(UserError, match="has no C implementation"):
            config.config_fields(kind.build(), 0.005, 10.0)
        return
    assert kind.code in config.c_ports()  # every other built-in kind has a C port
    assert config.kind_names()[kind.code] == gains.c_kind
    assert config.inner_gains()[kind.code] == gains.c_members
    ctrl = kind.build(**_settings(kind)[1])
    fields = config.config_fields(ctrl, 0.005, 10.0)
    row = ctrl.pack()
    plain = [n for n in gains.slots if gains.options is None or n != gains.options.slot]
    for name in plain:
        assert fields[f"{gains.c_struct}.{name}"] == row[gains.column(name)]
    inner = {k for k in fields if "." in k and not k.startswith(("model.", "shaping."))}
    packed = gains.options.members if gains.options is not None else ()
    assert inner == {f"{gains.c_struct}.{n}" for n in (*plain, *packed)}


def test_the_c_configuration_tables_are_in_code_order():
    names = config.kind_names()
    assert list(names) == sorted(names)
    assert list(config.inner_gains()) == list(names)
    assert len(set(names.values())) == len(names)
    assert {"pi.feedforward", "synergetic_integral.anti_windup",
            "synergetic_integral.attractor"} <= config.integer_fields()


@pytest.mark.parametrize("anti_windup", [True, False])
@pytest.mark.parametrize("attractor", ["tanh", "rational"])
def test_the_bounded_options_slot_unpacks_into_two_c_members(anti_windup, attractor):
    ctrl = registry.get("cascade-synergetic-bounded").build(anti_windup=anti_windup,
                                                            attractor=attractor)
    fields = config.config_fields(ctrl, 0.005, 10.0)
    assert fields["synergetic_integral.anti_windup"] == float(anti_windup)
    assert fields["synergetic_integral.attractor"] == float(attractor == "rational")
    assert "synergetic_integral.options" not in fields


@pytest.mark.parametrize("bad, message", [
    (dict(slots=("a", "a")), "distinct"),
    (dict(slots=tuple("abcdef")), f"at most {N_INNER_GAINS}"),
    (dict(slots=("a",), integers=("b",)), "integers"),
    (dict(slots=("o", "a"), options=PackedOptions("o", ("x", "y"), lambda v: (v, v))),
     "must be the last slot"),
    (dict(slots=("a", "o"), integers=("o",),
          options=PackedOptions("o", ("x", "y"), lambda v: (v, v))), "not an integer one"),
    (dict(slots=("a",), c_kind="SYN_KIND_A"), "c_struct"),
    (dict(slots=("a",), c_struct="a"), "c_struct"),
    (dict(slots=(), c_kind="SYN_KIND_A", c_struct="a"), "c_struct"),
])
def test_inner_gains_refuses_an_inconsistent_declaration(bad, message):
    with pytest.raises(ValueError, match=message):
        InnerGains(**bad)


def test_column_and_place_go_by_name():
    gains = InnerGains(("a", "b", "c"))
    assert [gains.column(n) for n in "cab"] == [C_G0 + 2, C_G0, C_G0 + 1]
    assert gains.place({"c": 3, "a": 1, "b": 2}) == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match="not one of the slots"):
        gains.column("d")
    with pytest.raises(ValueError, match=r"missing \['b'\], not slots \['d'\]"):
        gains.place({"a": 1, "c": 3, "d": 4})
    assert gains.c_members == () and gains.c_integers == ()  # no C port
