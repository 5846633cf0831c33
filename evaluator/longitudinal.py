"""Friction-limited longitudinal acceleration: the tyres' grip shared with the lateral force.

The ego's longitudinal motion is prescribed (the speed follower, the traffic-aware IDM
braking), but the tyres cannot give more than ``mu g`` of horizontal acceleration in all.
The friction circle (Wong, *Theory of Ground Vehicles*, 4th ed. 2008, Section 1.4.4;
Rajamani 2012, Section 13.6) bounds the combined acceleration,

    ax^2 + ay^2 <= (mu g)^2,

and the lateral acceleration the plant produces has priority (the car keeps steering): the
longitudinal demand is capped at the remainder ``sqrt((mu g)^2 - ay^2)``, zero when the
lateral acceleration alone reaches the limit. A plain function of floats, compiled with numba
so that a compiled loop calls the same law as the Python one.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def friction_limited_acceleration(ax: float, ay: float, mu: float, gravity: float) -> float:
    """The longitudinal acceleration [m/s^2] demand ``ax`` capped to the friction circle
    left by the lateral acceleration ``ay`` [m/s^2] on friction ``mu`` [-] with ``gravity``
    [m/s^2]: ``sign(ax) min(|ax|, sqrt(max((mu g)^2 - ay^2, 0)))``. A nan ``ay`` (a diverged
    state) leaves no grip and gives 0."""
    limit = mu * gravity
    remainder = limit * limit - ay * ay
    available = math.sqrt(remainder) if remainder > 0.0 else 0.0
    if ax > available:
        return available
    if ax < -available:
        return -available
    return ax
