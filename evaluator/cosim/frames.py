"""The one adapter between SUMO's conventions and the model's.

SUMO places a vehicle by its **front bumper centre** and measures angles in compass degrees
(0 = north, clockwise); the model uses the centre of gravity and the yaw in radians
counter-clockwise from east.
"""

from __future__ import annotations

import math

from numba import njit


def yaw_to_sumo_angle(yaw: float) -> float:
    """Compass degrees [0, 360) of a yaw [rad]."""
    return (90.0 - math.degrees(yaw)) % 360.0


def sumo_angle_to_yaw(angle: float) -> float:
    """Yaw [rad] of a compass angle [deg] (inverse of :func:`yaw_to_sumo_angle`, modulo 2 pi)."""
    return math.radians(90.0 - angle)


@njit(cache=True)
def cg_to_front_bumper(x: float, y: float, yaw: float, distance: float) -> tuple[float, float]:
    """Front bumper centre [m] of a vehicle whose centre of gravity is at (x, y) [m]
    (numba-compiled: the co-simulation loop's per-sync columns call it too)."""
    return x + distance * math.cos(yaw), y + distance * math.sin(yaw)
