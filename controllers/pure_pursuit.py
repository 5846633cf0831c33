"""Pure pursuit, a geometric baseline (R. C. Coulter, "Implementation of the Pure Pursuit
Path Tracking Algorithm", CMU-RI-TR-92-01, Carnegie Mellon University, 1992).

The rear axle is steered onto the circular arc that is tangent to the vehicle's heading and
passes through the goal point, the path point one look-ahead distance ahead: with the goal
at (x, y) in the rear-axle frame and l^2 = x^2 + y^2 its curvature is ``gamma = 2 y / l^2``
(Coulter, section 2), and the kinematic bicycle steers it with ``delta = atan(L gamma)``.
The look-ahead grows with speed, ``max(lookahead_time vx, min_lookahead)``. The goal comes
from the preview (distance along the path from the foot point of the centre of gravity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from evaluator.errors import ConfigError


@dataclass(frozen=True)
class PurePursuitGains:
    """Look-ahead ``max(lookahead_time vx, min_lookahead)``. Chosen, not taken from a source."""

    lookahead_time: float = gain(0.2, "s", "look-ahead distance per unit of speed")
    min_lookahead: float = gain(3.0, "m", "shortest look-ahead distance")

    def __post_init__(self) -> None:
        validate_gains("pure_pursuit", lookahead_time=self.lookahead_time, min_lookahead=self.min_lookahead)
        if self.min_lookahead == 0:
            raise ConfigError("controller 'pure_pursuit': gain min_lookahead must be > 0")


@njit(cache=True)
def pure_pursuit_steer(x: float, y: float, rear_axle: float, wheelbase: float) -> float:
    """Steer [rad] towards the goal at (x, y) [m] in the body frame at the centre of gravity,
    the rear axle ``rear_axle`` [m] behind it: ``atan(L 2 y / l^2)``, Coulter (1992)."""
    xr = x + rear_axle
    return math.atan(wheelbase * 2.0 * y / (xr * xr + y * y))


class PurePursuit:
    """Coulter's pure pursuit on the preview point one look-ahead distance ahead."""

    diagnostic_names = ("lookahead",)
    uses_model = False  # only the axle distances, which no model error perturbs

    def __init__(self, model: ControllerModel, gains: PurePursuitGains) -> None:
        self.model = model
        self.gains = gains

    def preview_distances(self, speed: float) -> tuple[float]:
        """The one look-ahead distance [m] at the measured ``speed`` [m/s]."""
        return (max(self.gains.lookahead_time * speed, self.gains.min_lookahead),)

    def reset(self) -> None:
        """No internal state."""

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        goal = reference.preview
        vehicle = self.model.vehicle
        steer = pure_pursuit_steer(goal.x[0], goal.y[0], vehicle.Lr, vehicle.wheelbase)
        return SteeringCommand(steer, {"lookahead": float(goal.distance[0])})


NAME, CONTROLLER, GAINS = "pure_pursuit", PurePursuit, PurePursuitGains
