"""Axle lateral force laws, as numba-compiled pure functions of scalars.

Both laws take the slip angle ``alpha`` [rad], the road friction ``mu`` [-], the axle load
``Fz`` [N], the axle cornering stiffness at the static load ``C_axle`` [N/rad] and the static
load ``Fz0`` [N]; they return the axle lateral force [N].
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def linear_axle_force(alpha: float, mu: float, C_axle: float) -> float:
    """Tagne (1): ``Fy = mu C alpha``, friction scaling the stiffness."""
    return mu * C_axle * alpha


@njit(cache=True)
def magic_formula_factor(C_axle: float, Fz0: float, C: float) -> float:
    """The Magic Formula's stiffness factor ``B = C_axle / (C Fz0)`` [1/rad] of an axle with
    the cornering stiffness ``C_axle`` [N/rad] at the static load ``Fz0`` [N] and the shape
    factor ``C`` [-] (see :func:`magic_formula_axle_force`)."""
    return C_axle / (C * Fz0)


@njit(cache=True)
def curvature_blend(x: float, E: float) -> float:
    """The argument ``x - E (x - atan x)`` [-] of the Magic Formula's outer atan at ``x = B
    alpha`` with the curvature factor ``E`` (Pacejka 2012, eq. 4.49)."""
    return x - E * (x - math.atan(x))


@njit(cache=True)
def magic_formula_shape(x: float, C: float, E: float) -> float:
    """The Magic Formula's normalised shape ``g(x) = sin(C atan(x - E (x - atan x)))`` [-] of
    ``x = B alpha`` (Pacejka 2012, eq. 4.49 with the peak 1), odd in ``x``."""
    return math.sin(C * math.atan(curvature_blend(x, E)))


@njit(cache=True)
def shape_force(mu: float, Fz: float, shape: float) -> float:
    """The axle force ``mu Fz shape`` [N] of the normalised shape's value ``shape`` [-]
    (:func:`magic_formula_shape`) on the axle load ``Fz`` [N]; 0 for ``Fz <= 0``."""
    return 0.0 if Fz <= 0.0 else mu * Fz * shape


@njit(cache=True)
def magic_formula_force(alpha: float, mu: float, Fz: float, B: float, C: float, E: float) -> float:
    """``mu Fz sin(C atan(B a - E (B a - atan(B a))))`` [N] with the stiffness factor ``B``
    [1/rad] (:func:`magic_formula_factor`, constant for a vehicle: the plant packs it); 0 for
    ``Fz <= 0``. The plant evaluates the shape from a table instead
    (:mod:`evaluator.vehicle.tyre_table`)."""
    return shape_force(mu, Fz, magic_formula_shape(B * alpha, C, E))


@njit(cache=True)
def magic_formula_slope(alpha: float, peak: float, B: float, C: float, E: float) -> float:
    """``d/d(alpha)`` of ``peak sin(C atan(B a - E (B a - atan(B a))))``, the law of
    :func:`magic_formula_force` with ``peak = mu Fz`` [unit of peak per rad]."""
    Ba = B * alpha
    shape = curvature_blend(Ba, E)
    return peak * math.cos(C * math.atan(shape)) * C / (1.0 + shape * shape) * B * (1.0 - E + E / (1.0 + Ba * Ba))


@njit(cache=True)
def magic_formula_axle_force(alpha: float, mu: float, Fz: float, C_axle: float, Fz0: float,
                             C: float, E: float) -> float:
    """Pacejka's Magic Formula (Pacejka 2012, eq. 4.49) scaled by friction.

    ``Fy = mu Fz sin(C atan(B a - E (B a - atan(B a))))`` with ``B = C_axle / (C Fz0)``: the
    peak is ``mu Fz`` and the slope at zero slip is ``mu C_axle Fz / Fz0``, which equals the
    design model's ``mu C_axle`` at the static load. The stiffness is thus proportional to the
    load, the simplest load dependence that keeps the peak at ``mu Fz``. ``Fz <= 0`` (a wheel
    off the ground) gives no force.
    """
    return magic_formula_force(alpha, mu, Fz, magic_formula_factor(C_axle, Fz0, C), C, E)
