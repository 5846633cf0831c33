"""The lateral error model of the bicycle model, Rajamani (2012) Section 2.5, eq. (2.45).

State ``x = (e, e_dot, psi_e, psi_e_dot)``: lateral error of the centre of gravity [m] (left
positive), its rate [m/s], heading error yaw minus path heading [rad] and its rate
``r - vx rho`` [rad/s]; input the front road-wheel angle ``delta`` [rad]; disturbance the
desired yaw rate ``vx rho`` [rad/s]. ``Cf``, ``Cr`` are axle stiffnesses (Rajamani's
``2 C_alpha``), scaled by the model's friction ``mu``:

    x_dot = A(vx) x + B delta + E(vx) vx rho

On a constant curvature with ``delta = delta*`` (Tagne (7)) the equilibrium is
``x* = (0, 0, -beta*, 0)`` with ``beta*`` of Tagne (6) (Rajamani (3.15)).
"""

from __future__ import annotations

import numpy as np

from controllers.base import ControllerModel
from controllers.feedforward import MIN_SPEED

E, E_DOT, PSI_E, PSI_E_DOT = range(4)
STATE_SIZE = 4


def error_model(model: ControllerModel, vx: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, E) of Rajamani (2.45) at speed ``vx`` [m/s] (floored at ``MIN_SPEED``)."""
    v = model.vehicle
    vx = max(vx, MIN_SPEED)
    cf, cr = model.mu * v.Cf, model.mu * v.Cr
    m, iz, lf, lr = v.m, v.Iz, v.Lf, v.Lr
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -(cf + cr) / (m * vx), (cf + cr) / m, (cr * lr - cf * lf) / (m * vx)],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, -(cf * lf - cr * lr) / (iz * vx), (cf * lf - cr * lr) / iz, -(cf * lf**2 + cr * lr**2) / (iz * vx)],
    ])
    b = np.array([0.0, cf / m, 0.0, cf * lf / iz])
    e = np.array([0.0, -(cf * lf - cr * lr) / (m * vx) - vx, 0.0, -(cf * lf**2 + cr * lr**2) / (iz * vx)])
    return a, b, e

