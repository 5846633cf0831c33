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
    return not _circles_apart(a, b) and _corners_overlap(a, b, corners(a), corners(b))


def _circles_apart(a: Body, b: Body) -> bool:
    """Whether the circles of the bodies' half diagonals around their centres are apart."""
    reach = math.hypot(a.length, a.width) + math.hypot(b.length, b.width)
    return (a.x - b.x) ** 2 + (a.y - b.y) ** 2 >= 0.25 * reach * reach


def _corners_overlap(a: Body, b: Body, ca, cb) -> bool:
    """The separating-axis test of the bodies ``a``, ``b`` with corners ``ca``, ``cb``."""
    for axis in (*_axes(a), *_axes(b)):
        low_a, high_a = _projection(ca, axis)
        low_b, high_b = _projection(cb, axis)
        if high_a <= low_b or high_b <= low_a:
            return False
    return True


def distance(a: Body, b: Body) -> float:
    """Smallest distance between the bodies [m], 0 when they overlap: the smallest distance
    from a corner of one to an edge (segment) of the other."""
    ca, cb = corners(a), corners(b)
    if not _circles_apart(a, b) and _corners_overlap(a, b, ca, cb):
        return 0.0
    best = math.inf
    for points, other in ((ca, cb), (cb, ca)):
        for k in range(4):
            (start_x, start_y), (end_x, end_y) = other[k - 1], other[k]
            dx, dy = end_x - start_x, end_y - start_y
            length2 = dx * dx + dy * dy
            for px, py in points:
                t = ((px - start_x) * dx + (py - start_y) * dy) / length2
                t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                gap = math.hypot(px - start_x - t * dx, py - start_y - t * dy)
                if gap < best:
                    best = gap
    return best
