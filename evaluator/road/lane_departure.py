"""Lane departure: whether the ego's body lies inside one lane of the road it drives.

Computed from the plant's pose and the route's own geometry, not from SUMO's lane mapping:
SUMO maps a moved vehicle onto a lane by its front bumper, and at a route's end on a circuit
(the last lane ends where the first begins) it mapped the ego onto the first lane with the
longitudinal distance before that lane's start reported as its lateral position (1.5 m while
the ego was 1 mm from the centre), which set the flag in every finished paper_circuit run.

The body is the rectangle ``length`` x ``width`` [m] with its front ``cg_to_front_bumper``
[m] ahead of the centre of gravity. Its lateral extent from the centre of the route's lane
follows from the lateral offset ``y`` [m] (left positive) and the heading ``dpsi`` [rad]
relative to the lane: ``y + a sin(dpsi) + b cos(dpsi)`` over the corners (a, b). The body has
departed while no lane of the edge (the lane borders of :class:`~evaluator.road.sumo_route.RouteLane`)
holds the whole extent: while it straddles a border or lies beyond the outer ones.
"""

from __future__ import annotations

import math
from typing import Sequence

from evaluator.road.reference_path import PolylinePath
from evaluator.road.sumo_route import RouteGeometry
from evaluator.vehicle.params import VehicleParams
from evaluator.vehicle.plants import PSI, X, Y


def body_lateral_extent(offset: float, heading: float, length: float, width: float,
                        cg_to_front: float) -> tuple[float, float]:
    """Lowest and highest lateral position [m] of the body's corners, for the centre of
    gravity ``offset`` [m] left of a line and the body at ``heading`` [rad] to it."""
    sin = math.sin(heading)
    front, rear = cg_to_front * sin, (cg_to_front - length) * sin
    across = 0.5 * width * abs(math.cos(heading))
    return offset + min(front, rear) - across, offset + max(front, rear) + across


def departs(low: float, high: float, borders: Sequence[float]) -> bool:
    """True unless one lane, between two consecutive ``borders`` [m] (right to left), holds
    the lateral extent [``low``, ``high``] [m]."""
    return not any(right <= low and high <= left for right, left in zip(borders, borders[1:]))


class LaneDeparture:
    """The lane-departure flag of an ego pose on a route.

    ``route_path`` is the reference path along the route's lanes (no lateral offset: its
    lateral error is the offset from the lane's centre), ``geometry`` gives the lane borders
    along the route.
    """

    def __init__(self, geometry: RouteGeometry, route_path: PolylinePath, vehicle: VehicleParams) -> None:
        self.geometry = geometry
        self.route_path = route_path
        self._body = (vehicle.length, vehicle.width, vehicle.cg_to_front_bumper)

    def __call__(self, x: float, y: float, yaw: float, route_s_hint: float) -> bool:
        """Whether the body with its centre of gravity at (x, y) [m] and yaw [rad] has
        departed; ``route_s_hint`` [m] is a route arc length near the pose."""
        point = self.route_path.project(x, y, yaw, route_s_hint)
        low, high = body_lateral_extent(point.lateral_error, point.heading_error, *self._body)
        return departs(low, high, self.geometry.lane_at(point.s).borders)

    def of(self, ego, path: PolylinePath) -> bool:
        """The flag of the ego's plant pose (an :class:`~evaluator.ego.EgoVehicle` on ``path``,
        the run's reference path, whose ``s`` gives the hint)."""
        return self(float(ego.x[X]), float(ego.x[Y]), float(ego.x[PSI]), float(path.route_s_at(ego.s)))
