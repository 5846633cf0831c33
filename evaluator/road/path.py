"""The path frame: what every reference path offers and what it returns for a pose.

Conventions (docs/CONVENTIONS.md): ``s`` arc length [m]; lateral error positive to the LEFT of the path;
curvature positive for a LEFT turn [1/m]; heading error = vehicle yaw minus path heading,
wrapped to [-pi, pi) [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class PathPoint:
    """A pose seen from the path: the foot point at arc length ``s`` [m], with the path
    heading [rad] and curvature [1/m] there, and the pose's lateral and heading errors."""

    s: float
    lateral_error: float
    heading_error: float
    heading: float
    curvature: float


def lateral_error_rate(vx: float, vy: float, heading_error: float) -> float:
    """d(lateral error)/dt [m/s] of a point moving with body velocity (vx, vy):
    ``vx sin(dpsi) + vy cos(dpsi)`` (Frenet frame, exact for any curvature)."""
    return vx * math.sin(heading_error) + vy * math.cos(heading_error)


class ReferencePath(Protocol):
    """A reference path: analytic (straight, circle) or built from a SUMO route."""

    length: float

    def project(self, x: float, y: float, yaw: float, s_hint: float | None = None) -> PathPoint:
        """The pose (x, y, yaw) in the path frame; ``s_hint`` (the previous ``s``) keeps the
        projection local so ``s`` never jumps along a path that comes close to itself."""

    def pose_at(self, s: float, offset: float = 0.0) -> tuple[float, float, float]:
        """(x, y, heading) of the point ``offset`` [m] left of the path at arc length ``s``."""

    def curvature_at(self, s: float) -> float:
        """Curvature [1/m] at arc length ``s``."""
