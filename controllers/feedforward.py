"""Model-based terms shared by the paper's controllers (Tagne Section II).

Each term is written once as a numba-compiled law over the packed model vector
(:func:`pack_model`: ``m, Iz, Lf, Lr, Cf, Cr, mu``), so that the compiled inner loop and the
Python classes call the same function; the functions taking a
:class:`controllers.base.ControllerModel` wrap them. Speeds ``vx`` in m/s, curvatures ``rho``
in 1/m.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from controllers.base import ControllerModel

MIN_SPEED = 1.0
"""Speed floor of the model terms that divide by ``vx`` [m/s]."""

# Indices of the packed model vector.
Q_M, Q_IZ, Q_LF, Q_LR, Q_CF, Q_CR, Q_MU = range(7)


def pack_model(model: ControllerModel) -> np.ndarray:
    """The controller's model of the car as the float vector the laws read (indices Q_*)."""
    v = model.vehicle
    return np.array([v.m, v.Iz, v.Lf, v.Lr, v.Cf, v.Cr, model.mu])


@njit(cache=True)
def sideslip_law(q: np.ndarray, vx: float, rho: float) -> float:
    """beta* [rad] on a constant curvature, Tagne (6)."""
    L = q[Q_LF] + q[Q_LR]
    return (q[Q_LR] - q[Q_LF] * q[Q_M] * vx**2 / (q[Q_MU] * q[Q_CR] * L)) * rho


@njit(cache=True)
def steady_steer_law(q: np.ndarray, vx: float, rho: float) -> float:
    """delta* [rad] holding a constant curvature with zero error, Tagne (7), with the
    understeer gradient K_us = m (Lr Cr - Lf Cf) / (Cf Cr L)."""
    L = q[Q_LF] + q[Q_LR]
    understeer = q[Q_M] * (q[Q_LR] * q[Q_CR] - q[Q_LF] * q[Q_CF]) / (q[Q_CF] * q[Q_CR] * L)
    return (L + understeer / q[Q_MU] * vx**2) * rho


@njit(cache=True)
def input_gain_law(q: np.ndarray) -> float:
    """b = mu Cf / m [m/(s^2 rad)]: the design model's ``e_ddot = b (delta - cancellation_steer)``."""
    return q[Q_MU] * q[Q_CF] / q[Q_M]


@njit(cache=True)
def cancellation_law(q: np.ndarray, beta: float, r: float, vx: float, rho: float) -> float:
    """The steer that makes ``e_ddot = 0`` on the design model, Tagne (17) and (30) without the
    error terms: ``(Cf+Cr)/Cf beta + (Lf Cf - Lr Cr)/(Cf Vx) r + m Vx^2/(mu Cf) rho``."""
    Cf, Cr = q[Q_CF], q[Q_CR]
    vx = max(vx, MIN_SPEED)
    return ((Cf + Cr) / Cf * beta
            + (q[Q_LF] * Cf - q[Q_LR] * Cr) / (Cf * vx) * r
            + q[Q_M] * vx**2 / (q[Q_MU] * Cf) * rho)


def steady_state_sideslip(model: ControllerModel, vx: float, rho: float) -> float:
    """beta* [rad] on a constant curvature, Tagne (6)."""
    return sideslip_law(pack_model(model), vx, rho)


def steady_state_steer(model: ControllerModel, vx: float, rho: float) -> float:
    """delta* [rad] holding a constant curvature with zero error, Tagne (7)."""
    return steady_steer_law(pack_model(model), vx, rho)


def input_gain(model: ControllerModel) -> float:
    """b = mu Cf / m [m/(s^2 rad)] (:func:`input_gain_law`)."""
    return input_gain_law(pack_model(model))


def cancellation_steer(model: ControllerModel, beta: float, r: float, vx: float, rho: float) -> float:
    """:func:`cancellation_law` of ``model``."""
    return cancellation_law(pack_model(model), beta, r, vx, rho)
