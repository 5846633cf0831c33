"""Lane departure from the plant's pose and the route's lane borders."""

import math

import numpy as np
import pytest

from evaluator.road.lane_departure import LaneDeparture, body_lateral_extent, departs
from evaluator.scenario import load_scenario
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")


def test_body_extent_of_a_rectangle_at_zero_and_right_angles():
    # Aligned: the half width either side. Turned 90 deg left: the front is on the left.
    assert body_lateral_extent(0.2, 0.0, 4.8, 1.8, 3.5) == pytest.approx((0.2 - 0.9, 0.2 + 0.9))
    assert body_lateral_extent(0.0, math.pi / 2, 4.8, 1.8, 3.5) == pytest.approx((-1.3, 3.5))
    assert body_lateral_extent(0.0, -math.pi / 2, 4.8, 1.8, 3.5) == pytest.approx((-3.5, 1.3))
    # 0.1 rad: corners at a sin + b cos, a in {3.5, -1.3}, b = +-0.9 (closed form).
    low, high = body_lateral_extent(0.0, 0.1, 4.8, 1.8, 3.5)
    assert low == pytest.approx(-1.3 * math.sin(0.1) - 0.9 * math.cos(0.1))
    assert high == pytest.approx(3.5 * math.sin(0.1) + 0.9 * math.cos(0.1))


@pytest.mark.parametrize("low, high, expected", [
    (-0.9, 0.9, False), (0.9, 2.7, True), (1.8, 3.6, False), (-1.8, 0.0, True), (4.4, 5.3, True)])
def test_departure_means_no_lane_holds_the_body(low, high, expected):
    assert departs(low, high, (-1.75, 1.75, 5.25)) is expected


def poses(path, offset, step=1.0):
    """Poses ``offset`` [m] left of ``path`` every ``step`` [m], aligned with it, up to its very end."""
    s = np.concatenate((np.arange(0.0, path.length, step), [path.length - 0.01]))
    return [(path.pose_at(v, offset), v) for v in s]


def test_paper_circuit_within_5_cm_of_the_centre_never_departs_up_to_the_route_end():
    """SUMO's own mapping put the ego on the first lane at the end of the circuit and set
    the flag there; the lanes of the route do not."""
    scenario = load_scenario("paper_circuit")
    flag = LaneDeparture(scenario.route_geometry(), scenario.lane_path(), SEDAN)
    path = scenario.lane_path()
    for offset in (-0.05, 0.05):
        assert not any(flag(x, y, heading, s) for (x, y, heading), s in poses(path, offset))
    # 3.5 m lane, 1.8 m body: the body crosses the border beyond 0.85 m.
    assert all(flag(x, y, heading, s) for (x, y, heading), s in poses(path, 0.86, step=50.0))
    assert not any(flag(x, y, heading, s) for (x, y, heading), s in poses(path, 0.84, step=50.0))


def test_double_lane_change_departs_only_while_straddling_the_lane_border():
    scenario = load_scenario("double_lane_change")
    lanes = scenario.lane_path()
    flag = LaneDeparture(scenario.route_geometry(), lanes, SEDAN)
    for offset, expected in ((0.0, False), (1.75, True), (3.5, False), (5.0, True)):
        x, y, heading = lanes.pose_at(200.0, offset)
        assert flag(x, y, heading, 200.0) is expected, offset
