"""The smooth reference path on OpenStreetMap-like sparse points, a way joint and tight
corners, on networks built by netconvert (tests/sparse_roads.py)."""

import dataclasses
import math

import numpy as np
import pytest

from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.road.fidelity import corners, fit_circle_radius
from evaluator.road.reference_path import CORNER_TOLERANCE, POINT_TOLERANCE
from evaluator.scenario import load_scenario
from evaluator.scenario.check import check_scenario
from evaluator.vehicle.params import vehicle_preset

from sparse_roads import MOTORWAY, MOTORWAY_KINK, TRACK, TRACK_CORNERS, arc, write_road

SEDAN = vehicle_preset("rajamani_sedan")


@pytest.fixture(scope="module")
def motorway(tmp_path_factory):
    return load_scenario(write_road(tmp_path_factory.mktemp("motorway"), MOTORWAY, kink=MOTORWAY_KINK))


@pytest.fixture(scope="module")
def track(tmp_path_factory):
    return load_scenario(write_road(tmp_path_factory.mktemp("track"), TRACK))


def test_sparse_motorway_path_lies_on_the_arcs_not_on_their_chords(motorway):
    """Points 48-60 m apart on R 1000 m and R 700 m arcs: their chords bulge 0.29 m and
    0.54 m; the path lies within 1.5 cm of the true arcs, every lane point within
    POINT_TOLERANCE (5 cm) of the path, and its curvature has no spike at the joint (a 1.5
    degree kink)."""
    path = motorway.lane_path()
    points = np.array(motorway.route_geometry().points)
    (straight, first), (second, _) = MOTORWAY
    # The true arcs: the first from (400, 0) heading east, the second from the joint.
    centre_first = (straight[1], first[0])
    joint = np.array(arc(straight[1], 0.0, 0.0, first[0], first[1], first[2])[0][-1])
    heading = first[1] + MOTORWAY_KINK
    centre_second = joint + second[0] * np.array([math.sin(heading), -math.cos(heading)])
    length_first = first[0] * first[1]
    spacing = 60.0
    for start, length, centre, radius in ((straight[1], length_first, centre_first, first[0]),
                                          (straight[1] + length_first, second[0] * abs(second[1]), centre_second,
                                           second[0])):
        inside = (path.s > start + spacing) & (path.s < start + length - spacing)
        off = np.abs(np.hypot(path.x[inside] - centre[0], path.y[inside] - centre[1]) - radius)
        assert off.max() < 0.015, (radius, off.max())
        assert np.max(np.abs(np.abs(path.curvature[inside]) * radius - 1.0)) < 0.2
    assert max(abs(path.project(x, y, 0.0, s).lateral_error)
               for (x, y), s in zip(points, np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T)))))) \
        < POINT_TOLERANCE
    assert np.max(np.abs(path.curvature)) < 2.0 / second[0]


@pytest.mark.parametrize("controller", ["smc", "ii"])
def test_sparse_motorway_at_15_m_s_tracks_within_5_cm(motorway, controller):
    """Against the lane polyline the error was 0.24 m (ii) and 0.42 m (smc) here."""
    result = run_cosim(RunConfig(scenario=motorway, controller=controller, vehicle=SEDAN,
                                 controller_model=ControllerModel(SEDAN, 1.0), duration=45.0))
    assert result.status == "ok", result.message
    assert result.timeseries.lateral_error.abs().max() < 0.05
    assert result.timeseries.lane_departure.max() == 0.0


def test_tight_corners_keep_the_radius_of_circle_fits(track):
    """R 10 m (points 5 m apart) and R 25 m (8 m) corners between sparse, gently curved
    straights (40 m): the path's radius within 5 % of the true radius and never more than
    CORNER_TOLERANCE above a circle fitted to the lane points; a 40 m window flattens the
    tight corner and the check says so."""
    path = track.lane_path()
    points = np.array(track.route_geometry().points)
    found = [c for c in corners(path, points) if c.radius < 100.0]
    assert [round(c.fit_radius) for c in found] == list(TRACK_CORNERS)
    for corner, radius in zip(found, TRACK_CORNERS):
        assert corner.radius == pytest.approx(radius, rel=0.05)
        assert corner.radius <= (1.0 + CORNER_TOLERANCE) * corner.fit_radius
    wide = check_scenario(dataclasses.replace(track, curvature_window=40.0), compare_sources=False)
    tight = min(wide.corners, key=lambda c: c.radius)
    assert tight.radius > 1.05 * tight.fit_radius
    assert any(f.check == "corner radius" and "leave curvature_window out" in f.message for f in wide.findings)
    report = check_scenario(track, compare_sources=False)
    advised = dict(zip((round(c.fit_radius) for c in report.corners), (a for a, _ in report.corner_speeds)))
    assert advised[10] == pytest.approx(math.sqrt(4.0 * min(c.radius for c in report.corners)), rel=1e-9)


def test_circle_fit_is_exact_on_an_arc():
    points, _ = arc(0.0, 0.0, 0.3, 12.5, 1.0, 2.0)
    assert fit_circle_radius(np.array(points)) == pytest.approx(12.5, rel=1e-9)
    assert math.isinf(fit_circle_radius(np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)])))
