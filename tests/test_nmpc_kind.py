"""cascade-nmpc's declaration, which needs no CasADi: the registry says it is stepped from
Python (not in the fast loop, not in the C library), the route table never gives it to the
compiled loop, and a kind stepped from Python cannot claim a C port."""

from dataclasses import dataclass

import numpy as np
import pytest

from syntrack import batch_routes, compare
from syntrack.controllers import registry
from syntrack.controllers.cascade import TorqueController
from syntrack.controllers.nmpc_kind import CTRL_CASCADE_NMPC
from syntrack.models import DynamicPlant
from syntrack.robot import RobotParams


def test_the_registry_says_it_is_neither_in_the_fast_loop_nor_in_the_c_library():
    kind = registry.get("cascade-nmpc")
    assert not kind.in_fast_loop and not kind.in_c_library and kind.produces_torque
    assert registry.stepped_from_python(CTRL_CASCADE_NMPC)
    assert not any(registry.stepped_from_python(k.code) for k in registry.kinds()
                   if k.name != "cascade-nmpc")
    assert all(k.in_fast_loop for k in registry.kinds() if k.name != "cascade-nmpc")
    assert "cascade-nmpc" not in compare.CONTROLLERS  # asked for by name, never by default
    assert [g.name for g in kind.gains][3:5] == ["horizon_s", "nodes"]
    assert isinstance(kind.gains[4].default, int)


@pytest.mark.parametrize("impl", ["numba", "c-double"])
def test_the_route_table_sends_it_to_the_python_controller(impl):
    ctrl = registry.get("cascade-nmpc").build(model=RobotParams(max_wheel_torque_Nm=10.0))
    facts = batch_routes.BatchFacts(impl, False, "auto", DynamicPlant().kind, ctrl.kind, "rk4",
                                    ctrl.pack()[None, :], np.zeros(1, bool), np.zeros(1, bool))
    assert batch_routes.route_of(facts).name == "python-controller"
    plain = registry.get("cascade-synergetic").build()
    facts = facts._replace(ctrl_kind=plain.kind, cp=plain.pack()[None, :])
    assert batch_routes.route_of(facts).name != "python-controller"


@dataclass(frozen=True, kw_only=True)
class _SteppedWithCPort(TorqueController):
    kind = 96
    inner_gains = registry.InnerGains((), c_kind="SYN_KIND_SYNERGETIC")


def test_a_kind_stepped_from_python_cannot_claim_a_c_port():
    with pytest.raises(ValueError, match="no C port"):
        registry.register(registry.ControllerKind("stepped-c", 96, _SteppedWithCPort, "x",
                                                  python_period="a.b:c"))
    assert "stepped-c" not in registry.names()
