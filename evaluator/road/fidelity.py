"""How faithfully a reference path follows the lane points it was built from.

- :func:`polyline_distance`: the distance of every path sample from the lane polyline (its
  chords included) and of every lane point from the path.
- :func:`corners`: the corners of the path (where |curvature| exceeds CORNER_CURVATURE over
  a turn of at least MIN_CORNER_TURN),
  each with the path's smallest radius and the radius of a circle fitted to the lane points
  around its apex (Kasa's algebraic fit: least squares on x^2 + y^2 + D x + E y + F = 0).
  A path radius above the fitted one means the smoothing flattened the corner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from typing import Protocol

import numpy as np

from evaluator.road.path import PathPoint

CORNER_CURVATURE = 5e-4
"""A corner is where |curvature| exceeds this [1/m] (radius below 2 km)."""
MIN_CORNER_TURN = math.radians(5.0)
"""A corner turns the path by at least this [rad]."""
APEX_SHARE = 0.8
"""The circle is fitted to the lane points where |curvature| is at least this share of the corner's peak."""
MIN_FIT_POINTS = 3


class SampledPath(Protocol):
    """What these checks read of a reference path (a
    :class:`~evaluator.road.reference_path.PolylinePath`): its samples' arc length ``s``,
    ``x``, ``y`` [m], (unwrapped) ``heading`` [rad] and ``curvature`` [1/m] every ``spacing``
    [m], and its projection."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    spacing: float

    def project(self, x: float, y: float, yaw: float, s_hint: float | None = None) -> PathPoint:
        """The pose in the path frame."""


@dataclass(frozen=True)
class PolylineDistance:
    """``path_max`` [m]: the largest distance of a path sample from the lane polyline, at
    path arc length ``path_at`` [m]; ``points_max`` [m]: the largest distance of a lane point
    from the path, at ``points_at`` [m]."""

    path_max: float
    path_at: float
    points_max: float
    points_at: float


@dataclass(frozen=True)
class Corner:
    """One corner: path arc lengths ``start``, ``apex``, ``end`` [m], ``direction`` +1 left /
    -1 right, the path's smallest radius ``radius`` [m] and the radius of the circle fitted to
    the lane points around the apex ``fit_radius`` [m] (nan: fewer than three points)."""

    start: float
    apex: float
    end: float
    direction: int
    radius: float
    fit_radius: float

    @property
    def conservative_radius(self) -> float:
        """The smaller of the two radii [m]."""
        return self.radius if math.isnan(self.fit_radius) else min(self.radius, self.fit_radius)


def _segment_distance(px: np.ndarray, py: np.ndarray, points: np.ndarray, segment: np.ndarray) -> np.ndarray:
    a, b = points[segment], points[segment + 1]
    ab = b - a
    length2 = np.maximum((ab ** 2).sum(axis=1), 1e-12)
    u = np.clip(((px - a[:, 0]) * ab[:, 0] + (py - a[:, 1]) * ab[:, 1]) / length2, 0.0, 1.0)
    return np.hypot(px - a[:, 0] - u * ab[:, 0], py - a[:, 1] - u * ab[:, 1])


def point_distances(path: SampledPath, points: np.ndarray) -> np.ndarray:
    """Distance [m] of every lane point from ``path`` along the path's normal at the point's
    route arc length (where a path built from these points has the point's foot)."""
    points = np.asarray(points, dtype=float)
    nodes = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    heading = np.interp(nodes, path.s, path.heading)
    return np.abs((points[:, 1] - np.interp(nodes, path.s, path.y)) * np.cos(heading)
                  - (points[:, 0] - np.interp(nodes, path.s, path.x)) * np.sin(heading))


def polyline_distance(path: SampledPath, points: np.ndarray) -> PolylineDistance:
    """The distances between ``path`` and the lane polyline ``points`` ((x, y) [m]) it was
    built from (route arc length = path arc length: no lateral offset)."""
    points = np.asarray(points, dtype=float)
    nodes = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    last = len(points) - 2
    home = np.clip(np.searchsorted(nodes, path.s, side="right") - 1, 0, last)
    to_polyline = np.min([_segment_distance(path.x, path.y, points, np.clip(home + k, 0, last)) for k in (-1, 0, 1)],
                         axis=0)
    to_path = np.array([abs(path.project(x, y, 0.0, s).lateral_error) for (x, y), s in zip(points, nodes)])
    worst_sample, worst_point = int(np.argmax(to_polyline)), int(np.argmax(to_path))
    return PolylineDistance(path_max=float(to_polyline[worst_sample]), path_at=float(path.s[worst_sample]),
                            points_max=float(to_path[worst_point]), points_at=float(nodes[worst_point]))


def fit_circle_radius(points: np.ndarray) -> float:
    """Radius [m] of the least-squares circle through ``points`` (Kasa); inf on a line."""
    x, y = points[:, 0] - points[:, 0].mean(), points[:, 1] - points[:, 1].mean()
    matrix = np.column_stack((x, y, np.ones_like(x)))
    (d, e, f), _, rank, _ = np.linalg.lstsq(matrix, -(x * x + y * y), rcond=None)
    if rank < 3:
        return math.inf
    radius2 = 0.25 * (d * d + e * e) - f
    return math.sqrt(radius2) if radius2 > 0 and math.isfinite(radius2) else math.inf


def corners(path: SampledPath, points: np.ndarray) -> list[Corner]:
    """The corners of ``path`` and circle fits on the lane ``points`` ((x, y) [m]) it was
    built from (see the module docstring)."""
    points = np.asarray(points, dtype=float)
    nodes = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    kappa = path.curvature
    sign = np.where(kappa > CORNER_CURVATURE, 1, np.where(kappa < -CORNER_CURVATURE, -1, 0))
    found = []
    i = 0
    while i < len(sign):
        if sign[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < len(sign) and sign[j + 1] == sign[i]:
            j += 1
        part = np.abs(kappa[i:j + 1])
        if part.sum() * path.spacing < MIN_CORNER_TURN:
            i = j + 1
            continue
        apex = i + int(np.argmax(part))
        core = np.nonzero(part >= APEX_SHARE * part.max())[0] + i
        near = np.nonzero((nodes >= path.s[core[0]]) & (nodes <= path.s[core[-1]]))[0]
        if len(near) < MIN_FIT_POINTS:
            near = np.sort(np.argsort(np.abs(nodes - path.s[apex]))[:MIN_FIT_POINTS])
        fit = fit_circle_radius(points[near]) if len(near) >= MIN_FIT_POINTS else math.nan
        found.append(Corner(start=float(path.s[i]), apex=float(path.s[apex]), end=float(path.s[j]),
                            direction=int(sign[i]), radius=float(1.0 / part.max()), fit_radius=fit))
        i = j + 1
    return found
