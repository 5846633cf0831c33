"""Steering actuator between the controller's command and the road wheels.

A first-order lag, then a rate limit, then an angle limit, discretised exactly for the lag
over one plant step. ``ActuatorParams.ideal()`` passes the command through unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from evaluator import defaults
from evaluator.errors import ConfigError
from evaluator.validation import is_finite_number, require_non_negative
from evaluator.vehicle.params import VehicleParams

DEFAULT_TIME_CONSTANT = defaults.ACTUATOR_TIME_CONSTANT
"""Assumed lag of the steering position loop [s] (its home is :data:`evaluator.defaults.ACTUATOR_TIME_CONSTANT`)."""


@dataclass(frozen=True)
class ActuatorParams:
    """time_constant [s] (0: none), rate_max [rad/s] and angle_max [rad] (inf: none)."""

    time_constant: float
    rate_max: float
    angle_max: float

    def __post_init__(self) -> None:
        require_non_negative("actuator", time_constant=self.time_constant)
        for field in ("rate_max", "angle_max"):
            value = getattr(self, field)
            if not (value == math.inf or (is_finite_number(value) and value > 0)):
                raise ConfigError(f"actuator: {field} must be a positive number or inf (no limit), got {value!r}")

    @classmethod
    def ideal(cls) -> "ActuatorParams":
        """No lag, no limits: the wheel angle equals the command."""
        return cls(time_constant=0.0, rate_max=math.inf, angle_max=math.inf)

    @classmethod
    def for_vehicle(cls, vehicle: VehicleParams, time_constant: float = DEFAULT_TIME_CONSTANT) -> "ActuatorParams":
        """The vehicle's own steering limits with a lag of ``time_constant`` [s]."""
        return cls(time_constant=time_constant, rate_max=vehicle.steer_rate_max, angle_max=vehicle.steer_max)


@njit(cache=True)
def actuator_step(delta: float, delta_cmd: float, dt: float, time_constant: float,
                  rate_max: float, angle_max: float) -> float:
    """Wheel angle [rad] after ``dt`` [s] from ``delta`` towards the held command ``delta_cmd``."""
    if time_constant > 0.0:
        target = delta + (delta_cmd - delta) * (1.0 - math.exp(-dt / time_constant))
    else:
        target = delta_cmd
    max_change = rate_max * dt
    change = min(max(target - delta, -max_change), max_change)
    return min(max(delta + change, -angle_max), angle_max)
