"""Vehicle bodies as oriented rectangles: overlap (collision) and distance (gap).

A body is the rectangle of a vehicle's length and width around its centre, turned by its yaw
(rad, counter-clockwise from east; the frame of the model). Two convex polygons overlap if
and only if no edge normal of either separates their projections (the separating axis
theorem, Gottschalk, Lin, Manocha, SIGGRAPH 1996; Ericson, *Real-Time Collision Detection*,
2005, Section 4.4): a rectangle has two edge directions, so four axes decide. Bodies that only
touch (projections meeting in a point) do not overlap. The distance between two bodies that
do not overlap is the smallest distance from a corner of one to an edge of the other (for
convex polygons that do not intersect, the closest pair always has a vertex at one end).
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Body(NamedTuple):
    """Centre ``x, y`` [m], ``yaw`` [rad], ``length`` and ``width`` [m]."""

    x: float
    y: float
    yaw: float
    length: float
    width: float


def body_from_front(x: float, y: float, yaw: float, length: float, width: float) -> Body:
    """The body of a vehicle whose front bumper centre is at (x, y) [m] (SUMO's position)."""
    return Body(x - 0.5 * length * math.cos(yaw), y - 0.5 * length * math.sin(yaw), yaw, length, width)


def corners(body: Body) -> tuple[tuple[float, float], ...]:
    """The four corners [m], counter-clockwise from front left."""
    c, s = math.cos(body.yaw), math.sin(body.yaw)
    hl, hw = 0.5 * body.length, 0.5 * body.width
    return tuple((body.x + c * u - s * v, body.y + s * u + c * v)
                 for u, v in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)))


def _axes(body: Body) -> tuple[tuple[float, float], tuple[float, float]]:
    c, s = math.cos(body.yaw), math.sin(body.yaw)
    return (c, s), (-s, c)


def _projection(points, axis: tuple[float, float]) -> tuple[float, float]:
    values = [px * axis[0] + py * axis[1] for px, py in points]
    return min(values), max(values)


def overlap(a: Body, b: Body) -> bool:
    """Whether the bodies overlap (share interior points); bodies farther apart than their
    half diagonals together are ruled out first."""
    reach = math.hypot(a.length, a.width) + math.hypot(b.length, b.width)
    if (a.x - b.x) ** 2 + (a.y - b.y) ** 2 >= 0.25 * reach * reach:
        return False
    ca, cb = corners(a), corners(b)
    for axis in (*_axes(a), *_axes(b)):
        low_a, high_a = _projection(ca, axis)
        low_b, high_b = _projection(cb, axis)
        if high_a <= low_b or high_b <= low_a:
            return False
    return True


def _point_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def distance(a: Body, b: Body) -> float:
    """Smallest distance between the bodies [m], 0 when they overlap."""
    if overlap(a, b):
        return 0.0
    ca, cb = corners(a), corners(b)
    return min(_point_segment(p, edge_start, edge_end)
               for points, other in ((ca, cb), (cb, ca)) for p in points
               for edge_start, edge_end in zip(other, other[1:] + other[:1]))
