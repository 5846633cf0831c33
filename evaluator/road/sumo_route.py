"""The lanes of an ego route in a SUMO network, and the reference path along them.

A route is a list of edges. The ego drives one lane of each: it starts on ``start_lane`` of
the first edge and follows, at every junction, the connection from its lane to the next edge
through the junction's internal lanes (``getViaLaneID``, which may continue via further
internal lanes), exactly as a SUMO-driven vehicle that does not change lanes
(``tests/test_sumo_route.py`` compares with one). Where a lane has several connections to
the next edge, the target lane that connects on to the edge after it is preferred, then the
one with the same index, then the nearest index; where it has none, the route needs a lane
change and is refused. The network is read with ``sumolib`` (``withInternal=True``); libsumo
is not used here.
"""

from __future__ import annotations

import bisect
import math
import xml.sax
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import sumolib

from evaluator.errors import ScenarioError
from evaluator.road.reference_path import LateralOffset, PolylinePath

JOIN_TOLERANCE = 0.01
"""Consecutive lane shapes whose end and start are closer than this [m] share the point."""
MAX_JOIN_TURN = math.radians(120.0)
"""A next shape whose first point makes the route turn back by more than this [rad] at a
join starts behind the previous shape's end (overlapping shapes): that point is dropped."""
STRAIGHT_JOIN = 1e-4
"""A point where a junction lane of zero length (netconvert's junction of a straight
continuation, as at a node that splits an edge) joins two lanes, and that lies closer than
this [m] to the chord of its neighbours with its projection strictly inside the chord, is
not a vertex of the road: the route's polyline drops it. The threshold relies on the
network's 4 decimals (`evaluate scenario build` runs netconvert with --precision 4, which
puts a split point within 0.1 mm of the chord); a network written with 2 decimals keeps its
split points (measured on paper_circuit built so: the split lap's path up to 2.9 mm and
6.5e-4 1/m off the unsplit lap's). Real nodes on straight segments are dropped too, and the
path, pinned at the polyline's vertices, loosens there: icy_patch's exit straight (node b at
(350, 300) dropped) lies up to 1.18 mm off x = 350 m (0.012 mm with b kept), its heading up
to 2.2e-5 rad off; paper_circuit's path (n1-n3 dropped) moves by up to 0.18 mm, 2.1e-6 rad
and 2.6e-7 1/m."""
LISTED_NAMES = 8
"""How many edge or lane ids an error message lists at most."""


def _listing(names: Sequence[str]) -> str:
    shown = ", ".join(names[:LISTED_NAMES])
    return shown + (f", ... ({len(names)} in all)" if len(names) > LISTED_NAMES else "") if names else "none"


def read_network(net_file: Path) -> sumolib.net.Net:
    """The SUMO network in ``net_file`` with its internal (junction) lanes."""
    net_file = Path(net_file)
    if not net_file.is_file():
        raise ScenarioError(f"{net_file}: network file not found (build it with `evaluate scenario build NAME`)")
    try:
        net = sumolib.net.readNet(str(net_file), withInternal=True)
    except xml.sax.SAXParseException as error:
        raise ScenarioError(f"{net_file}: not a readable SUMO network: {error.getMessage()} "
                            f"at line {error.getLineNumber()}") from None
    except (KeyError, ValueError, TypeError, IndexError, AttributeError) as error:
        raise ScenarioError(f"{net_file}: not a readable SUMO network ({type(error).__name__}: {error})") from None
    if not net.getEdges(withInternal=False):
        raise ScenarioError(f"{net_file}: the network has no edges")
    return net


def normal_edge_ids(net: sumolib.net.Net) -> list[str]:
    """Ids of the network's edges that a route may use (not internal), sorted."""
    return sorted(edge.getID() for edge in net.getEdges(withInternal=False))


def _known_edge(net: sumolib.net.Net, edge_id: str) -> bool:
    return isinstance(edge_id, str) and net.hasEdge(edge_id) and net.getEdge(edge_id).getFunction() != "internal"


def _edges_are(net: sumolib.net.Net) -> str:
    return f"the network's edges are: {_listing(normal_edge_ids(net))}"


def check_route_edges(net: sumolib.net.Net, edges: Sequence[str], where: str) -> None:
    """ScenarioError unless ``edges`` are known, non-internal and each follows the previous;
    ``where`` names the ego's entry (messages say ``{where}.route: ...``)."""
    if not edges:
        raise ScenarioError(f"{where}.route: the route has no edges")
    for i, edge_id in enumerate(edges):
        if not _known_edge(net, edge_id):
            raise ScenarioError(f"{where}.route: unknown edge {edge_id!r} at position {i}; {_edges_are(net)}")
        if i:
            previous = net.getEdge(edges[i - 1])
            following = sorted(e.getID() for e in previous.getOutgoing())
            if edge_id not in following:
                raise ScenarioError(f"{where}.route: edge {edge_id!r} does not follow {edges[i - 1]!r}; "
                                    f"from {edges[i - 1]!r} the network leads to: {_listing(following)}")


def shortest_route(net: sumolib.net.Net, from_edge: str, to_edge: str, where: str,
                   vclass: str = "passenger") -> tuple[str, ...]:
    """The shortest route (by length) from ``from_edge`` to ``to_edge`` for ``vclass``."""
    for edge_id in (from_edge, to_edge):
        if not _known_edge(net, edge_id):
            raise ScenarioError(f"{where}: unknown edge {edge_id!r}; {_edges_are(net)}")
    path, _cost = net.getShortestPath(net.getEdge(from_edge), net.getEdge(to_edge), vClass=vclass)
    if not path:
        raise ScenarioError(f"{where}: no route for a {vclass} from edge {from_edge!r} to edge {to_edge!r}")
    return tuple(edge.getID() for edge in path)


def _next_connection(net: sumolib.net.Net, lane, next_edge, after_edge, where: str):
    """The connection the ego takes from ``lane`` onto ``next_edge`` (see the module docstring)."""
    candidates = [c for c in lane.getOutgoing() if c.getTo() is next_edge]
    if not candidates:
        connected = sorted(str(l.getIndex()) for l in lane.getEdge().getLanes()
                           if any(c.getTo() is next_edge for c in l.getOutgoing()))
        raise ScenarioError(f"{where}.route: lane {lane.getID()!r} has no connection to edge {next_edge.getID()!r} "
                            f"(the ego would have to change lanes); lanes of {lane.getEdge().getID()!r} that "
                            f"connect: {_listing(connected)}")

    def preference(connection) -> tuple[int, int, int]:
        target = connection.getToLane()
        continues = after_edge is None or any(c.getTo() is after_edge for c in target.getOutgoing())
        return (0 if continues else 1, abs(target.getIndex() - lane.getIndex()), target.getIndex())

    return min(candidates, key=preference)


def _internal_chain(net: sumolib.net.Net, connection) -> list:
    """The internal lanes of ``connection`` in driving order (empty without internal lanes)."""
    chain = []
    via = connection.getViaLaneID()
    target = connection.getToLane()
    while via:
        internal = net.getLane(via)
        chain.append(internal)
        onward = [c for c in internal.getOutgoing() if c.getToLane() is target]
        via = onward[0].getViaLaneID() if onward else ""
    return chain


def route_lanes(net: sumolib.net.Net, edges: Sequence[str], start_lane: int, where: str) -> tuple[str, ...]:
    """Ids of the lanes the ego drives along ``edges`` from lane ``start_lane`` of the first
    edge, internal junction lanes included; ``where`` names the ego's entry in messages."""
    return tuple(lane.getID() for lane in _route_lane_objects(net, edges, start_lane, where))


def _route_lane_objects(net: sumolib.net.Net, edges: Sequence[str], start_lane: int, where: str) -> list:
    check_route_edges(net, edges, where)
    first = net.getEdge(edges[0])
    if isinstance(start_lane, bool) or not isinstance(start_lane, int) or not 0 <= start_lane < first.getLaneNumber():
        raise ScenarioError(f"{where}.start_lane: {start_lane!r} is out of range; edge {edges[0]!r} has lanes "
                            f"0..{first.getLaneNumber() - 1}")
    lane = first.getLane(start_lane)
    lanes = [lane]
    for i in range(1, len(edges)):
        after = net.getEdge(edges[i + 1]) if i + 1 < len(edges) else None
        connection = _next_connection(net, lane, net.getEdge(edges[i]), after, where)
        lanes.extend(_internal_chain(net, connection))
        lane = connection.getToLane()
        lanes.append(lane)
    return lanes


@dataclass(frozen=True)
class RouteLane:
    """One lane of a route: its id, its edge, whether it is an internal junction lane, where
    it starts along the route's polyline (``start`` [m]), its polyline length [m], its
    length as SUMO counts lane positions (``sumo_length`` [m]) and the lateral offsets [m]
    (left positive, right to left) of the borders of its edge's lanes from this lane's
    centre (``borders``; an internal lane has only its own two)."""

    lane_id: str
    edge_id: str
    internal: bool
    start: float
    length: float
    sumo_length: float
    borders: tuple[float, ...]


@dataclass(frozen=True)
class LaneJoin:
    """Where one lane of a route meets the next: route arc length ``s`` [m], the gap between
    the end of one shape and the start of the next [m] and the heading change there [rad]."""

    s: float
    from_lane: str
    to_lane: str
    gap: float
    kink: float


@dataclass(frozen=True)
class RouteGeometry:
    """The lanes of an ego route and their concatenated shapes (``points``, (x, y) [m])."""

    edges: tuple[str, ...]
    start_lane: int
    lanes: tuple[RouteLane, ...]
    joins: tuple[LaneJoin, ...]
    points: tuple[tuple[float, float], ...]

    @property
    def length(self) -> float:
        """Arc length of the concatenated shapes [m]."""
        return self.lanes[-1].start + self.lanes[-1].length

    def edge_intervals(self, edge_id: str) -> tuple[tuple[float, float], ...]:
        """Route arc-length intervals [m] on the lanes of ``edge_id`` (one per visit)."""
        return tuple((lane.start, lane.start + lane.length) for lane in self.lanes
                     if lane.edge_id == edge_id and not lane.internal)

    def lane_at(self, route_s: float) -> RouteLane:
        """The lane of the route at route arc length ``route_s`` [m] (the first or last lane
        beyond the ends; in a gap between two shapes, the lane before it)."""
        starts = [lane.start for lane in self.lanes]
        return self.lanes[max(0, bisect.bisect_right(starts, route_s) - 1)]

    def route_s_of_start(self, position: float) -> float:
        """Route arc length [m] of the SUMO lane position ``position`` [m] on the first lane."""
        first = self.lanes[0]
        return position * first.length / first.sumo_length if first.sumo_length > 0 else position


def _heading(a: Sequence[float], b: Sequence[float]) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _turn(a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
    """|heading change| [rad] at ``b`` of the polyline a, b, c."""
    return abs(math.remainder(_heading(b, c) - _heading(a, b), 2.0 * math.pi))


def _shape(lane) -> list[tuple[float, float]]:
    """The lane's shape without repeated points (x, y) [m]."""
    shape = []
    for x, y in lane.getShape():
        if not shape or math.dist(shape[-1], (x, y)) >= JOIN_TOLERANCE:
            shape.append((float(x), float(y)))
    return shape


def _on_chord(a: Sequence[float], p: Sequence[float], b: Sequence[float]) -> bool:
    """Whether ``p`` lies closer than STRAIGHT_JOIN [m] to the line through ``a`` and ``b``
    with its projection strictly between them (a point on the line beyond ``b`` or before
    ``a`` is where the road doubles back, a vertex)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    chord2 = dx * dx + dy * dy
    along = (p[0] - a[0]) * dx + (p[1] - a[1]) * dy
    return 0.0 < along < chord2 and abs(dx * (p[1] - a[1]) - dy * (p[0] - a[0])) < STRAIGHT_JOIN * math.sqrt(chord2)


def _lane_borders(lane) -> tuple[float, ...]:
    """Offsets [m] of the borders of ``lane``'s edge's lanes from its centre, right to left
    (lane index 0 is the rightmost; an internal lane: its own two borders)."""
    width = float(lane.getWidth())
    if lane.getEdge().getFunction() == "internal":
        return (-0.5 * width, 0.5 * width)
    widths = [float(other.getWidth()) for other in lane.getEdge().getLanes()]
    right = -sum(widths[:lane.getIndex()]) - 0.5 * width
    borders = [right]
    for w in widths:
        borders.append(borders[-1] + w)
    return tuple(borders)


def route_geometry(net: sumolib.net.Net, edges: Sequence[str], start_lane: int, where: str) -> RouteGeometry:
    """The lanes of the route (see :func:`route_lanes`) and their shapes joined end to start."""
    points: list[tuple[float, float]] = []
    lanes: list[RouteLane] = []
    joins: list[LaneJoin] = []
    s = start = 0.0
    previous = None
    straight = False  # the last lane was a junction lane of zero length
    for lane in _route_lane_objects(net, edges, start_lane, where):
        shape = _shape(lane)
        if previous is not None:
            gap = math.dist(points[-1], shape[0])
            kink = 0.0
            if len(shape) > 1 and len(points) > 1:
                kink = math.remainder(_heading(shape[0], shape[1]) - _heading(points[-2], points[-1]), 2.0 * math.pi)
            joins.append(LaneJoin(s=s, from_lane=previous.getID(), to_lane=lane.getID(), gap=gap, kink=kink))
            start = s + gap
            if gap < JOIN_TOLERANCE:
                shape, start = shape[1:], s
                if straight and shape and len(points) > 1 and _on_chord(points[-2], points[-1], shape[0]):
                    # s stays the join's; the next point adds its distance from the point before
                    s -= math.dist(points[-2], points.pop())
            if len(shape) > 1 and len(points) > 1 and _turn(points[-2], points[-1], shape[0]) > MAX_JOIN_TURN:
                # The lane starts where the previous end lies along its first segment, behind that end.
                direction = _heading(shape[0], shape[1])
                start = s - ((points[-1][0] - shape[0][0]) * math.cos(direction)
                             + (points[-1][1] - shape[0][1]) * math.sin(direction))
                while len(shape) > 1 and _turn(points[-2], points[-1], shape[0]) > MAX_JOIN_TURN:
                    shape = shape[1:]
        for point in shape:
            if points:
                s += math.dist(points[-1], point)
            points.append(point)
        lanes.append(RouteLane(lane_id=lane.getID(), edge_id=lane.getEdge().getID(),
                               internal=lane.getEdge().getFunction() == "internal", start=start,
                               length=s - start, sumo_length=float(lane.getLength()),
                               borders=_lane_borders(lane)))
        straight = lanes[-1].internal and lanes[-1].length == 0.0
        previous = lane
    return RouteGeometry(edges=tuple(edges), start_lane=start_lane, lanes=tuple(lanes), joins=tuple(joins),
                         points=tuple(points))


def route_reference_path(geometry: RouteGeometry, *, lateral_offset: LateralOffset | None = None,
                         curvature_window: float | None = None) -> PolylinePath:
    """The reference path along the route's lanes, shifted by ``lateral_offset`` if given."""
    path = PolylinePath.from_points(geometry.points, curvature_window=curvature_window)
    return path if lateral_offset is None else path.with_offset(lateral_offset)
