"""The polyline reference path: curvature against arcs of known radius, projection, offsets."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from evaluator.errors import ConfigError
from evaluator.road.path import wrap_angle
from evaluator.road.reference_path import ANCHOR_WINDOW_FACTORS, LateralOffset, PolylinePath
from evaluator.road.sumo_route import read_network
from evaluator.scenario.build import run_netconvert
from evaluator.scenario.scenario import Sources

LANE_WIDTH = 3.5
R_LEFT, R_RIGHT = 80.0, 60.0
STRAIGHT = 100.0


def arc_points(x, y, heading, radius, angle, spacing=1.0):
    """Points every ~spacing [m] on an arc turning by ``angle`` (left positive) from (x, y)."""
    side = math.copysign(1.0, angle)
    cx, cy = x - side * radius * math.sin(heading), y + side * radius * math.cos(heading)
    n = math.ceil(abs(angle) * radius / spacing)
    out = []
    for i in range(1, n + 1):
        h = heading + angle * i / n
        out.append((cx + side * radius * math.sin(h), cy - side * radius * math.cos(h)))
    return out, heading + angle, (cx, cy)


def two_arc_points():
    """Straight 100 m east, left arc R 80 m (90 deg), straight 100 m, right arc R 60 m (90 deg),
    straight 100 m: the edge line, with the arcs' centres."""
    points = [(0.0, 0.0), (STRAIGHT, 0.0)]
    arc, heading, centre_left = arc_points(STRAIGHT, 0.0, 0.0, R_LEFT, math.pi / 2)
    points += arc
    x, y = points[-1]
    points.append((x, y + STRAIGHT))
    arc, heading, centre_right = arc_points(x, y + STRAIGHT, heading, R_RIGHT, -math.pi / 2)
    points += arc
    x, y = points[-1]
    points.append((x + STRAIGHT, y))
    return points, centre_left, centre_right


@pytest.fixture(scope="module")
def arc_net(tmp_path_factory):
    """A two-lane edge along :func:`two_arc_points`, built by netconvert from plain XML."""
    folder = tmp_path_factory.mktemp("arcs")
    points, centre_left, centre_right = two_arc_points()
    shape = " ".join(f"{x:.6f},{y:.6f}" for x, y in points)
    (folder / "arcs.nod.xml").write_text(
        f'<nodes><node id="A" x="0" y="0"/><node id="B" x="{points[-1][0]:.6f}" y="{points[-1][1]:.6f}"/></nodes>\n')
    (folder / "arcs.edg.xml").write_text(
        f'<edges><edge id="E" from="A" to="B" numLanes="2" width="{LANE_WIDTH}" speed="20" shape="{shape}"/></edges>\n')
    sources = Sources(kind="plain", files=(("nodes", folder / "arcs.nod.xml"), ("edges", folder / "arcs.edg.xml")))
    net_file = run_netconvert(sources, folder, folder / "arcs.net.xml", "arc test")
    return read_network(net_file), centre_left, centre_right


def transition_width(s, kappa, at, level):
    """Distance [m] between 10 % and 90 % of a curvature step of height ``level`` at ``at``."""
    near = (s > at - 15.0) & (s < at + 15.0)
    fraction = np.abs(kappa[near] / level)
    ss = s[near]
    rising = fraction[0] < 0.5
    inside = fraction > 0.9 if rising else fraction < 0.1
    outside = fraction > 0.1 if rising else fraction < 0.9
    return ss[np.argmax(inside)] - ss[np.argmax(outside)]


@pytest.mark.parametrize("lane", [0, 1])
def test_curvature_of_the_driven_lane_is_within_2_percent_inside_arcs_and_steps_blur_6_m(arc_net, lane):
    net, centre_left, centre_right = arc_net
    shape = net.getLane(f"E_{lane}").getShape()
    # spreadType right: lane i's centre lies (n - i - 0.5) widths right of the edge line, i.e.
    # outside the left arc and inside the right arc.
    offset = (2 - lane - 0.5) * LANE_WIDTH
    radius_left, radius_right = R_LEFT + offset, R_RIGHT - offset
    on_left = [p for p in shape if p[1] > 1.0 and p[0] > STRAIGHT + 1.0 and p[1] < R_LEFT - 1.0]
    assert np.allclose([math.dist(p, centre_left) for p in on_left], radius_left, atol=0.01)

    path = PolylinePath.from_points(shape)
    s, kappa = path.s, path.curvature
    assert path.curvature_window == 10.0
    length_left, length_right = radius_left * math.pi / 2, radius_right * math.pi / 2
    start_left = STRAIGHT
    start_right = STRAIGHT + length_left + STRAIGHT
    margin = path.curvature_window / 2
    inside_left = (s > start_left + margin) & (s < start_left + length_left - margin)
    inside_right = (s > start_right + margin) & (s < start_right + length_right - margin)
    assert np.max(np.abs(kappa[inside_left] * radius_left - 1.0)) < 0.02
    assert np.max(np.abs(-kappa[inside_right] * radius_right - 1.0)) < 0.02
    for at, level in ((start_left, 1 / radius_left), (start_left + length_left, 1 / radius_left),
                      (start_right, -1 / radius_right), (start_right + length_right, -1 / radius_right)):
        assert transition_width(s, kappa, at, level) <= 6.5
    # The window plus the spread of a vertex's turn over its neighbouring points, and the reach
    # of the re-anchoring offset (half its window, up to 3 curvature windows): the
    # heading interpolated between chord midpoints turns early at a straight-to-arc vertex and
    # puts the integrated curve the chord sag L^2 / 8R (1.6 mm here) off the lane points; the
    # offset that takes it back bends the path there by about 3e-5 1/m (0.3 % of 1/R).
    reach = max(margin + 1.0, 0.5 * max(ANCHOR_WINDOW_FACTORS) * path.curvature_window)
    straight = (s < start_left - reach) | ((s > start_left + length_left + reach) & (s < start_right - reach))
    assert np.max(np.abs(kappa[straight])) < 1e-6
    # Positions as smooth as the curvature: inside the arcs the path lies on the lane's arc,
    # not on its chords (a polyline path, as before, is off the arc by the bulge of its 1 m
    # chords, 1 / 8R): within half the bulge, and a quarter beyond the re-anchoring's reach.
    for start, length, centre, radius in ((start_left, length_left, centre_left, radius_left),
                                          (start_right, length_right, centre_right, radius_right)):
        for edge, tolerance in ((margin, 0.5 / (8 * radius)), (reach, 0.25 / (8 * radius))):
            inside = (s > start + edge) & (s < start + length - edge)
            assert np.max(np.abs(np.hypot(path.x[inside] - centre[0], path.y[inside] - centre[1]) - radius)) < tolerance
    assert path.curvature_noise < 1e-5
    assert path.length == pytest.approx(3 * STRAIGHT + length_left + length_right, abs=0.05)


def test_sparse_points_widen_the_window_and_keep_the_curvature_and_the_arc():
    """An OpenStreetMap-like arc with a point every 10 m: window 30 m, curvature within 3 %
    inside the arc, and the path on the arc itself, not on its chords (whose bulge is 12.5 cm)."""
    arc, _, centre = arc_points(100.0, 0.0, 0.0, 100.0, math.pi / 2, spacing=10.0)
    points = [(0.0, 0.0), (100.0, 0.0)] + arc + [(arc[-1][0], arc[-1][1] + 100.0)]
    path = PolylinePath.from_points(points)
    assert path.curvature_window == pytest.approx(3 * 2 * 100.0 * math.sin(math.pi / 2 / 16 / 2), abs=0.2)
    inside = (path.s > 100.0 + path.curvature_window) & (path.s < 100.0 + 50 * math.pi - path.curvature_window)
    assert np.max(np.abs(path.curvature[inside] * 100.0 - 1.0)) < 0.03
    assert np.max(np.abs(np.hypot(path.x[inside] - centre[0], path.y[inside] - centre[1]) - 100.0)) < 0.01


def test_noise_estimate_matches_the_curvature_scatter_caused_by_point_scatter():
    rng = np.random.default_rng(7)
    arc, _, _ = arc_points(0.0, 0.0, 0.0, 200.0, math.pi / 2, spacing=1.0)
    truth = PolylinePath.from_points([(0.0, 0.0)] + arc)
    noisy_points = np.array([(0.0, 0.0)] + arc) + rng.normal(0.0, 0.005, (len(arc) + 1, 2))
    noisy = PolylinePath.from_points(noisy_points)
    inside = (truth.s > 20.0) & (truth.s < truth.length - 20.0)
    actual = np.sqrt(np.mean((noisy.curvature[inside] - truth.curvature[inside]) ** 2))
    assert 0.5 * actual < noisy.curvature_noise < 2.0 * actual
    assert truth.curvature_noise < 0.02 * actual


def test_curvature_rate_is_the_derivative_of_curvature():
    arc, _, _ = arc_points(50.0, 0.0, 0.0, 50.0, math.pi, spacing=1.0)
    path = PolylinePath.from_points([(0.0, 0.0)] + arc)
    assert np.allclose(path.curvature_rate, np.gradient(path.curvature, path.spacing))
    assert path.curvature_rate.max() == pytest.approx(0.02 / 6.5, rel=0.5)


def figure_eight(radius=40.0, spacing=1.0):
    """Two circles touching at the origin, driven as an eight: the path crosses itself."""
    n = math.ceil(2 * math.pi * radius / spacing)
    t = np.linspace(0.0, 2 * math.pi, n + 1)
    left = np.column_stack((radius * np.sin(t), radius - radius * np.cos(t)))
    right = np.column_stack((radius * np.sin(t), -radius + radius * np.cos(t)))
    return np.vstack((np.array([[-60.0, 0.0]]), left, right[1:], np.array([[60.0, 0.0]])))


def s_curve():
    points = [(0.0, 0.0), (30.0, 0.0)]
    arc, heading, _ = arc_points(30.0, 0.0, 0.0, 25.0, 2.0)
    points += arc
    arc, heading, _ = arc_points(*points[-1], heading, 40.0, -2.5)
    return points + arc


PATHS = {"eight": PolylinePath.from_points(figure_eight()), "s_curve": PolylinePath.from_points(s_curve())}


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(sorted(PATHS)), fraction=st.floats(0.0, 1.0), offset=st.floats(-3.0, 3.0),
       hint_shift=st.floats(-1.0, 1.0), yaw_error=st.floats(-1.0, 1.0))
def test_projection_round_trip_within_1_mm(name, fraction, offset, hint_shift, yaw_error):
    path = PATHS[name]
    s = 1.0 + fraction * (path.length - 2.0)
    x, y, heading = path.pose_at(s, offset)
    point = path.project(x, y, heading + yaw_error, s + hint_shift)
    assert point.s == pytest.approx(s, abs=1e-3)
    assert point.lateral_error == pytest.approx(offset, abs=1e-3)
    assert point.heading_error == pytest.approx(wrap_angle(yaw_error), abs=1e-9)
    assert point.heading == pytest.approx(heading, abs=1e-9)
    assert point.curvature == pytest.approx(path.curvature_at(s), abs=1e-12)


def test_projection_follows_s_through_the_crossing_of_a_figure_eight():
    path = PATHS["eight"]
    previous, values = 0.0, []
    for s in np.arange(0.0, path.length, 0.3):
        x, y, heading = path.pose_at(s, 1.5 * math.sin(s / 7.0))
        previous = path.project(x, y, heading, previous).s
        values.append(previous)
    assert np.all(np.diff(values) > 0.0)
    assert np.allclose(values, np.arange(0.0, path.length, 0.3), atol=1e-6)


def test_projection_without_hint_takes_the_nearest_part_of_the_path():
    path = PATHS["s_curve"]
    x, y, heading = path.pose_at(50.0, -0.8)
    point = path.project(x, y, heading)
    assert (point.s, point.lateral_error) == pytest.approx((50.0, -0.8), abs=1e-6)


def test_beyond_the_ends_the_path_continues_straight():
    path = PolylinePath.from_points([(0.0, 0.0), (10.0, 0.0), (20.0, 5.0)])
    for s in (-4.0, path.length + 3.0):
        x, y, heading = path.pose_at(s, 0.5)
        point = path.project(x, y, heading, s)
        assert (point.s, point.lateral_error, point.curvature) == pytest.approx((s, 0.5, 0.0), abs=1e-9)
    assert path.curvature_at(-1.0) == 0.0 and path.curvature_at(path.length + 1.0) == 0.0
    start_heading = path.heading[0]
    assert path.pose_at(-4.0) == pytest.approx((-4.0 * math.cos(start_heading), -4.0 * math.sin(start_heading),
                                                start_heading))


def test_offset_of_a_circle_has_the_offset_radius():
    arc, _, _ = arc_points(0.0, 0.0, 0.0, 100.0, math.pi, spacing=1.0)
    base = PolylinePath.from_points([(-50.0, 0.0), (0.0, 0.0)] + arc)
    shifted = base.with_offset(LateralOffset(((0.0, 2.0),)))
    inside = (shifted.s > 60.0) & (shifted.s < shifted.length - 20.0)
    assert np.allclose(shifted.curvature[inside], 1.0 / 98.0, rtol=0.005)
    assert shifted.length == pytest.approx(base.length - 2.0 * math.pi, abs=0.05)
    for s in (30.0, 120.0, 250.0):
        x, y, _ = shifted.pose_at(s)
        seen = base.project(x, y, 0.0, float(shifted.route_s_at(s)))
        assert seen.lateral_error == pytest.approx(2.0, abs=2e-3)
        assert seen.s == pytest.approx(shifted.route_s_at(s), abs=2e-3)


def test_lane_change_offset_path_has_the_closed_form_curvature():
    base = PolylinePath.from_points([(0.0, 0.0), (400.0, 0.0)])
    offset = LateralOffset(((100.0, 0.0), (150.0, 3.5), (180.0, 3.5), (230.0, 0.0)))
    path = base.with_offset(offset)
    d, d1, d2 = offset.evaluate(path.route_s)
    # the closed forms at the samples' route arc length; the samples are interpolated from a
    # 0.5 m grid of the base path, hence the tolerances
    assert np.allclose(path.y, d, atol=5e-4)
    assert np.allclose(path.curvature, d2 / (1.0 + d1 ** 2) ** 1.5, atol=1e-5)
    assert np.allclose(path.heading, np.arctan(d1), atol=1e-4)
    fine = np.linspace(100.0, 230.0, 130001)
    _, f1, f2 = offset.evaluate(fine)
    assert path.curvature.max() == pytest.approx(np.max(f2 / (1.0 + f1 ** 2) ** 1.5), rel=2e-3)
    extra = np.trapezoid(np.sqrt(1.0 + f1 ** 2), fine) - 130.0
    assert path.length - base.length == pytest.approx(extra, abs=1e-3)
    x, y, heading = path.pose_at(160.0, -0.4)
    point = path.project(x, y, heading, 159.0)
    assert (point.s, point.lateral_error) == pytest.approx((160.0, -0.4), abs=1e-9)


def test_smoothstep_offset_derivatives_are_consistent():
    offset = LateralOffset(((10.0, 1.0), (40.0, -2.0)))
    s = np.linspace(0.0, 50.0, 5001)
    d, d1, d2 = offset.evaluate(s)
    assert d[0] == 1.0 and d[-1] == -2.0
    assert np.allclose(np.gradient(d, s), d1, atol=1e-3)
    assert np.allclose(np.gradient(d1, s), d2, atol=1e-3)


@pytest.mark.parametrize("points", [(), ((1.0, 0.0), (1.0, 2.0)), ((0.0, math.nan),)])
def test_invalid_lateral_offsets_are_refused(points):
    with pytest.raises(ConfigError, match="lateral offset"):
        LateralOffset(points)


def test_an_offset_beyond_the_centre_of_a_curve_is_refused():
    arc, _, _ = arc_points(0.0, 0.0, 0.0, 10.0, math.pi, spacing=0.5)
    base = PolylinePath.from_points([(0.0, 0.0)] + arc, curvature_window=2.0)
    with pytest.raises(ConfigError, match="centre of the curve"):
        base.with_offset(LateralOffset(((0.0, 12.0),)))


@pytest.mark.parametrize("points", [[(0.0, 0.0)], [(0.0, 0.0), (0.5, 0.0)], [(0.0, 0.0), (math.inf, 1.0)]])
def test_degenerate_polylines_are_refused(points):
    with pytest.raises(ConfigError, match="reference path"):
        PolylinePath.from_points(points)


def test_projection_walks_at_most_the_search_window_from_its_hint():
    path = PolylinePath.from_points([(0.0, 0.0), (200.0, 0.0)], search_window=50.0)
    assert path.project(150.0, 0.0, 0.0, 0.0).s <= 50.0 + path.spacing + 1e-9
    assert path.project(150.0, 0.0, 0.0, 120.0).s == pytest.approx(150.0)
    assert path.project(10.0, 0.0, 0.0, 190.0).s >= 140.0 - path.spacing - 1e-9


def test_heading_rate_is_the_derivative_of_the_heading_the_path_has():
    """heading_rate_at against finite differences of pose_at's heading (the tangent the
    projection uses), on an arc (1/R) and on paper_circuit, whose curvature is not the heading's
    derivative where it changes: 4.7e-4 1/m apart at most (the Savitzky-Golay value and
    derivative kernels; measured 4.71e-4). Against the differences over 0.5 m within 1e-4 1/m
    (5.0e-5 measured where the curvature changes fastest: the tangent is interpolated
    linearly between samples, the rate linearly between their central differences), where the
    curvature is 5.0e-4 off."""
    from evaluator.scenario.scenario import load_scenario

    arc, _, _ = arc_points(50.0, 0.0, 0.0, 80.0, math.pi / 2, spacing=1.0)
    path = PolylinePath.from_points([(0.0, 0.0), (50.0, 0.0)] + arc)
    inside = (path.s > 60.0) & (path.s < 50.0 + 40.0 * math.pi - 10.0)
    assert np.max(np.abs(path.heading_rate[inside] * 80.0 - 1.0)) < 0.02
    circuit = load_scenario("paper_circuit").reference_path()
    h = 0.25
    rates = np.array([[circuit.heading_rate_at(s), circuit.curvature_at(s),
                       wrap_angle(circuit.pose_at(s + h)[2] - circuit.pose_at(s - h)[2]) / (2 * h)]
                      for s in np.linspace(10.0, circuit.length - 10.0, 4000)])
    assert np.max(np.abs(rates[:, 0] - rates[:, 2])) < 1e-4
    assert np.max(np.abs(rates[:, 1] - rates[:, 2])) > 4e-4
    mismatch = np.abs(circuit.curvature - circuit.heading_rate)
    assert 4.5e-4 < mismatch.max() < 5.0e-4
    assert circuit.heading_rate_at(-1.0) == 0.0 == circuit.heading_rate_at(circuit.length + 1.0)
