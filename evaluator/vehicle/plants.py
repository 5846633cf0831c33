"""Single-track plants as pure right-hand sides ``f(x, u, p)`` (numba-compiled).

State (global frame, centre of gravity): ``X, Y`` [m], yaw ``PSI`` [rad] counter-clockwise
from east, body lateral velocity ``VY`` [m/s] and yaw rate ``R`` [rad/s]. Inputs: road-wheel
steer angle ``delta`` [rad], longitudinal speed ``vx`` [m/s] and its rate ``ax`` [m/s^2]
(the longitudinal motion is prescribed, Tagne Section II), friction ``mu`` [-]. Sideslip is
``beta = atan(VY / vx)``.

- ``LINEAR``: the paper's design model, Tagne (1): linear axle forces ``mu C alpha`` with the
  small-angle slips ``(vy + Lf r)/vx`` and ``(vy - Lr r)/vx``. With ``vy = vx beta`` and a
  constant ``vx`` its (VY, R) equations are exactly (1).
- ``NONLINEAR``: exact slips ``atan((vy + Lf r)/vx)`` and ``atan((vy - Lr r)/vx)``, Magic Formula axle forces with peak ``mu Fz``
  (:func:`evaluator.vehicle.tyres.magic_formula_axle_force`; the normalised shape from the
  tables of :mod:`evaluator.vehicle.tyre_table`, within 2e-15 of the law), the front force
  projected by ``cos(delta)``, static axle loads plus the longitudinal load transfer
  ``m ax h_cg / L`` (Rajamani 2012, Section 4.2; Pacejka 2012, Section 1.3).

Below ``LOW_SPEED`` both switch to the kinematic single-track model (Rajamani 2012, Section
2.2): ``VY`` and ``R`` relax with ``LOW_SPEED_RELAXATION`` towards ``vx tan(beta_k)`` and
``vx cos(beta_k) tan(delta) / L``, ``beta_k = atan(Lr tan(delta) / L)``; the dynamic models
are singular at ``vx = 0``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from evaluator.vehicle.model_codes import LINEAR, NONLINEAR, PLANT_MODELS, plant_model_code  # noqa: F401 (re-exported)
from evaluator.vehicle.params import GRAVITY, VehicleParams
from evaluator.vehicle.tyre_table import PIECES, TABLE_SIZE, shape_table, tabled_shape
from evaluator.vehicle.tyres import linear_axle_force, magic_formula_factor, shape_force

# State indices.
X, Y, PSI, VY, R = range(5)
STATE_SIZE = 5


# Indices of the packed parameter vector: the vehicle's parameters, then values derived from
# them once per vehicle (static axle loads [N], Magic Formula stiffness factors [1/rad], 1/m
# [1/kg], 1/Iz [1/(kg m^2)]: a product costs a third of a division's latency on the chain of
# the four RK4 stages; the pieces of the front and rear shape tables, PIECES or 0 for the law
# itself), then the front and the rear Magic Formula shape tables
# (evaluator.vehicle.tyre_table) from P_TABLE_F and P_TABLE_R.
(P_M, P_IZ, P_LF, P_LR, P_CF, P_CR, P_H, P_CF_SHAPE, P_EF, P_CR_SHAPE, P_ER, P_FZF0, P_FZR0, P_BF, P_BR, P_INV_M,
 P_INV_IZ, P_PIECES_F, P_PIECES_R) = range(19)
P_TABLE_F = 19
P_TABLE_R = P_TABLE_F + TABLE_SIZE
P_SIZE = P_TABLE_R + TABLE_SIZE

LOW_SPEED = 1.0
"""Speed below which the kinematic model replaces the dynamic one [m/s]."""
LOW_SPEED_RELAXATION = 0.05
"""Time constant of VY and R towards their kinematic values below LOW_SPEED [s]."""


def pack_params(vehicle: VehicleParams) -> np.ndarray:
    """The vehicle as the float vector the compiled right-hand sides read (indices P_*), with
    the values the right-hand side would otherwise derive at every call, and the two axles'
    Magic Formula shape tables (:func:`evaluator.vehicle.tyre_table.shape_table`, cached per
    shape; 11 kB together) after them, so that every signature taking ``p`` carries them. An
    axle whose shape gets no table has ``P_PIECES_*`` 0 (its law is evaluated instead)."""
    p = np.empty(P_SIZE)
    p[P_M], p[P_IZ], p[P_LF], p[P_LR] = vehicle.m, vehicle.Iz, vehicle.Lf, vehicle.Lr
    p[P_CF], p[P_CR], p[P_H] = vehicle.Cf, vehicle.Cr, vehicle.h_cg
    p[P_CF_SHAPE], p[P_EF] = vehicle.tyre_front.C, vehicle.tyre_front.E
    p[P_CR_SHAPE], p[P_ER] = vehicle.tyre_rear.C, vehicle.tyre_rear.E
    p[P_FZF0], p[P_FZR0] = static_axle_loads(vehicle.m, vehicle.Lf, vehicle.Lr)
    p[P_BF] = magic_formula_factor(vehicle.Cf, p[P_FZF0], vehicle.tyre_front.C)
    p[P_BR] = magic_formula_factor(vehicle.Cr, p[P_FZR0], vehicle.tyre_rear.C)
    p[P_INV_M], p[P_INV_IZ] = 1.0 / vehicle.m, 1.0 / vehicle.Iz
    for pieces, start, shape in ((P_PIECES_F, P_TABLE_F, vehicle.tyre_front),
                                 (P_PIECES_R, P_TABLE_R, vehicle.tyre_rear)):
        table = shape_table(shape.C, shape.E)
        p[pieces] = 0.0 if table is None else PIECES
        p[start:start + TABLE_SIZE] = np.nan if table is None else table
    return p


@njit(cache=True)
def static_axle_loads(m: float, Lf: float, Lr: float) -> tuple[float, float]:
    """Front and rear static axle loads [N] of mass ``m`` [kg] with the centre of gravity
    ``Lf`` [m] behind the front and ``Lr`` [m] ahead of the rear axle."""
    L = Lf + Lr
    return m * GRAVITY * Lr / L, m * GRAVITY * Lf / L


@njit(cache=True)
def load_transfer(m: float, ax: float, h_cg: float, L: float) -> float:
    """The longitudinal load transfer [N] from the front to the rear axle, ``m ax h_cg / L``,
    of mass ``m`` [kg] at the acceleration ``ax`` [m/s^2] with the centre of gravity ``h_cg``
    [m] high on the wheelbase ``L`` [m]."""
    return m * ax * h_cg / L


@njit(cache=True)
def inverse_speed(vx: float) -> float:
    """``1 / vx`` [s/m] where the dynamic models use it, 0 below ``LOW_SPEED`` (unused there; vx
    may be 0)."""
    return 0.0 if vx < LOW_SPEED else 1.0 / vx


@njit(cache=True)
def axle_loads(ax: float, p: np.ndarray) -> tuple[float, float]:
    """Front and rear axle loads [N]: the static loads and the longitudinal load transfer
    ``m ax h_cg / L`` at the longitudinal acceleration ``ax`` [m/s^2]."""
    transfer = load_transfer(p[P_M], ax, p[P_H], p[P_LF] + p[P_LR])
    return p[P_FZF0] - transfer, p[P_FZR0] + transfer


@njit(cache=True)
def axle_forces(model: int, vy: float, r: float, delta: float, inv_vx: float, mu: float, Fzf: float, Fzr: float,
                p: np.ndarray) -> tuple[float, float]:
    """Front and rear axle lateral forces [N] in the wheel frames at the speed ``1 / inv_vx``
    [m/s] with the axle loads ``Fzf``, ``Fzr`` [N] (:func:`axle_loads`; the linear model
    ignores them), the Magic Formula's shape from the tables ``p`` carries
    (:func:`evaluator.vehicle.tyre_table.tabled_shape`: the chain of a slip's atan, two atan
    and a sin becomes the slip's atan and a short polynomial, 405 -> 218 ns a plant step)."""
    Lf, Lr = p[P_LF], p[P_LR]
    if model == LINEAR:
        alpha_f = delta - (vy + Lf * r) * inv_vx
        alpha_r = -(vy - Lr * r) * inv_vx
        return linear_axle_force(alpha_f, mu, p[P_CF]), linear_axle_force(alpha_r, mu, p[P_CR])
    # atan of the ratio, not atan2: the same angle for vx > 0 (the dynamic models run above
    # LOW_SPEED), and about 10 % less time per plant step.
    alpha_f = delta - math.atan((vy + Lf * r) * inv_vx)
    alpha_r = -math.atan((vy - Lr * r) * inv_vx)
    Fyf = shape_force(mu, Fzf, tabled_shape(p[P_BF] * alpha_f, p, P_TABLE_F, p[P_PIECES_F], p[P_CF_SHAPE], p[P_EF]))
    Fyr = shape_force(mu, Fzr, tabled_shape(p[P_BR] * alpha_r, p, P_TABLE_R, p[P_PIECES_R], p[P_CR_SHAPE], p[P_ER]))
    return Fyf, Fyr


@njit(cache=True)
def held_rates(model: int, c: float, s: float, vy: float, r: float, delta: float, cos_delta: float, vx: float,
               inv_vx: float, mu: float, Fzf: float, Fzr: float,
               p: np.ndarray) -> tuple[float, float, float, float, float]:
    """:func:`rates` with the yaw given by ``c`` = cos(psi) and ``s`` = sin(psi) and what a
    plant step holds computed by the caller: ``cos_delta`` = cos(delta), ``inv_vx`` = 1 / vx
    [s/m] and the axle loads ``Fzf``, ``Fzr`` [N] (:func:`axle_loads`), so that the four
    stages of an RK4 step share them."""
    dx = vx * c - vy * s
    dy = vx * s + vy * c
    Lf, Lr = p[P_LF], p[P_LR]
    if vx < LOW_SPEED:
        L = Lf + Lr
        tan_delta = math.tan(delta)
        beta_k = math.atan(Lr * tan_delta / L)
        return (dx, dy, r, (vx * math.tan(beta_k) - vy) / LOW_SPEED_RELAXATION,
                (vx * math.cos(beta_k) * tan_delta / L - r) / LOW_SPEED_RELAXATION)
    Fyf, Fyr = axle_forces(model, vy, r, delta, inv_vx, mu, Fzf, Fzr, p)
    if model == NONLINEAR:
        Fyf *= cos_delta
    return dx, dy, r, (Fyf + Fyr) * p[P_INV_M] - vx * r, (Lf * Fyf - Lr * Fyr) * p[P_INV_IZ]


@njit(cache=True)
def rates(model: int, psi: float, vy: float, r: float, delta: float, vx: float, ax: float, mu: float,
          p: np.ndarray) -> tuple[float, float, float, float, float]:
    """``dx/dt`` of the plant ``model`` in the state order ``X, Y, PSI, VY, R`` (the
    right-hand side depends on the state through ``psi``, ``vy`` and ``r`` only)."""
    Fzf, Fzr = axle_loads(ax, p)
    return held_rates(model, math.cos(psi), math.sin(psi), vy, r, delta, math.cos(delta), vx, inverse_speed(vx), mu,
                      Fzf, Fzr, p)


@njit(cache=True)
def derivatives(model: int, x: np.ndarray, delta: float, vx: float, ax: float, mu: float,
                p: np.ndarray, out: np.ndarray) -> None:
    """Write ``dx/dt`` of the plant ``model`` into ``out`` (:func:`rates`)."""
    out[X], out[Y], out[PSI], out[VY], out[R] = rates(model, x[PSI], x[VY], x[R], delta, vx, ax, mu, p)


@njit(cache=True)
def lateral_acceleration(model: int, x: np.ndarray, delta: float, vx: float, ax: float,
                         mu: float, p: np.ndarray) -> float:
    """Lateral acceleration of the centre of gravity in the body frame, ``vy_dot + vx r`` [m/s^2]."""
    return rates(model, x[PSI], x[VY], x[R], delta, vx, ax, mu, p)[VY] + vx * x[R]
