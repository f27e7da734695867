"""A path received by the ROS controller node, without ROS (ros/path_follow.py and
ControlLaw.follow): where it starts against the robot's position, its time 0 at the step it
starts, at rest after its end, and the one-line refusals."""

import math
from pathlib import Path

import numpy as np
import pytest

from syntrack.closed_loop import controlled
from syntrack.controllers.layout import N_CTRL_STATE
from syntrack.errors import UserError
from syntrack.ros.control_law import ControlLaw
from syntrack.ros.path_follow import PathFollowing, received_reference
from syntrack.scenario import Setup, load
from syntrack.trajectories import FigureEight

EXAMPLE = str(Path(__file__).resolve().parents[1] / "examples" / "path-square.toml")
POINTS = [(0.0, 10.0), (2.0, 10.0), (4.0, 11.0)]


@pytest.fixture(scope="module")
def setup():
    return Setup.of(*load(EXAMPLE))


def test_the_start_moves_onto_the_robot_or_gets_it_prepended(setup):
    template = setup.reference  # corner_tolerance_m = 0.1
    near = received_reference(template, POINTS, (0.05, 10.0), 1.0)
    assert near.waypoints_m == ((0.05, 10.0), *POINTS[1:]) and not near.loop
    farther = received_reference(template, POINTS, (0.0, 9.5), 1.0)
    assert farther.waypoints_m == ((0.0, 9.5), *POINTS)
    as_given = received_reference(template, POINTS, None, 1.0)
    assert as_given.waypoints_m == tuple(POINTS)
    assert (near.corners, near.max_speed_m_s) == (template.corners, template.max_speed_m_s)


@pytest.mark.parametrize(("points", "robot", "match"), [
    (POINTS, (0.0, 5.0), "starts 5 m from the robot, more than path_max_start_gap_m = 1 m"),
    ([(0.0, 10.0), (3.0, 10.0), (3.0, 10.0)], (0.0, 10.0), "are the same point"),
    ([], (0.0, 10.0), "no poses"),
    ([(0.0, 10.0)], (0.0, 10.0), "at least 2 distinct waypoints"),
])
def test_a_path_that_cannot_be_planned_is_one_line(setup, points, robot, match):
    with pytest.raises(UserError, match=match) as error:
        received_reference(setup.reference, points, robot, 1.0)
    assert "\n" not in str(error.value)


def test_a_scenario_whose_reference_is_not_a_path_refuses_paths():
    with pytest.raises(UserError, match="not \"path\""):
        received_reference(FigureEight(), POINTS, None, 1.0)


def test_the_law_follows_the_path_from_the_step_it_starts(setup):
    law = ControlLaw(setup)
    path = PathFollowing.of(received_reference(setup.reference, POINTS, (0.0, 10.0), 1.0),
                            law.dt_s)
    n = len(path.rows)
    assert n * law.dt_s >= path.duration_s
    law.follow(path)
    assert law.step_of(0.0) == 0  # not started: any step from 0
    seen = (0.0, 10.0, -math.pi / 4, 0.0, 0.0)
    cs = np.zeros(N_CTRL_STATE)
    for k in (7, 8, 7 + n + 50):  # starts at 7; rests at its last row after its end
        ok, command = law.step(k, seen)
        row = min(k - 7, n - 1)
        assert ok and law.reference_pose(k) == tuple(path.rows[row, :3])
        _, want = controlled(law.kind, law.cp, cs, law.dt_s, path.rows, row, seen)
        assert tuple(command) == tuple(want)
    assert law.step_of(6 * law.dt_s) is None and law.step_of(1e4) == round(1e4 / law.dt_s)
    law.unfollow()
    assert law.step_of(1e4) is None  # the scenario's reference ends at duration_s
