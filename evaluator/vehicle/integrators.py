"""Fixed-step integration of plant and steering actuator (numba-compiled).

Over one call the steering command and friction are held, the longitudinal speed ramps as
``vx0 + ax t``. Each plant step first moves the wheel angle with the actuator, then takes one
classical RK4 step of the plant with that wheel angle held (zero-order hold at the plant rate).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from evaluator.vehicle.actuator import actuator_step
from evaluator.vehicle.plants import STATE_SIZE, axle_loads, held_rates, inverse_speed, lateral_acceleration


SMALL_ROTATION = 0.02
"""Largest |angle| [rad] that :func:`rotated` turns by its Taylor series (whose first omitted
terms, angle^8 / 8! and angle^9 / 9!, are then below 1e-18); a plant step turns the body by
h r, 1e-3 at 1 kHz and 1 rad/s."""


@njit(cache=True)
def rotated(c: float, s: float, angle: float) -> tuple[float, float]:
    """``(cos(psi + angle), sin(psi + angle))`` from ``c`` = cos(psi) and ``s`` = sin(psi) by
    the angle-sum identities, cos and sin of a small ``angle`` [rad] by their Taylor series to
    the angle^6 and angle^7 terms (exact to double rounding), of a larger one by libm."""
    if abs(angle) <= SMALL_ROTATION:
        a2 = angle * angle
        ca = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0)))
        sa = angle * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 * (1.0 / 5040.0))))
    else:
        ca, sa = math.cos(angle), math.sin(angle)
    return c * ca - s * sa, s * ca + c * sa


@njit(cache=True)
def rk4_step(model: int, x: np.ndarray, delta: float, vx: float, ax: float, mu: float,
             p: np.ndarray, h: float) -> None:
    """One classical Runge-Kutta step of length ``h`` [s], in place on ``x`` (no allocation:
    the stages are tuples of :func:`evaluator.vehicle.plants.held_rates`, which share the
    cosine of the held wheel angle, the axle loads and the reciprocals of the three speeds;
    the stages' yaws are the step's first turned by :func:`rotated`, one cos and one sin a
    step instead of four)."""
    x0, x1, x2, x3, x4 = x[0], x[1], x[2], x[3], x[4]
    vx_mid, vx_end = vx + 0.5 * h * ax, vx + h * ax
    inv_vx, inv_mid, inv_end = inverse_speed(vx), inverse_speed(vx_mid), inverse_speed(vx_end)
    cos_delta = math.cos(delta)
    Fzf, Fzr = axle_loads(ax, p)
    c, s = math.cos(x2), math.sin(x2)
    k1 = held_rates(model, c, s, x3, x4, delta, cos_delta, vx, inv_vx, mu, Fzf, Fzr, p)
    c2, s2 = rotated(c, s, 0.5 * h * k1[2])
    k2 = held_rates(model, c2, s2, x3 + 0.5 * h * k1[3], x4 + 0.5 * h * k1[4], delta, cos_delta, vx_mid, inv_mid, mu,
                    Fzf, Fzr, p)
    c3, s3 = rotated(c, s, 0.5 * h * k2[2])
    k3 = held_rates(model, c3, s3, x3 + 0.5 * h * k2[3], x4 + 0.5 * h * k2[4], delta, cos_delta, vx_mid, inv_mid, mu,
                    Fzf, Fzr, p)
    c4, s4 = rotated(c, s, h * k3[2])
    k4 = held_rates(model, c4, s4, x3 + h * k3[3], x4 + h * k3[4], delta, cos_delta, vx_end, inv_end, mu, Fzf, Fzr, p)
    x[0] = x0 + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
    x[1] = x1 + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    x[2] = x2 + h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
    x[3] = x3 + h / 6.0 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
    x[4] = x4 + h / 6.0 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])


@njit(cache=True)
def advance(model: int, x: np.ndarray, delta: float, delta_cmd: float, vx0: float, ax: float,
            mu: float, p: np.ndarray, time_constant: float, rate_max: float, angle_max: float,
            h: float, n_steps: int) -> tuple[float, float]:
    """Integrate ``n_steps`` plant steps of ``h`` [s] in place on ``x``; return the wheel
    angle and the lateral acceleration at the end [m/s^2] (``lateral_acceleration``), or a
    nan angle once the state is no longer finite (a diverged run)."""
    for k in range(n_steps):
        delta = actuator_step(delta, delta_cmd, h, time_constant, rate_max, angle_max)
        rk4_step(model, x, delta, vx0 + k * h * ax, ax, mu, p, h)
    for i in range(STATE_SIZE):
        if not np.isfinite(x[i]):
            return np.nan, np.nan
    return delta, lateral_acceleration(model, x, delta, vx0 + n_steps * h * ax, ax, mu, p)
