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


@njit(cache=True)
def rk4_step(model: int, x: np.ndarray, delta: float, vx: float, ax: float, mu: float,
             p: np.ndarray, h: float) -> None:
    """One classical Runge-Kutta step of length ``h`` [s], in place on ``x`` (no allocation:
    the stages are tuples of :func:`evaluator.vehicle.plants.held_rates`, which share the
    cosine of the held wheel angle, the axle loads and the reciprocals of the three speeds)."""
    x0, x1, x2, x3, x4 = x[0], x[1], x[2], x[3], x[4]
    vx_mid, vx_end = vx + 0.5 * h * ax, vx + h * ax
    inv_vx, inv_mid, inv_end = inverse_speed(vx), inverse_speed(vx_mid), inverse_speed(vx_end)
    cos_delta = math.cos(delta)
    Fzf, Fzr = axle_loads(ax, p)
    k1 = held_rates(model, x2, x3, x4, delta, cos_delta, vx, inv_vx, mu, Fzf, Fzr, p)
    k2 = held_rates(model, x2 + 0.5 * h * k1[2], x3 + 0.5 * h * k1[3], x4 + 0.5 * h * k1[4], delta, cos_delta, vx_mid,
                    inv_mid, mu, Fzf, Fzr, p)
    k3 = held_rates(model, x2 + 0.5 * h * k2[2], x3 + 0.5 * h * k2[3], x4 + 0.5 * h * k2[4], delta, cos_delta, vx_mid,
                    inv_mid, mu, Fzf, Fzr, p)
    k4 = held_rates(model, x2 + h * k3[2], x3 + h * k3[3], x4 + h * k3[4], delta, cos_delta, vx_end, inv_end, mu,
                    Fzf, Fzr, p)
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
