"""LQR state feedback on the lateral error model with curvature feed-forward (Rajamani,
"Vehicle Dynamics and Control", 2nd ed., 2012, Sections 3.2-3.3).

``delta = delta* - K(vx) (x - x*)``: Rajamani's ``delta = -K x + delta_ff`` (3.12) written with
the equilibrium of :mod:`controllers.error_model` (``x* = (0, 0, -beta*, 0)``, ``delta*`` of
Tagne (7)), since ``delta_ff = delta* - k3 beta*``; on the design model the steady state on a
circle is then ``e = 0``, ``psi_e = -beta*`` (3.15). ``K(vx)`` minimises
``integral(x' Q x + R delta^2) dt`` for the model at speed ``vx`` (the continuous Riccati solution, scipy.linalg),
computed once per model and weights on :data:`SPEED_GRID` and interpolated linearly in speed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.error_model import error_model
from controllers.feedforward import sideslip_law, steady_steer_law
from controllers.law import LawController
from evaluator.errors import ConfigError

LAW_CODE = 4
"""Number of this law in the compiled inner loop (:mod:`controllers.compiled`)."""
SPEED_GRID = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 13.0, 16.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 60.0])
"""Speeds [m/s] where the gains are computed (below and above: the end values); denser at
low speed, where the gains change fastest."""


@dataclass(frozen=True)
class LQRGains:
    """Weights of the quadratic cost, Bryson's rule (1 / largest acceptable value squared):
    0.1 m of lateral error, 0.5 m/s of its rate, 0.05 rad of heading error, 0.5 rad/s of its
    rate and 0.05 rad of steering deviation from delta*. Chosen, not taken from a source."""

    q_e: float = gain(100.0, "1/m^2", "weight on the lateral error e")
    q_e_dot: float = gain(4.0, "s^2/m^2", "weight on the lateral error rate e_dot")
    q_psi: float = gain(400.0, "1/rad^2", "weight on the heading error psi_e (from its equilibrium -beta*)")
    q_psi_dot: float = gain(4.0, "s^2/rad^2", "weight on the heading error rate r - vx rho")
    r_steer: float = gain(400.0, "1/rad^2", "weight on the steer deviation delta - delta*")

    def __post_init__(self) -> None:
        validate_weights("lqr", self)

    def weights(self) -> tuple[np.ndarray, float]:
        """(Q, R) of the cost."""
        return np.diag([self.q_e, self.q_e_dot, self.q_psi, self.q_psi_dot]), self.r_steer


def validate_weights(owner: str, gains: LQRGains) -> None:
    """ConfigError naming controller ``owner`` unless the weights are finite, >= 0 and
    ``r_steer`` > 0."""
    validate_gains(owner, q_e=gains.q_e, q_e_dot=gains.q_e_dot, q_psi=gains.q_psi, q_psi_dot=gains.q_psi_dot,
                   r_steer=gains.r_steer)
    if gains.r_steer == 0:
        raise ConfigError(f"controller {owner!r}: gain r_steer must be > 0")


@functools.lru_cache(maxsize=32)
def gain_schedule(model: ControllerModel, gains: LQRGains) -> np.ndarray:
    """K [rad/m, rad s/m, rad/rad, rad s/rad] at each speed of :data:`SPEED_GRID`, shape (n, 4):
    ``K = R^-1 B^T P`` with ``P`` the stabilising solution of the continuous algebraic Riccati
    equation ``A^T P + P A - P B R^-1 B^T P + Q = 0`` (scipy.linalg, which numba has loaded
    already; python-control's ``lqr``, which tests/test_baselines.py compares, imports
    scipy.signal and matplotlib: 1 s of a process's start-up)."""
    from scipy.linalg import solve_continuous_are

    q, r = gains.weights()
    rows = []
    for vx in SPEED_GRID:
        a, b, _ = error_model(model, vx)
        p = solve_continuous_are(a, b.reshape(4, 1), q, np.array([[r]]))
        rows.append(b @ p / r)
    table = np.array(rows)
    table.flags.writeable = False
    return table


@njit(cache=True)
def lqr_law(speeds: np.ndarray, table: np.ndarray, q: np.ndarray, vx: float, r: float, e: float, e_dot: float,
            psi_e: float, rho: float, diag: np.ndarray) -> float:
    """``delta* - K(vx) (x - x*)`` [rad]: K interpolated linearly in ``vx`` [m/s] between the
    rows of ``table`` at ``speeds`` (clamped at the ends); ``q`` the packed model
    (:func:`controllers.feedforward.pack_model`); measurement r [rad/s], e [m], e_dot [m/s],
    psi_e [rad]; curvature rho [1/m]. Writes delta* and psi_e* into ``diag``."""
    n = speeds.shape[0]
    if vx <= speeds[0]:
        i, u = 0, 0.0
    elif vx >= speeds[n - 1]:
        i, u = n - 2, 1.0
    else:
        i = 0
        while speeds[i + 1] < vx:
            i += 1
        u = (vx - speeds[i]) / (speeds[i + 1] - speeds[i])
    delta_ss = steady_steer_law(q, vx, rho)  # Tagne (7)
    psi_e_ss = -sideslip_law(q, vx, rho)  # Rajamani (3.15), Tagne (6)
    diag[0] = delta_ss
    diag[1] = psi_e_ss
    error = (e, e_dot, psi_e - psi_e_ss, r - vx * rho)
    feedback = 0.0
    for j in range(4):  # K (x - x*) with K's row interpolated in place (no temporary arrays)
        feedback += (table[i, j] + u * (table[i + 1, j] - table[i, j])) * error[j]
    return delta_ss - feedback


@njit(cache=True)
def packed_lqr_law(g: np.ndarray, q: np.ndarray, vx: float, r: float, e: float, e_dot: float, psi_e: float,
                   rho: float, diag: np.ndarray) -> float:
    """:func:`lqr_law` with the speed grid and the gain table packed into ``g``:
    ``(n, speeds[n], table[n, 4] row by row)``, the form the compiled inner loop passes."""
    n = int(g[0])
    return lqr_law(g[1:1 + n], g[1 + n:1 + 5 * n].reshape((n, 4)), q, vx, r, e, e_dot, psi_e, rho, diag)


class LQR(LawController):
    """LQR on the lateral error model, scheduled over speed, with curvature feed-forward. The
    law is :func:`packed_lqr_law`, which the compiled inner loop calls too."""

    diagnostic_names = ("delta_ss", "psi_e_ss")
    law_code = LAW_CODE

    def __init__(self, model: ControllerModel, gains: LQRGains) -> None:
        table = gain_schedule(model, gains)
        super().__init__(model, gains, np.concatenate(([len(SPEED_GRID)], SPEED_GRID, table.ravel())), 0)

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        m = measurement
        return self.command(packed_lqr_law(self.law_gains, self.law_model, m.vx, m.yaw_rate, m.lateral_error,
                                           m.lateral_error_rate, m.heading_error, reference.curvature,
                                           self.law_diagnostics))


NAME, CONTROLLER, GAINS = "lqr", LQR, LQRGains
