"""The Magic Formula shape tables against the law, an extended-precision oracle, and the plant.

The tables (evaluator/vehicle/tyre_table.py) promise |table - law| <= FIT_BOUND = 2e-15 on the
normalised shape g (|g| <= 1) wherever a table is used, the law itself beyond X_MAX and for
shapes whose table misses the bound. The oracle evaluates g in numpy's long double (80-bit on
x86-64), so its own error (about 1e-19) is far below the bound; the law in double precision is
within about 1e-15 of it (its atan, atan, sin chain).
"""

import dataclasses
import math

import numpy as np
import pytest

from evaluator.vehicle.integrators import advance
from evaluator.vehicle.params import ADAMS_HANDBOOK_TYRE, MagicFormulaShape, vehicle_preset
from evaluator.vehicle.plants import (NONLINEAR, P_BR, P_PIECES_F, P_PIECES_R, P_TABLE_F, R, STATE_SIZE, VY,
                                      pack_params, rates)
from evaluator.vehicle.tyre_table import PIECE, PIECES, X_MAX, shape_table, tabled_shape
from evaluator.vehicle.tyres import magic_formula_shape

SEDAN = vehicle_preset("rajamani_sedan")
BOUND = 2e-15
"""The promised |table - law| (tyre_table.FIT_BOUND), written out: raising the module's bound must fail here."""
SHAPES = {
    "presets' (ADAMS handbook)": (ADAMS_HANDBOOK_TYRE.C, ADAMS_HANDBOOK_TYRE.E),
    "docs' peaky tyres": (1.9, 0.5),
    "C 1, E 1": (1.0, 1.0),
    "C 1, E -1": (1.0, -1.0),
    "C 1.999, E 1": (1.999, 1.0),
    "C 1.999, E -1": (1.999, -1.0),
}


def sample(n=40000):
    """Random x over the table and beyond its end, both signs, plus the pieces' ends."""
    rng = np.random.default_rng(7)
    ends = np.arange(PIECES + 1) * (X_MAX / PIECES)
    return np.concatenate((rng.uniform(-1.5 * X_MAX, 1.5 * X_MAX, n), ends, -ends, [0.0, 5e-300, 1e-9]))


def tabled(x, C, E):
    table = shape_table(C, E)
    return np.array([tabled_shape(float(v), table, 0, PIECES, C, E) for v in x])


def oracle(x, C, E):
    x = np.asarray(x, dtype=np.longdouble)
    C, E = np.longdouble(C), np.longdouble(E)
    return np.sin(C * np.arctan(x - E * (x - np.arctan(x))))


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_the_table_is_within_its_bound_of_the_law_and_of_an_extended_precision_oracle(name):
    C, E = SHAPES[name]
    x = sample()
    got = tabled(x, C, E)
    law = np.array([magic_formula_shape(float(v), C, E) for v in x])
    assert np.max(np.abs(got - law)) <= BOUND
    assert float(np.max(np.abs(got.astype(np.longdouble) - oracle(x, C, E)))) <= BOUND
    beyond = np.abs(x) >= X_MAX
    assert beyond.sum() > 5000 and np.array_equal(got[beyond], law[beyond])  # the law itself there
    inside = ~beyond
    assert np.array_equal(tabled(-x[inside], C, E), -got[inside])  # odd, g(0) = 0, exactly
    assert got[x == 0.0][0] == 0.0
    tiny = x == 1e-9  # the factor x keeps the error relative near zero slip
    assert got[tiny][0] == pytest.approx(float(oracle([1e-9], C, E)[0]), rel=1e-15)


def test_every_shape_with_E_in_minus_one_to_one_gets_a_table():
    for C in np.linspace(1.0, 1.999, 6):
        for E in np.linspace(-1.0, 1.0, 9):
            assert shape_table(float(C), float(E)) is not None, (C, E)


def test_a_shape_whose_table_misses_the_bound_is_evaluated_by_the_law():
    steep = MagicFormulaShape(C=1.3, E=-30.0)  # valid (E <= 1), but g rises too fast near 0
    assert shape_table(steep.C, steep.E) is None
    p = pack_params(dataclasses.replace(SEDAN, tyre_front=steep))
    assert (p[P_PIECES_F], p[P_PIECES_R]) == (0.0, PIECES)
    for x in (1e-3, 0.05, 0.3, 2.0, -7.9):
        assert tabled_shape(x, p, P_TABLE_F, p[P_PIECES_F], steep.C, steep.E) == magic_formula_shape(x, steep.C,
                                                                                                      steep.E)
    assert np.all(np.isfinite(rates(NONLINEAR, 0.3, 0.5, 0.2, 0.05, 20.0, 0.0, 1.0, p)))


def test_a_nan_slip_gives_a_nan_force_not_a_table_read():
    C, E = ADAMS_HANDBOOK_TYRE.C, ADAMS_HANDBOOK_TYRE.E
    assert math.isnan(tabled_shape(math.nan, shape_table(C, E), 0, PIECES, C, E))


@pytest.mark.parametrize("speed, mu, amplitude", [(20.0, 1.0, 0.03), (20.0, 0.5, 0.06)])
def test_the_plant_with_tables_follows_the_plant_with_the_law(speed, mu, amplitude):
    """20 s of a 0.3 Hz sine steer (in the linear range, and near the force peak on mu 0.5).
    A systematic error of FIT_BOUND mu Fz in both axle forces would move vy and r by at most
    about 2e-15 m/s and 1e-15 rad/s (the lateral modes settle within about 0.1 s), the heading
    by their integral, 1.4e-14 rad after 20 s, and X, Y (about 400 m) by 3e-12 m: at most 2e-14
    of max(|state|, 1). The table's errors alternate in sign, so the difference is smaller (7e-16
    measured); tables off by 1e-12 relative give 5e-13."""
    p_table = pack_params(SEDAN)
    p_law = p_table.copy()
    p_law[P_PIECES_F] = p_law[P_PIECES_R] = 0.0
    x_table, x_law = np.zeros(STATE_SIZE), np.zeros(STATE_SIZE)
    d_table = d_law = 0.0
    worst, largest_x = 0.0, 0.0
    for k in range(2000):
        command = amplitude * math.sin(2.0 * math.pi * 0.3 * k * 0.01)
        d_table, _ = advance(NONLINEAR, x_table, d_table, command, speed, 0.0, mu, p_table, 0.05, 0.8, 0.6, 1e-3, 10)
        d_law, _ = advance(NONLINEAR, x_law, d_law, command, speed, 0.0, mu, p_law, 0.05, 0.8, 0.6, 1e-3, 10)
        worst = max(worst, float(np.max(np.abs(x_table - x_law) / np.maximum(np.abs(x_law), 1.0))))
        largest_x = max(largest_x, abs(p_law[P_BR] * math.atan((x_law[VY] - SEDAN.Lr * x_law[R]) / speed)))
    assert 0.0 < worst <= 2e-14
    assert largest_x > 2 * PIECE  # the rear slips reach the third piece of the table or beyond
