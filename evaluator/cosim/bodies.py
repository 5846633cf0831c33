"""Vehicle bodies as oriented rectangles: overlap (collision) and distance (gap).

A body is the rectangle of a vehicle's length and width around its centre, turned by its yaw
(rad, counter-clockwise from east; the frame of the model). Two convex polygons overlap if
and only if no edge normal of either separates their projections (the separating axis
theorem, Gottschalk, Lin, Manocha, SIGGRAPH 1996; Ericson, *Real-Time Collision Detection*,
2005, Section 4.4): a rectangle has two edge directions, so four axes decide. Bodies that only
touch (projections meeting in a point) do not overlap. The distance between two bodies that
do not overlap is the smallest distance from a corner of one to an edge of the other (for
convex polygons that do not intersect, the closest pair always has a vertex at one end).
The geometry is compiled (numba) on the bodies' fields: an overlap test costs about 0.5 us
from Python instead of 5 us in Python, a distance 0.6 us instead of 12 us.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit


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
    return _corners(body.x, body.y, body.yaw, body.length, body.width)


def overlap(a: Body, b: Body) -> bool:
    """Whether the bodies overlap (share interior points); bodies farther apart than their
    half diagonals together are ruled out first."""
    return _overlap(*a, *b)


def distance(a: Body, b: Body) -> float:
    """Smallest distance between the bodies [m], 0 when they overlap: the smallest distance
    from a corner of one to an edge (segment) of the other."""
    return _distance(*a, *b)


# The compiled geometry, on the bodies' fields (x, y, yaw, length, width).

@njit(cache=True)
def _corners(x: float, y: float, yaw: float, length: float, width: float):
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    return ((x + c * hl - s * hw, y + s * hl + c * hw), (x - c * hl - s * hw, y - s * hl + c * hw),
            (x - c * hl + s * hw, y - s * hl - c * hw), (x + c * hl + s * hw, y + s * hl - c * hw))


@njit(cache=True)
def _projection(points, axis_x: float, axis_y: float) -> tuple[float, float]:
    low, high = math.inf, -math.inf
    for px, py in points:
        value = px * axis_x + py * axis_y
        low, high = min(low, value), max(high, value)
    return low, high


@njit(cache=True)
def _circles_apart(ax, ay, a_length, a_width, bx, by, b_length, b_width) -> bool:
    """Whether the circles of the bodies' half diagonals around their centres are apart."""
    reach = math.hypot(a_length, a_width) + math.hypot(b_length, b_width)
    return (ax - bx) ** 2 + (ay - by) ** 2 >= 0.25 * reach * reach


@njit(cache=True)
def _corners_overlap(a_yaw: float, b_yaw: float, ca, cb) -> bool:
    """The separating-axis test of the bodies at ``a_yaw``, ``b_yaw`` [rad] with corners
    ``ca``, ``cb``: the axes are each body's heading and its normal."""
    for yaw in (a_yaw, b_yaw):
        c, s = math.cos(yaw), math.sin(yaw)
        for axis_x, axis_y in ((c, s), (-s, c)):
            low_a, high_a = _projection(ca, axis_x, axis_y)
            low_b, high_b = _projection(cb, axis_x, axis_y)
            if high_a <= low_b or high_b <= low_a:
                return False
    return True


@njit(cache=True)
def _overlap(ax, ay, a_yaw, a_length, a_width, bx, by, b_yaw, b_length, b_width) -> bool:
    if _circles_apart(ax, ay, a_length, a_width, bx, by, b_length, b_width):
        return False
    return _corners_overlap(a_yaw, b_yaw, _corners(ax, ay, a_yaw, a_length, a_width),
                            _corners(bx, by, b_yaw, b_length, b_width))


@njit(cache=True)
def _distance(ax, ay, a_yaw, a_length, a_width, bx, by, b_yaw, b_length, b_width) -> float:
    ca, cb = _corners(ax, ay, a_yaw, a_length, a_width), _corners(bx, by, b_yaw, b_length, b_width)
    if not _circles_apart(ax, ay, a_length, a_width, bx, by, b_length, b_width) and _corners_overlap(a_yaw, b_yaw, ca, cb):
        return 0.0
    best = math.inf
    for points, other in ((ca, cb), (cb, ca)):
        for k in range(4):
            (start_x, start_y), (end_x, end_y) = other[(k + 3) % 4], other[k]
            dx, dy = end_x - start_x, end_y - start_y
            length2 = dx * dx + dy * dy
            for px, py in points:
                t = ((px - start_x) * dx + (py - start_y) * dy) / length2
                t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                gap = math.hypot(px - start_x - t * dx, py - start_y - t * dy)
                if gap < best:
                    best = gap
    return best
