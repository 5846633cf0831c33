"""Route lanes against a SUMO-driven vehicle, route geometry and network errors."""

import math
from pathlib import Path

import numpy as np
import pytest

from evaluator.errors import ScenarioError
from evaluator.road.sumo_route import (check_route_edges, read_network, route_geometry, route_lanes,
                                       route_reference_path, shortest_route)
from evaluator.scenario import load_scenario
from evaluator.scenario.build import run_netconvert
from evaluator.scenario.scenario import Sources

from conftest import without_splits

STEP = 0.05
"""SUMO step [s] of the test drives."""
TEST_SPEED = 10.0
"""Top speed of the test vehicles [m/s]: 0.5 m per step, so every lane longer than that is seen."""


def drive(net_file, trips):
    """Drive one SUMO vehicle after the other (no traffic) along each (edges, lane, position);
    for each: the lanes it was on, step by step without repeats, its front-bumper positions
    and the (internal lane, lane) pairs of its upcoming links at departure."""
    import libsumo

    libsumo.start(["sumo", "-n", str(net_file), "--step-length", str(STEP), "--no-step-log", "true",
                   "--no-warnings", "true"])
    results = []
    try:
        for i, (edges, lane, position) in enumerate(trips):
            vehicle = f"v{i}"
            libsumo.route.add(f"r{i}", list(edges))
            libsumo.vehicle.add(vehicle, f"r{i}", departLane=str(lane), departPos=str(position), departSpeed="0")
            libsumo.vehicle.setMaxSpeed(vehicle, TEST_SPEED)
            libsumo.vehicle.setLaneChangeMode(vehicle, 0)
            lanes, positions, links = [], [], None
            for _ in range(200_000):
                libsumo.simulationStep()
                if vehicle not in libsumo.vehicle.getIDList():
                    break
                if links is None:
                    links = [(link[4], link[0]) for link in libsumo.vehicle.getNextLinks(vehicle)]
                lane_id = libsumo.vehicle.getLaneID(vehicle)
                if not lanes or lanes[-1] != lane_id:
                    lanes.append(lane_id)
                positions.append(libsumo.vehicle.getPosition(vehicle))
            results.append((lanes, np.array(positions), links))
    finally:
        libsumo.close()
    return results


def assert_seen_as_sumo_drives(seen, geometry):
    """SUMO's per-step lanes are our lanes in order, none missing but those shorter than one
    step's travel (a vehicle may pass them between two steps)."""
    ours = [lane.lane_id for lane in geometry.lanes]
    remaining = iter(ours)
    assert all(lane in remaining for lane in seen), (seen, ours)
    long_enough = [lane.lane_id for lane in geometry.lanes if lane.sumo_length > TEST_SPEED * STEP]
    assert [lane for lane in seen if lane in long_enough] == long_enough, (seen, ours)


def upcoming_links(geometry):
    """Our lanes as SUMO's upcoming links list them: (first internal lane or '', next lane)."""
    links, i = [], 1
    lanes = geometry.lanes
    while i < len(lanes):
        if lanes[i].internal:
            first = lanes[i].lane_id
            while lanes[i].internal:
                i += 1
            links.append((first, lanes[i].lane_id))
        else:
            links.append(("", lanes[i].lane_id))
        i += 1
    return links


def catalogue_trips():
    urban = load_scenario("urban_junction")
    highway = load_scenario("highway_curves")
    circuit = load_scenario("paper_circuit")
    return {
        urban.net_file: [(("south_in", "west_out"), 0, 0.0), (("south_in", "south_out"), 0, 0.0),
                         (("north_in", "east_out"), 0, 0.0), (("east_in", "north_out"), 0, 0.0),
                         (("west_in", "east_out"), 0, 0.0)],
        highway.net_file: [(highway.route, lane, 0.0) for lane in (0, 1, 2)],
        circuit.net_file: [(circuit.route, 0, circuit.start_position)],
    }


@pytest.fixture(scope="module")
def drives():
    out = {}
    for net_file, trips in catalogue_trips().items():
        for trip, result in zip(trips, drive(net_file, trips)):
            out[(net_file.parent.name, trip[0], trip[1])] = result
    return out


def test_lane_sequence_equals_the_lanes_a_sumo_vehicle_drives(drives):
    checked = 0
    for (scenario, edges, lane), (lanes, _, links) in drives.items():
        net = read_network(load_scenario(scenario).net_file)
        geometry = route_geometry(net, edges, lane, "test")
        assert_seen_as_sumo_drives(lanes, geometry)
        assert links == upcoming_links(geometry), (scenario, edges, lane)
        checked += 1
    assert checked == 9


def test_internal_lane_chains_are_followed():
    net = read_network(load_scenario("urban_junction").net_file)
    lanes = route_lanes(net, ["south_in", "south_out"], 0, "test")
    assert len(lanes) == 4 and lanes[1].startswith(":") and lanes[2].startswith(":")
    left_turn = route_lanes(net, ["south_in", "west_out"], 0, "test")
    assert left_turn[0] == "south_in_0" and left_turn[1].startswith(":C_") and left_turn[2] == "west_out_0"


def test_s_increases_monotonically_along_a_drive_around_paper_circuit(drives):
    scenario = load_scenario("paper_circuit")
    path = scenario.reference_path()
    _, positions, _ = drives[("paper_circuit", scenario.route, 0)]
    s = scenario.start_s()
    values, errors = [], []
    for x, y in positions:
        point = path.project(x, y, 0.0, s)
        s = point.s
        values.append(s)
        errors.append(point.lateral_error)
    steps = np.diff(values)
    # SUMO's car drives the lane polyline, the path the smooth curve through its points: seen
    # from the curve a point on a chord of an R 50 m curve with 3 m points, up to the chord's
    # bulge (3^2 / (8 50) = 2.25 cm) inside it, advances faster by R / (R - bulge).
    bulge = 3.0 ** 2 / (8 * 50.0)
    assert np.all(steps >= 0.0) and np.all(steps < TEST_SPEED * STEP * 50.0 / (50.0 - bulge) + 1e-6)
    assert np.max(np.abs(errors)) < bulge + 1e-3
    assert values[-1] == pytest.approx(path.length, abs=TEST_SPEED * STEP + 0.2)
    start, end = path.pose_at(0.0), path.pose_at(path.length)
    assert math.dist(start[:2], end[:2]) < 0.5


def test_geometry_lanes_follow_each_other_and_map_edges_to_arc_length():
    net = read_network(load_scenario("highway_curves").net_file)
    geometry = route_geometry(net, ["hw1", "hw2", "hw3"], 1, "test")
    for before, after in zip(geometry.lanes, geometry.lanes[1:]):
        assert after.start == pytest.approx(before.start + before.length, abs=1e-9)
    assert all(j.gap < 1e-6 and abs(j.kink) < 2e-3 for j in geometry.joins)
    (start, end), = geometry.edge_intervals("hw2")
    assert start == geometry.lanes[2].start and end == pytest.approx(start + geometry.lanes[2].length)
    assert geometry.length == pytest.approx(sum(l.length for l in geometry.lanes))
    assert all(abs(l.length - l.sumo_length) < 0.01 for l in geometry.lanes)
    # SUMO gives all lanes of an edge the same length: lane positions on the outer lane of a
    # curve are stretched onto its longer shape
    outer = route_geometry(net, ["hw1", "hw2", "hw3"], 0, "test")
    first = outer.lanes[0]
    assert first.length > first.sumo_length + 0.5
    assert outer.route_s_of_start(60.0) == pytest.approx(60.0 * first.length / first.sumo_length)


@pytest.fixture(scope="module")
def lane_choice_net(tmp_path_factory):
    """a (1 lane) -> b (2 lanes) -> c (1 lane, reached only from b's left lane) and
    d (2 lanes) -> e (1 lane, reached only from d's left lane)."""
    folder = tmp_path_factory.mktemp("lanes")
    (folder / "t.nod.xml").write_text(
        '<nodes><node id="n0" x="0" y="0"/><node id="n1" x="100" y="0"/><node id="n2" x="200" y="0"/>'
        '<node id="n3" x="300" y="0"/><node id="n4" x="0" y="50"/><node id="n5" x="100" y="50"/>'
        '<node id="n6" x="200" y="50"/></nodes>\n')
    (folder / "t.edg.xml").write_text(
        '<edges><edge id="a" from="n0" to="n1" numLanes="1"/><edge id="b" from="n1" to="n2" numLanes="2"/>'
        '<edge id="c" from="n2" to="n3" numLanes="1"/><edge id="d" from="n4" to="n5" numLanes="2"/>'
        '<edge id="e" from="n5" to="n6" numLanes="1"/></edges>\n')
    (folder / "t.con.xml").write_text(
        '<connections><connection from="a" to="b" fromLane="0" toLane="0"/>'
        '<connection from="a" to="b" fromLane="0" toLane="1"/><connection from="b" to="c" fromLane="1" toLane="0"/>'
        '<connection from="d" to="e" fromLane="1" toLane="0"/></connections>\n')
    sources = Sources(kind="plain", files=(("nodes", folder / "t.nod.xml"), ("edges", folder / "t.edg.xml"),
                                           ("connections", folder / "t.con.xml")))
    return run_netconvert(sources, folder, folder / "t.net.xml", "lane test")


def test_the_target_lane_that_continues_is_chosen_as_sumo_does(lane_choice_net):
    net = read_network(lane_choice_net)
    ours = route_geometry(net, ["a", "b", "c"], 0, "test")
    assert [l.lane_id for l in ours.lanes if not l.internal] == ["a_0", "b_1", "c_0"]
    (lanes, _, links), = drive(lane_choice_net, [(("a", "b", "c"), 0, 0.0)])
    assert_seen_as_sumo_drives(lanes, ours)
    assert links == upcoming_links(ours)


def test_a_route_that_needs_a_lane_change_is_refused(lane_choice_net):
    net = read_network(lane_choice_net)
    with pytest.raises(ScenarioError, match=r"lane 'd_0' has no connection to edge 'e'.*connect: 1$"):
        route_lanes(net, ["d", "e"], 0, "f.yaml: ego")
    assert route_lanes(net, ["d", "e"], 1, "test")[-1] == "e_0"


def test_route_errors_name_the_edge_and_what_is_allowed():
    net = read_network(load_scenario("urban_junction").net_file)
    with pytest.raises(ScenarioError, match=r"^f.yaml: ego.route: unknown edge 'nowhere' at position 1; the network's edges "
                                            r"are: east_in, east_out, north_in"):
        check_route_edges(net, ["south_in", "nowhere"], "f.yaml: ego")
    with pytest.raises(ScenarioError, match=r"edge 'east_out' does not follow 'west_out'; from 'west_out' the "
                                            r"network leads to: west_in$"):
        check_route_edges(net, ["west_out", "east_out"], "f.yaml")
    with pytest.raises(ScenarioError, match=r"unknown edge ':C_10'"):
        check_route_edges(net, [":C_10"], "f.yaml")
    with pytest.raises(ScenarioError, match=r"^f.yaml: ego.start_lane: 1 is out of range; edge 'south_in' has lanes 0..0$"):
        route_lanes(net, ["south_in"], 1, "f.yaml: ego")
    with pytest.raises(ScenarioError, match="no edges"):
        check_route_edges(net, [], "f.yaml")


def test_shortest_route_between_two_edges(lane_choice_net):
    net = read_network(load_scenario("urban_junction").net_file)
    assert shortest_route(net, "south_in", "east_out", "test") == ("south_in", "east_out")
    assert shortest_route(net, "west_out", "south_out", "test") == ("west_out", "west_in", "south_out")
    with pytest.raises(ScenarioError, match="no route for a passenger from edge 'c' to edge 'a'"):
        shortest_route(read_network(lane_choice_net), "c", "a", "test")


@pytest.mark.parametrize("content, message", [
    (None, "network file not found"),
    ("<net><edge id='a'", "not a readable SUMO network"),
    ("this is not xml", "not a readable SUMO network"),
    ('<net version="1.20"></net>', "the network has no edges"),
])
def test_missing_or_corrupt_networks_are_one_line_errors(tmp_path, content, message):
    net_file = tmp_path / "bad.net.xml"
    if content is not None:
        net_file.write_text(content)
    with pytest.raises(ScenarioError, match=message) as error:
        read_network(net_file)
    assert str(net_file) in str(error.value) and "\n" not in str(error.value)


def test_overlapping_shapes_at_a_joint_do_not_step_back():
    """The second lane starts 0.6 m behind the end of the first (and 5 cm to the side): its
    first point would make the route step back, a heading reversal that gave curvature
    spikes of +-0.1 1/m; it is dropped and the lane starts 0.6 m before the join."""
    net = read_network(Path(__file__).parent / "data" / "overlapping_lanes.net.xml")
    geometry = route_geometry(net, ["A", "B"], 0, "test")
    assert geometry.points == ((0.0, 0.0), (100.0, 0.0), (200.0, 0.05))
    assert [lane.start for lane in geometry.lanes] == pytest.approx([0.0, 99.4])
    assert geometry.joins[0].gap == pytest.approx(math.hypot(0.6, 0.05))
    path = route_reference_path(geometry)
    assert np.max(np.abs(path.curvature)) < 1e-4


def test_edges_split_inside_straight_segments_give_the_path_of_the_unsplit_road(tmp_path):
    """paper_circuit's edges are split (<split> inside straight segments between two shape
    points; libsumo's moveToXY costs per shape point of the ego's edge): the nodes add points
    on the chords and zero-length junction lanes; the route drops those points, so the lap
    built from the sources without the splits gives the same polyline and the same path, to
    the bit. (The unsplit lap's own nodes n1-n3 lie on straight segments too, within 0.05 mm
    of their neighbours' chords, and are dropped as well.)"""
    split = load_scenario("paper_circuit")
    source = split.sources.files
    (nodes,), (edges,) = ([path for role, path in source if role == wanted] for wanted in ("nodes", "edges"))
    text = edges.read_text(encoding="utf-8")
    (tmp_path / "lap.edg.xml").write_text(without_splits(text), encoding="utf-8")
    assert "<split pos" in text and "<split pos" not in (tmp_path / "lap.edg.xml").read_text(encoding="utf-8")
    sources = Sources(kind="plain", files=(("nodes", nodes), ("edges", tmp_path / "lap.edg.xml")))
    net = read_network(run_netconvert(sources, tmp_path, tmp_path / "lap.net.xml", "unsplit lap"))
    assert len(net.getEdges(withInternal=False)) == 4 < len(split.route)
    whole = route_geometry(net, ["c1", "c2", "c3", "c4"], 0, "test")
    pieces = split.route_geometry()
    assert sum(lane.internal for lane in pieces.lanes) == len(split.route) - 1
    assert pieces.points == whole.points and pieces.length == pytest.approx(whole.length, abs=1e-9)
    a, b = route_reference_path(whole), split.lane_path()
    for name in ("x", "y", "heading", "curvature", "heading_rate"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def joined_net(folder, a_shape, b_shape):
    """A hand-written network: lane A_0 along ``a_shape``, then B_0 along ``b_shape``, joined
    at A's end by a junction lane of zero shape (0.1 m long as SUMO counts, as netconvert
    writes at a node that splits an edge)."""
    def text(shape):
        return " ".join(f"{x!r},{y!r}" for x, y in shape)

    def length(shape):
        return sum(math.dist(p, q) for p, q in zip(shape, shape[1:]))

    jx, jy = a_shape[-1]
    file = folder / "joined.net.xml"
    file.write_text(f'''<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50">
    <location netOffset="0.00,0.00" convBoundary="-100.00,-100.00,400.00,200.00" origBoundary="-100.00,-100.00,400.00,200.00" projParameter="!"/>
    <edge id=":J_0" function="internal">
        <lane id=":J_0_0" index="0" speed="20.00" length="0.10" shape="{text([(jx, jy), (jx, jy)])}"/>
    </edge>
    <edge id="A" from="n0" to="J" priority="1">
        <lane id="A_0" index="0" speed="20.00" length="{length(a_shape):.4f}" shape="{text(a_shape)}"/>
    </edge>
    <edge id="B" from="J" to="n2" priority="1">
        <lane id="B_0" index="0" speed="20.00" length="{length(b_shape):.4f}" shape="{text(b_shape)}"/>
    </edge>
    <junction id="n0" type="dead_end" x="{a_shape[0][0]:.4f}" y="{a_shape[0][1]:.4f}" incLanes="" intLanes="" shape=""/>
    <junction id="J" type="priority" x="{jx:.4f}" y="{jy:.4f}" incLanes="A_0" intLanes=":J_0_0" shape="">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="n2" type="dead_end" x="{b_shape[-1][0]:.4f}" y="{b_shape[-1][1]:.4f}" incLanes="B_0" intLanes="" shape=""/>
    <connection from="A" to="B" fromLane="0" toLane="0" via=":J_0_0" dir="s" state="M"/>
    <connection from=":J_0" to="B" fromLane="0" toLane="0" dir="s" state="M"/>
</net>
''', encoding="utf-8")
    return route_geometry(read_network(file), ["A", "B"], 0, "test")


@pytest.mark.parametrize("join, kept", [
    ((100.0, 0.0), False),     # a split point exactly on a straight segment: not a vertex of the road
    ((100.0, 0.00009), False),  # 0.09 mm off the chord: within the 0.1 mm of 4 decimals
    ((100.0, 0.001), True),    # 1 mm off the chord: a vertex
])
def test_a_zero_length_join_on_its_neighbours_chord_is_dropped(tmp_path, join, kept):
    """The join point of a zero-length junction lane is dropped when it lies within
    STRAIGHT_JOIN (0.1 mm) of the chord from the point before to the point after, so the
    route's polyline is the unsplit road's (0, 0) - (200, 0) - (300, 100); 1 mm off the
    chord it is kept (the arc length: the two segments' lengths, closed form)."""
    geometry = joined_net(tmp_path, [(0.0, 0.0), join], [join, (200.0, 0.0), (300.0, 100.0)])
    if kept:
        assert geometry.points == ((0.0, 0.0), join, (200.0, 0.0), (300.0, 100.0))
        assert geometry.length == pytest.approx(2.0 * math.hypot(100.0, join[1]) + 100.0 * math.sqrt(2.0), abs=1e-12)
    else:
        assert geometry.points == ((0.0, 0.0), (200.0, 0.0), (300.0, 100.0))
        assert geometry.length == pytest.approx(200.0 + 100.0 * math.sqrt(2.0), abs=1e-12)
    a, junction, b = geometry.lanes
    assert (a.lane_id, junction.lane_id, b.lane_id) == ("A_0", ":J_0_0", "B_0")
    assert b.start == junction.start == pytest.approx(math.hypot(100.0, join[1]), abs=1e-12)


@pytest.mark.parametrize("after", [(50.0, 0.0), (-50.0, 0.0), (0.0, 0.0)])  # the last: a chord of zero length
def test_a_zero_length_join_where_the_road_doubles_back_is_kept(tmp_path, after):
    """A join point on the line through its neighbours but outside the chord between them
    (the road goes out to x = 100 m and back along the same line) is a vertex: dropping it
    would cut the route's arc length from 100 + |100 - x| m to |x| m."""
    geometry = joined_net(tmp_path, [(0.0, 0.0), (100.0, 0.0)], [(100.0, 0.0), after])
    assert geometry.points == ((0.0, 0.0), (100.0, 0.0), after)
    assert geometry.length == pytest.approx(100.0 + 100.0 - after[0], abs=1e-12)
