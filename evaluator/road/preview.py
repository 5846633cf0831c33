"""Preview: the path ahead of the vehicle, seen from the pose the controller's sensing gives.

Uses only the public methods of a :class:`evaluator.road.path.ReferencePath` (``pose_at``,
``curvature_at``). The sensed pose is the point ``lateral_error`` [m] left of the path at the
foot point ``s`` [m] with yaw ``path heading(s) + heading_error`` [rad], where the errors are
the controller's measured (or estimated) ones: lateral and heading noise, bias and delay then
move the previewed points exactly as they move the measurement. For a preview distance ``d``
the path point at ``s + d`` (beyond the path's ends: its straight continuation) is written in
the sensed body frame (x forward, y left, origin at the centre of gravity):

    x = cos(yaw) (px - xs) + sin(yaw) (py - ys),    y = -sin(yaw) (px - xs) + cos(yaw) (py - ys)

On a straight road this is ``x = d cos(psi) - e sin(psi)``, ``y = -d sin(psi) - e cos(psi)``,
heading ``-psi`` (``e`` the lateral error, ``psi`` the heading error).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from controllers.base import Preview, PreviewDistances
from evaluator.errors import ConfigError
from evaluator.road.path import ReferencePath, wrap_angle


def preview(path: ReferencePath, s: float, lateral_error: float, heading_error: float,
            distances: Sequence[float] | np.ndarray, target_speed: Callable[[float], float]) -> Preview:
    """The points ``distances`` [m] ahead of the foot point ``s`` [m], seen from the pose with
    ``lateral_error`` [m] and ``heading_error`` [rad] (see the module docstring);
    ``target_speed(s)`` [m/s] is the speed profile's target at arc length ``s``."""
    d = np.asarray(distances, dtype=float)
    xs, ys, path_heading = path.pose_at(s, lateral_error)
    yaw = path_heading + heading_error
    c, sn = math.cos(yaw), math.sin(yaw)
    points = []
    for distance in d.tolist():
        ahead = s + distance
        px, py, ph = path.pose_at(ahead)
        dx, dy = px - xs, py - ys
        points.append((c * dx + sn * dy, -sn * dx + c * dy, wrap_angle(ph - yaw), path.curvature_at(ahead),
                       target_speed(ahead)))
    x, y, heading, curvature, speed = np.array(points, dtype=float).reshape(-1, 5).T.copy()
    return Preview(d, x, y, heading, curvature, speed)


def resolve_distances(controller: str, declared: PreviewDistances, speed: float) -> np.ndarray:
    """The distances [m] a controller declared (a tuple, or a function of the measured
    ``speed`` [m/s]) as an array; ConfigError naming the controller unless they are finite and
    >= 0."""
    values = declared(speed) if callable(declared) else declared
    if type(values) is tuple and all(type(value) is float and 0.0 <= value < math.inf for value in values):
        return np.array(values)  # the common case, without the checks below
    try:
        d = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"controller {controller!r}: preview_distances must be numbers [m], got {values!r}") from None
    if not np.isfinite(d).all() or (d < 0.0).any():
        raise ConfigError(f"controller {controller!r}: preview_distances must be finite and >= 0 [m], got {values!r}")
    return d
