"""Passivity-based PI controller, Tagne Section V, eqs. (55)-(58)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.law import LawController
from controllers.feedforward import steady_steer_law
from evaluator.errors import ConfigError

LAW_CODE = 2
"""Number of this law in the compiled inner loop (:mod:`controllers.compiled`)."""


@dataclass(frozen=True)
class PBCGains:
    """lam [1/s] of z = e_dot + lam e; kP [rad s/m], kI [rad/m] of the PI on z (55); k0 [1/m]
    and emax [m] of the gain schedule ke (56)-(57). Defaults: the paper's
    (8, 0.015, 0.015, 12, 0.25)."""

    lam: float = gain(8.0, "1/s", "slope of z = e_dot + lam e")
    kP: float = gain(0.015, "rad s/m", "proportional gain of the PI on z (55)")
    kI: float = gain(0.015, "rad/m", "integral gain of the PI on z (55)")
    k0: float = gain(12.0, "1/m", "growth of the gain schedule ke = cosh(k0 e_sat) (56)")
    emax: float = gain(0.25, "m", "lateral error where the gain schedule saturates (57)")

    def __post_init__(self) -> None:
        validate_gains("pbc_pi", lam=self.lam, kP=self.kP, kI=self.kI, k0=self.k0, emax=self.emax)
        if self.emax == 0:
            raise ConfigError("controller 'pbc_pi': gain emax must be > 0")

    @property
    def ke_max(self) -> float:
        """cosh(k0 emax): the gain factor at saturation (about 10.07 with the defaults)."""
        return math.cosh(self.k0 * self.emax)


@njit(cache=True)
def pbc_pi_law(g: np.ndarray, q: np.ndarray, state: np.ndarray, vx: float, e: float, e_dot: float,
               rho: float, dt: float, diag: np.ndarray) -> float:
    """One step of (55)-(58): gains ``g = (lam, kP, kI, k0, emax)``, model ``q``, ``state =
    (integral of z,)`` updated in place, ``diag = (z, ke, integral_z)``; returns the steer [rad]."""
    lam, kP, kI, k0, emax = g[0], g[1], g[2], g[3], g[4]
    integral_z = state[0]
    z = e_dot + lam * e
    ke = math.cosh(k0 * min(max(e, -emax), emax))  # (56)-(57)
    delta_tilde = -(kI * integral_z + kP * z) * ke  # (55)
    steer = delta_tilde + steady_steer_law(q, vx, rho)  # (58)
    diag[0], diag[1], diag[2] = z, ke, integral_z
    state[0] = integral_z + z * dt
    return steer


class PassivityPI(LawController):
    """``delta = -(kI integral(z) + kP z) ke(e) + delta*``, Tagne (55)-(58);
    ``ke(e) = cosh(k0 clip(e, -emax, emax))``; only ``delta*`` (7) uses the model of the car.
    The law is :func:`pbc_pi_law`, which the compiled inner loop calls too."""

    diagnostic_names = ("z", "ke", "integral_z")

    law_code = LAW_CODE

    def __init__(self, model: ControllerModel, gains: PBCGains) -> None:
        super().__init__(model, gains, (gains.lam, gains.kP, gains.kI, gains.k0, gains.emax), 1)

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        m = measurement
        return self.command(pbc_pi_law(self.law_gains, self.law_model, self.law_state, m.vx, m.lateral_error,
                                       m.lateral_error_rate, reference.curvature, dt, self.law_diagnostics))


NAME, CONTROLLER, GAINS = "pbc_pi", PassivityPI, PBCGains

MARGIN_GAINS = {"lam": 0.5, "kP": 0.34, "kI": 0.34}
"""Gain overrides of the shipped variant ``pbc_pi_margin`` (``campaigns/paper_comparison.yaml``,
``campaigns/friction_speed.yaml``), chosen by :func:`evaluator.analysis.pbc_gain.margin_gains`
for the sedan on a dry road over 5-30 m/s (paper_circuit's speeds) with the default 0.05 s
steering lag and the 20 ms sensing delay: a gain margin of 2 on both sides at every speed is
reached by no ``lam`` from 8 down to 1 and, at ``lam = 0.5``, by ``kP = kI`` in 0.336-0.351;
0.34 rounds into it. The schedule ``k0``, ``emax`` stays the paper's."""
