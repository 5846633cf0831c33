"""Routh-Hurwitz of the I&I error polynomial and closed-loop poles on the design model.

The loops are closed on the continuous linear design model (4) at one speed and friction, with
ideal measurements and actuator (the controllers run at 100 Hz; the discretisation is ignored).
The plant's vehicle and friction and the controller's model of them are separate, as in a
campaign with a parameter error; the loop stays linear. The curvature only enters as an
exogenous input, so it does not move the poles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import control
import numpy as np

from controllers.base import ControllerModel
from controllers.feedforward import cancellation_steer, input_gain
from controllers.ii import IIGains
from controllers.pbc_pi import PBCGains
from controllers.smc import SMCGains
from evaluator.analysis.transfer import BETA, E, E_DOT, R, design_model
from evaluator.errors import ConfigError
from evaluator.validation import require_non_negative
from evaluator.vehicle.params import VehicleParams


PADE_ORDER = 3
"""Order of the Pade approximation of a loop delay; at 20 ms its phase is within 0.1 degree of
the delay's up to 100 rad/s (``tests/test_analysis.py`` checks the boundary gain against the
exact delay)."""
ROUTH_ZERO = 1e-12
"""Relative size below which a Routh first-column entry is taken as zero."""


@dataclass(frozen=True)
class RouthTable:
    """Routh array of a real polynomial (highest power first).

    ``rows`` holds the rows built; ``complete`` is False when a zero appeared in the first column
    (then a root lies on or to the right of the imaginary axis and the count is not read off).
    A first-column entry below ``ROUTH_ZERO`` times the largest entry of its row counts as zero:
    its sign would be rounding noise.
    """

    rows: tuple[tuple[float, ...], ...]
    complete: bool

    @property
    def first_column(self) -> tuple[float, ...]:
        return tuple(row[0] for row in self.rows)

    @property
    def rhp_roots(self) -> int | None:
        """Roots in the open right half-plane: sign changes of the first column (None if incomplete)."""
        if not self.complete:
            return None
        column = self.first_column
        return sum(1 for x, y in zip(column[:-1], column[1:]) if (x > 0) != (y > 0))

    @property
    def hurwitz(self) -> bool:
        """All roots in the open left half-plane."""
        return self.complete and self.rhp_roots == 0


def routh_table(coefficients: Sequence[float]) -> RouthTable:
    """The Routh array of ``coefficients[0] s^n + ... + coefficients[n]``."""
    coefficients = [float(c) for c in coefficients]
    if len(coefficients) < 2 or coefficients[0] == 0.0:
        raise ConfigError("Routh table: need a polynomial of degree >= 1 with a non-zero leading coefficient")
    width = (len(coefficients) + 1) // 2
    rows = [coefficients[0::2], coefficients[1::2]]
    rows = [row + [0.0] * (width - len(row)) for row in rows]
    for _ in range(len(coefficients) - 2):
        upper, lower = rows[-2], rows[-1]
        if _is_zero(lower):
            return RouthTable(tuple(tuple(row) for row in rows), complete=False)
        rows.append([(lower[0] * upper[j + 1] - upper[0] * lower[j + 1]) / lower[0] for j in range(width - 1)]
                    + [0.0])
    return RouthTable(tuple(tuple(row) for row in rows), complete=not _is_zero(rows[-1]))


def _is_zero(row: list[float]) -> bool:
    """Whether the row's first entry is zero relative to the row (or the row is all zeros)."""
    return abs(row[0]) <= ROUTH_ZERO * max(abs(x) for x in row)


def ii_error_polynomial(gains: IIGains) -> tuple[float, float, float, float]:
    """``s^3 + (K1+lam) s^2 + (K1 lam + K2) s + K2 lam`` of the I&I lateral error, Tagne (29)."""
    return (1.0, gains.K1 + gains.lam, gains.K1 * gains.lam + gains.K2, gains.K2 * gains.lam)


def _plant(plant: VehicleParams, plant_mu: float, vx: float) -> control.StateSpace:
    """The design model with the steer as input and the whole state as output."""
    model = design_model(plant, plant_mu, vx)
    return control.ss(model.A, model.B1.reshape(4, 1), np.eye(4), np.zeros((4, 1)))


def _sorted_poles(loop: control.StateSpace) -> np.ndarray:
    poles = loop.poles()
    return poles[np.lexsort((poles.imag, poles.real))]


def ii_loop_poles(plant: VehicleParams, plant_mu: float, vx: float, model: ControllerModel,
                  gains: IIGains) -> np.ndarray:
    """The five poles [1/s] of the I&I law (30) on the design model.

    States: the plant's ``(beta, r, e_dot, e)`` and the controller's ``integral(e)``. With the
    exact model they are the roots of (29) and the zeros of ``H0`` (the target dynamics of
    ``beta~, r~``, (20)-(23)); with a wrong model the cancellation is not exact and they move.
    """
    b = input_gain(model)
    steer_per_state = np.zeros(4)
    steer_per_state[BETA] = cancellation_steer(model, 1.0, 0.0, vx, 0.0)
    steer_per_state[R] = cancellation_steer(model, 0.0, 1.0, vx, 0.0)
    steer_per_state[E_DOT] = -(gains.K1 + gains.lam) / b
    steer_per_state[E] = -(gains.K1 * gains.lam + gains.K2) / b
    integrate_e = np.zeros((1, 4))
    integrate_e[0, E] = 1.0
    law = control.ss([[0.0]], integrate_e, [[-gains.K2 * gains.lam / b]], steer_per_state.reshape(1, 4))
    return _sorted_poles(control.feedback(_plant(plant, plant_mu, vx), law, sign=1))


def steer_path(plant: VehicleParams, plant_mu: float, vx: float, actuator_lag: float = 0.0,
               delay: float = 0.0) -> control.StateSpace:
    """The design model behind an optional first-order steering lag ``1/(actuator_lag s + 1)``
    [s] and a loop delay ``delay`` [s] (a Pade approximation of order :data:`PADE_ORDER`),
    input the steer command [rad], output the whole state ``(beta, r, e_dot, e)`` and the
    lag and delay states after it. In a single-input loop a sensing delay and an actuation
    delay give the same poles, so the delay sits at the input."""
    require_non_negative("PBC-PI loop", actuator_lag=actuator_lag, delay=delay)
    path = _plant(plant, plant_mu, vx)
    if actuator_lag > 0.0:
        path = control.series(control.ss(control.tf([1.0], [actuator_lag, 1.0])), path)
    if delay > 0.0:
        path = control.series(control.ss(control.tf(*control.pade(delay, PADE_ORDER))), path)
    return path


def pbc_pi_loop_matrix(plant: VehicleParams, plant_mu: float, vx: float, gains: PBCGains, ke: float = 1.0,
                       actuator_lag: float = 0.0, delay: float = 0.0) -> np.ndarray:
    """The closed-loop matrix of the PBC-PI law (55)-(58) with the gain schedule frozen at ``ke``.

    States: those of :func:`steer_path` and the controller's ``integral(z)``, last. With the
    path ``x_dot = A x + B u``, ``z = Cz x`` (``Cz`` picks ``e_dot + lam e``) and the PI
    ``u = -ke (kP z + kI integral(z))`` (55):

        [x; int z]_dot = [[A - ke kP B Cz, -ke kI B], [Cz, 0]] [x; int z]

    ``ke(e) = cosh(k0 e)`` has ``ke(0) = 1`` and ``ke'(0) = 0``, so ``ke = 1`` is the
    linearisation at ``e = 0``; other values give the frozen-gain loop (for instance
    ``gains.ke_max`` in a large error), not a linearisation. The controller's model of the car
    enters only the feed-forward ``delta*`` (7), which does not move the poles.
    """
    if not (isinstance(ke, (int, float)) and 1.0 <= ke <= gains.ke_max):
        raise ConfigError(f"PBC-PI poles: ke must be in [1, {gains.ke_max:.6g}], got {ke!r}")
    path = steer_path(plant, plant_mu, vx, actuator_lag, delay)
    A, B = np.asarray(path.A), np.asarray(path.B)
    z_of_state = np.asarray(path.C)[E_DOT] + gains.lam * np.asarray(path.C)[E]
    n = A.shape[0]
    loop = np.zeros((n + 1, n + 1))
    loop[:n, :n] = A - ke * gains.kP * B @ z_of_state[None, :]
    loop[:n, n] = -ke * gains.kI * B[:, 0]
    loop[n, :n] = z_of_state
    return loop


def pbc_pi_loop_poles(plant: VehicleParams, plant_mu: float, vx: float, gains: PBCGains,
                      ke: float = 1.0, actuator_lag: float = 0.0, delay: float = 0.0) -> np.ndarray:
    """The poles [1/s] of :func:`pbc_pi_loop_matrix`: five on the design model (no lag, no delay).

    ``Hz = H0 (s + lam)/s^2`` has a double pole at ``s = 0`` (``Re Hz(jw) -> -inf`` as
    ``w -> 0``), so it is not positive real and the passivity argument of Tagne Prop. 7 does
    not cover this loop: with the paper's gains it is unstable at ``ke = 1`` for both presets
    from 5 to 40 m/s and mu from 0.3 to 1.
    """
    poles = np.linalg.eigvals(pbc_pi_loop_matrix(plant, plant_mu, vx, gains, ke, actuator_lag, delay))
    return poles[np.lexsort((poles.imag, poles.real))]


@dataclass(frozen=True)
class SlidingModePoles:
    """Poles [1/s] of the SMC loop in sliding mode: ``surface = -lam`` (``e`` on ``s = 0``) and
    the two poles of the zero dynamics of ``beta~, r~``."""

    surface: float
    zero_dynamics: np.ndarray


def smc_sliding_poles(plant: VehicleParams, plant_mu: float, vx: float, gains: SMCGains) -> SlidingModePoles:
    """The linear part of the super-twisting SMC loop (10)-(18): its dynamics on ``s = 0``.

    The super-twisting law (15) is not linear and has no poles; its reaching phase is
    finite-time under the bounds (14), (16). On ``s = 0`` the error decays as ``e_dot = -lam e``
    and ``(beta~, r~)`` follow the plant under the steer that holds ``s_dot = 0``: ``delta_eq``
    (17) with an exact model. With a wrong model the super-twisting integral ``delta_2`` supplies
    the difference, so in ideal sliding these poles are the plant's, whatever the controller's
    model: ``-lam`` and the zeros of the plant's ``H0``.
    """
    model = design_model(plant, plant_mu, vx)
    slip_yaw = slice(BETA, R + 1)
    M = model.A[slip_yaw, slip_yaw]
    n = model.B1[slip_yaw]
    c = model.A[E_DOT, slip_yaw]  # e_ddot = c (beta, r) + a delta, Tagne (3)
    a = model.B1[E_DOT]
    zero_dynamics = np.linalg.eigvals(M - np.outer(n, c) / a)
    return SlidingModePoles(surface=-gains.lam, zero_dynamics=np.sort_complex(zero_dynamics))
