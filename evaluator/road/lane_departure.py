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

The check runs once per SUMO sync as one numba-compiled call (:func:`departure_flag`:
projection on the route's samples, body extent, lane lookup, borders), 2 us instead of the
19 us of the same steps in Python.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numba import njit

from evaluator.road.projection import project_on_samples, start_sample
from evaluator.road.reference_path import PolylinePath
from evaluator.road.sumo_route import RouteGeometry
from evaluator.vehicle.params import VehicleParams
from evaluator.vehicle.plants import PSI, X, Y

# Columns of the lane table: where each lane starts along the route [m], how many borders it
# has, then its borders [m] (nan beyond their count).
L_START, L_COUNT, L_BORDERS = 0, 1, 2


@njit(cache=True)
def body_lateral_extent(offset: float, heading: float, length: float, width: float,
                        cg_to_front: float) -> tuple[float, float]:
    """Lowest and highest lateral position [m] of the body's corners, for the centre of
    gravity ``offset`` [m] left of a line and the body at ``heading`` [rad] to it."""
    sin = math.sin(heading)
    front, rear = cg_to_front * sin, (cg_to_front - length) * sin
    across = 0.5 * width * abs(math.cos(heading))
    return offset + min(front, rear) - across, offset + max(front, rear) + across


@njit(cache=True)
def departs(low: float, high: float, borders: Sequence[float]) -> bool:
    """True unless one lane, between two consecutive ``borders`` [m] (right to left), holds
    the lateral extent [``low``, ``high``] [m]."""
    for i in range(len(borders) - 1):
        if borders[i] <= low and high <= borders[i + 1]:
            return False
    return True


@njit(cache=True)
def departure_flag(samples: np.ndarray, spacing: float, window: int, lanes: np.ndarray, body: np.ndarray,
                   x: float, y: float, yaw: float, route_s_hint: float) -> bool:
    """Whether the body (``body = (length, width, cg_to_front)`` [m]) with its centre of
    gravity at (x, y) [m] and yaw [rad] has departed from the lanes of the route whose path
    has the projection ``samples`` every ``spacing`` [m] (walked at most ``window`` samples
    from the route arc length ``route_s_hint`` [m]) and the lane table ``lanes`` (L_*)."""
    xs = samples[0]
    k = start_sample(route_s_hint, 1.0 / spacing, len(xs) - 1)
    s, offset, heading, _, _ = project_on_samples(xs, samples[1], samples[2], samples[3], samples[4], spacing,
                                                  window, k, x, y, yaw)
    low, high = body_lateral_extent(offset, heading, body[0], body[1], body[2])
    lane = max(np.searchsorted(lanes[:, L_START], s, side="right") - 1, 0)
    return departs(low, high, lanes[lane, L_BORDERS:L_BORDERS + int(lanes[lane, L_COUNT])])


@njit(cache=True)
def departure_of_pose(samples: np.ndarray, spacing: float, window: int, lanes: np.ndarray, body: np.ndarray,
                      plant: np.ndarray, path_s: np.ndarray, path_route_s: np.ndarray, s: float) -> bool:
    """:func:`departure_flag` of the plant state ``plant`` (indices X, Y, PSI) at arc length
    ``s`` [m] of a reference path whose route arc length is ``path_route_s`` over ``path_s``."""
    return departure_flag(samples, spacing, window, lanes, body, plant[X], plant[Y], plant[PSI],
                          np.interp(s, path_s, path_route_s))


class LaneDeparture:
    """The lane-departure flag of an ego pose on a route (one compiled call).

    ``route_path`` is the reference path along the route's lanes (no lateral offset: its
    lateral error is the offset from the lane's centre), ``geometry`` gives the lane borders
    along the route.
    """

    def __init__(self, geometry: RouteGeometry, route_path: PolylinePath, vehicle: VehicleParams) -> None:
        self.geometry = geometry
        self.route_path = route_path
        self._samples = np.array(route_path.samples)
        self._spacing, self._window = route_path.spacing, route_path.walk_window
        widest = max(len(lane.borders) for lane in geometry.lanes)
        self._lanes = np.full((len(geometry.lanes), L_BORDERS + widest), np.nan)
        for row, lane in zip(self._lanes, geometry.lanes):
            row[L_START], row[L_COUNT] = lane.start, len(lane.borders)
            row[L_BORDERS:L_BORDERS + len(lane.borders)] = lane.borders
        self._body = np.array([vehicle.length, vehicle.width, vehicle.cg_to_front_bumper])

    def __call__(self, x: float, y: float, yaw: float, route_s_hint: float) -> bool:
        """Whether the body with its centre of gravity at (x, y) [m] and yaw [rad] has
        departed; ``route_s_hint`` [m] is a route arc length near the pose."""
        return departure_flag(self._samples, self._spacing, self._window, self._lanes, self._body, x, y, yaw,
                              route_s_hint)

    def pose_arguments(self, path: PolylinePath) -> tuple:
        """The arguments of :func:`departure_of_pose` before the plant state, for the run's
        reference path ``path`` (whose arc length gives the hint), so that a compiled caller
        (the co-simulation's per-sync columns) checks a pose without a call from Python."""
        return self._samples, self._spacing, self._window, self._lanes, self._body, path.s, path.route_s
