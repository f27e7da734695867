"""name_lists.parse_names: the comma-separated names of --controllers and --gains."""

from __future__ import annotations

import pytest

from syntrack.errors import UserError
from syntrack.name_lists import parse_names

KNOWN = ("k_x", "k_y", "T_v_s")


def _refusal(name: str) -> str | None:
    return None if name in KNOWN else f"is not known; the known are {', '.join(KNOWN)}"


def _parsed(text: str) -> list[str]:
    return parse_names(text, "--gains", "gains, e.g. k_x,k_y", "gain", _refusal)


def test_names_stripped_in_order_and_empty_entries_dropped():
    assert _parsed(" T_v_s, k_x,,k_y ,") == ["T_v_s", "k_x", "k_y"]


@pytest.mark.parametrize("text,message", [
    ("", "--gains: expected a comma-separated list of gains, e.g. k_x,k_y"),
    (" , ,", "--gains: expected a comma-separated list of gains, e.g. k_x,k_y"),
    ("k_x,k_z,k_w", "--gains: 'k_z' is not known; the known are k_x, k_y, T_v_s"),
    ("k_x,k_y,k_x", "--gains: a gain is listed twice"),
    ("k_x,k_x,k_z", "--gains: 'k_z' is not known; the known are k_x, k_y, T_v_s"),  # unknown first
])
def test_refused_in_one_line_naming_the_option(text, message):
    with pytest.raises(UserError) as refused:
        _parsed(text)
    assert str(refused.value) == message


def test_controllers_and_gains_messages():
    from syntrack import compare
    from syntrack.controllers import registry
    from syntrack.tuning.space import parse_gain_names

    with pytest.raises(UserError, match=r"^--controllers: a controller is listed twice$"):
        compare.parse_controllers("cascade-pi, cascade-pi")
    with pytest.raises(UserError, match=r"^--controllers: expected a comma-separated list of "
                       r"controller kinds$"):
        compare.parse_controllers(",")
    kind = registry.get("cascade-synergetic")
    with pytest.raises(UserError) as refused:
        parse_gain_names("k_x,k_xx", kind)
    assert str(refused.value) == ("--gains: 'k_xx' is not a gain of cascade-synergetic (did you "
                                  "mean 'k_x'?); its gains are k_x, k_y, k_theta, T_v_s, "
                                  "T_omega_s")
    assert parse_gain_names(None, kind) == ["k_x", "k_y", "k_theta", "T_v_s", "T_omega_s"]
