"""OpenStreetMap-like sparse roads built by netconvert from plain XML (for the geometry tests).

Points lie exactly on known arcs, tens of metres apart as OSM ways have them, and two ways
meet at a node with a heading kink (a way joint)."""

import math
from pathlib import Path

import yaml

from evaluator.scenario import load_scenario

LANE_WIDTH = 3.75


def arc(x, y, heading, radius, angle, spacing):
    """Points every ~``spacing`` [m] on an arc of ``radius`` [m] turning by ``angle`` [rad]
    (left positive) from (x, y) at ``heading``; returns the points and the end heading
    (radius inf: a straight of length ``angle``)."""
    if math.isinf(radius):
        n = max(1, math.ceil(angle / spacing))
        return [(x + angle * i / n * math.cos(heading), y + angle * i / n * math.sin(heading))
                for i in range(1, n + 1)], heading
    side = math.copysign(1.0, angle)
    cx, cy = x - side * radius * math.sin(heading), y + side * radius * math.cos(heading)
    n = max(1, math.ceil(abs(angle) * radius / spacing))
    points = []
    for i in range(1, n + 1):
        h = heading + angle * i / n
        points.append((cx + side * radius * math.sin(h), cy - side * radius * math.cos(h)))
    return points, heading + angle


def polyline(start, heading, pieces):
    """The points of consecutive ``pieces`` (radius [m], angle [rad] or length [m], spacing [m])."""
    points = [start]
    for radius, angle, spacing in pieces:
        more, heading = arc(*points[-1], heading, radius, angle, spacing)
        points += more
    return points, heading


MOTORWAY = (  # way 1, then way 2 starting with a 1.5 deg kink at the joint
    ((math.inf, 400.0, 50.0), (1000.0, math.radians(25.0), 48.0)),
    ((700.0, -math.radians(30.0), 55.0), (math.inf, 300.0, 60.0)))
MOTORWAY_KINK = math.radians(1.5)

# A race-track-like way: gently curved "straights" with points 40 m apart, an R 10 m hairpin
# with points 5 m apart and an R 25 m corner with points 8 m apart.
TRACK = (((2000.0, math.radians(4.0), 40.0), (10.0, math.pi, 5.0), (2000.0, -math.radians(4.0), 40.0),
          (25.0, -math.pi / 2, 8.0), (2000.0, math.radians(4.0), 40.0)),)
TRACK_CORNERS = (10.0, 25.0)


def write_road(folder: Path, ways, kink=0.0, lanes=1) -> Path:
    """A scenario folder with plain-XML ``ways`` (one edge each of ``lanes`` lanes centred on the points, joined end to start, the
    next starting ``kink`` [rad] left of the previous end heading), built by netconvert."""
    folder.mkdir(parents=True, exist_ok=True)
    nodes, edges = [(0.0, 0.0)], []
    start, heading = (0.0, 0.0), 0.0
    for i, way in enumerate(ways):
        if i:
            heading += kink
        points, heading = polyline(start, heading, way)
        nodes.append(points[-1])
        edges.append(points)
        start = points[-1]
    (folder / "road.nod.xml").write_text("<nodes>" + "".join(
        f'<node id="n{i}" x="{x:.6f}" y="{y:.6f}"/>' for i, (x, y) in enumerate(nodes)) + "</nodes>\n")
    (folder / "road.edg.xml").write_text("<edges>" + "".join(
        f'<edge id="w{i}" from="n{i}" to="n{i + 1}" numLanes="{lanes}" spreadType="center" width="{LANE_WIDTH}" speed="33" '
        f'shape="{" ".join(f"{x:.6f},{y:.6f}" for x, y in points)}"/>' for i, points in enumerate(edges)) + "</edges>\n")
    spec = {"description": "A sparse OpenStreetMap-like test road.", "network": "road.net.xml",
            "sources": {"nodes": "road.nod.xml", "edges": "road.edg.xml"},
            "ego": {"route": [f"w{i}" for i in range(len(ways))], "start_lane": 0, "start_position": 5.0},
            "end": {"route_end": True}, "speed_profile": {"type": "constant", "speed": 15.0}}
    (folder / "scenario.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    from evaluator.scenario.build import build_network

    build_network(load_scenario(folder))
    return folder
