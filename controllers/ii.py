"""Immersion and Invariance controller, Tagne Section IV, eq. (30)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.law import LawController
from controllers.feedforward import cancellation_law, input_gain_law

LAW_CODE = 1
"""Number of this law in the compiled inner loop (:mod:`controllers.compiled`)."""


@dataclass(frozen=True)
class IIGains:
    """lam [1/s] of the manifold z = e_dot + lam e (24); K1 [1/s], K2 [1/s^2] of the
    off-the-manifold dynamics (25). Defaults: the paper's (8, 2, 0.5)."""

    lam: float = gain(8.0, "1/s", "slope of the manifold z = e_dot + lam e (24)")
    K1: float = gain(2.0, "1/s", "proportional gain of the off-the-manifold dynamics (25)")
    K2: float = gain(0.5, "1/s^2", "integral gain of the off-the-manifold dynamics (25)")

    def __post_init__(self) -> None:
        validate_gains("ii", lam=self.lam, K1=self.K1, K2=self.K2)


@njit(cache=True)
def ii_law(g: np.ndarray, q: np.ndarray, state: np.ndarray, vx: float, r: float, beta: float, e: float,
           e_dot: float, rho: float, dt: float, diag: np.ndarray) -> float:
    """One step of (28)-(30): gains ``g = (lam, K1, K2)``, model ``q``, ``state =
    (integral of e,)`` updated in place, ``diag = (z, integral_e)``; returns the steer [rad]."""
    lam, K1, K2 = g[0], g[1], g[2]
    integral_e = state[0]
    wanted_e_ddot = -(K1 + lam) * e_dot - (K1 * lam + K2) * e - K2 * lam * integral_e  # (28)
    steer = wanted_e_ddot / input_gain_law(q) + cancellation_law(q, beta, r, vx, rho)  # (30)
    diag[0], diag[1] = e_dot + lam * e, integral_e
    state[0] = integral_e + e * dt
    return steer


class ImmersionInvariance(LawController):
    """Tagne (30): on the exact design model the error obeys (28),
    ``e_ddot = -(K1+lam) e_dot - (K1 lam + K2) e - K2 lam integral(e)``.

    The integral of ``e`` is the explicit state, updated by forward Euler after each command.
    The law is :func:`ii_law`, which the compiled inner loop calls too.
    """

    diagnostic_names = ("z", "integral_e")

    law_code = LAW_CODE

    def __init__(self, model: ControllerModel, gains: IIGains) -> None:
        super().__init__(model, gains, (gains.lam, gains.K1, gains.K2), 1)

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        m = measurement
        return self.command(ii_law(self.law_gains, self.law_model, self.law_state, m.vx, m.yaw_rate, m.beta,
                                   m.lateral_error, m.lateral_error_rate, reference.curvature, dt,
                                   self.law_diagnostics))


NAME, CONTROLLER, GAINS = "ii", ImmersionInvariance, IIGains
