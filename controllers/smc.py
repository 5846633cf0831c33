"""Super-twisting sliding-mode controller, Tagne Section III, eqs. (10)-(18)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.law import LawController
from controllers.feedforward import cancellation_law, input_gain_law

LAW_CODE = 0
"""Number of this law in the compiled inner loop (:mod:`controllers.compiled`)."""


@dataclass(frozen=True)
class SMCGains:
    """lam [1/s] of the sliding surface (10); alpha1 [rad s^-1/2 m^-1/2], alpha2 [rad/m] of the
    super-twisting law (15). Defaults: the paper's (lambda = 8, alpha1 = alpha2 = 0.008)."""

    lam: float = gain(8.0, "1/s", "slope of the sliding surface s = e_dot + lam e (10)")
    alpha1: float = gain(0.008, "rad s^-1/2 m^-1/2", "super-twisting proportional term on sqrt|s| (15)")
    alpha2: float = gain(0.008, "rad/m", "super-twisting integral term on sign(s) (15)")

    def __post_init__(self) -> None:
        validate_gains("smc", lam=self.lam, alpha1=self.alpha1, alpha2=self.alpha2)


@njit(cache=True)
def smc_law(g: np.ndarray, q: np.ndarray, state: np.ndarray, vx: float, r: float, beta: float, e: float,
            e_dot: float, rho: float, dt: float, diag: np.ndarray) -> float:
    """One step of (10)-(18): gains ``g = (lam, alpha1, alpha2)``, model ``q``
    (:func:`controllers.feedforward.pack_model`), ``state = (delta_2,)`` updated in place,
    ``diag = (s, delta_st, delta_eq)`` written; returns the steer command [rad]."""
    lam = g[0]
    s = e_dot + lam * e  # (10)
    sign_s = math.copysign(1.0, s) if s != 0.0 else 0.0
    delta_st = -g[1] * math.sqrt(abs(s)) * sign_s + state[0]  # (15)
    delta_eq = cancellation_law(q, beta, r, vx, rho) - lam * e_dot / input_gain_law(q)  # (17)
    state[0] -= g[2] * sign_s * dt
    diag[0], diag[1], diag[2] = s, delta_st, delta_eq
    return delta_st + delta_eq


class SuperTwistingSMC(LawController):
    """delta = delta_ST + delta_eq, Tagne (18).

    ``s = e_dot + lam e`` (10); ``delta_1 = -alpha1 sqrt|s| sign s``, ``d delta_2/dt =
    -alpha2 sign s`` (15), integrated by forward Euler at the controller rate; ``delta_eq``
    (17) cancels the design model so that ``s_dot = (mu Cf/m) delta_ST``. The law is
    :func:`smc_law`, which the compiled inner loop calls too.
    """

    diagnostic_names = ("s", "delta_st", "delta_eq")

    law_code = LAW_CODE

    def __init__(self, model: ControllerModel, gains: SMCGains) -> None:
        super().__init__(model, gains, (gains.lam, gains.alpha1, gains.alpha2), 1)

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        m = measurement
        return self.command(smc_law(self.law_gains, self.law_model, self.law_state, m.vx, m.yaw_rate, m.beta,
                                    m.lateral_error, m.lateral_error_rate, reference.curvature, dt,
                                    self.law_diagnostics))


NAME, CONTROLLER, GAINS = "smc", SuperTwistingSMC, SMCGains
