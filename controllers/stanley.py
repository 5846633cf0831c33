"""Stanley path-tracking controller, a geometric baseline (Hoffmann, Tomlin, Montemerlo,
Thrun, "Autonomous automobile trajectory tracking for off-road driving", ACC 2007, eq. 8).

Not one of the paper's controllers: a widely used reference that needs no tyre model, so a
campaign can show what the model-based laws of Tagne et al. gain or lose against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.law import LawController
from controllers.feedforward import Q_LF, Q_LR

LAW_CODE = 3
"""Number of this law in the compiled inner loop (:mod:`controllers.compiled`)."""


@dataclass(frozen=True)
class StanleyGains:
    """k [1/s] on the front-axle cross-track error, k_soft [m/s] speed softening, k_yaw
    [s] damping on the yaw-rate error against ``vx * curvature``. Chosen, not taken from a
    source: k = 1, k_soft = 1, k_yaw = 0.1."""

    k: float = gain(1.0, "1/s", "gain on the front-axle cross-track error")
    k_soft: float = gain(1.0, "m/s", "speed added in the denominator (softening at low speed)")
    k_yaw: float = gain(0.1, "s", "damping on the yaw-rate error r - vx rho")

    def __post_init__(self) -> None:
        validate_gains("stanley", k=self.k, k_soft=self.k_soft, k_yaw=self.k_yaw)


@njit(cache=True)
def stanley_law(g: np.ndarray, q: np.ndarray, vx: float, r: float, e: float, psi_e: float, rho: float,
                diag: np.ndarray) -> float:
    """Gains ``g = (k, k_soft, k_yaw)``, model ``q`` (axle distances only); ``diag =
    (front_axle_error,)``; returns the steer [rad]."""
    e_front = e + q[Q_LF] * math.sin(psi_e)
    vx = max(vx, 0.0)
    diag[0] = e_front
    return (-psi_e - math.atan(g[0] * e_front / (g[1] + vx))
            - g[2] * (r - vx * rho)
            + (q[Q_LF] + q[Q_LR]) * rho)


class Stanley(LawController):
    """``delta = -psi_e - atan(k e_f / (k_soft + vx)) - k_yaw (r - vx rho) + L rho``.

    ``e_f = e + Lf sin(psi_e)`` is the lateral error of the front axle (Hoffmann et al. 2007
    measure it there), ``L rho`` the kinematic feed-forward of the path curvature; the only
    vehicle parameters used are the axle distances of the controller's model. The law is
    :func:`stanley_law`, which the compiled inner loop calls too.
    """

    diagnostic_names = ("front_axle_error",)
    uses_model = False  # only the axle distances, which no model error perturbs

    law_code = LAW_CODE

    def __init__(self, model: ControllerModel, gains: StanleyGains) -> None:
        super().__init__(model, gains, (gains.k, gains.k_soft, gains.k_yaw), 0)

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        m = measurement
        return self.command(stanley_law(self.law_gains, self.law_model, m.vx, m.yaw_rate, m.lateral_error,
                                        m.heading_error, reference.curvature, self.law_diagnostics))


NAME, CONTROLLER, GAINS = "stanley", Stanley, StanleyGains
