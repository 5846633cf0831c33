"""The Magic Formula's shape as a piecewise polynomial table, built once per shape (C, E).

The Magic Formula force of :func:`evaluator.vehicle.tyres.magic_formula_force` is
``mu Fz g(B alpha)`` with the normalised shape ``g(x) = sin(C atan(x - E (x - atan x)))``
(:func:`evaluator.vehicle.tyres.magic_formula_shape`, Pacejka 2012, eq. 4.49), odd in ``x``
and a function of the shape factors ``C``, ``E`` only. Its chain of two atan and a sin was
most of the latency of a plant step; the table replaces it by an index and a polynomial.

``g(x) = x q(|x|)``: ``q`` (even, smooth, ``g(x) / x``) is interpolated at the Chebyshev
nodes of each of ``PIECES`` pieces of width ``PIECE`` of ``|x|`` in ``[0, X_MAX)`` by a
polynomial of degree ``DEGREE``, the coefficients computed in extended precision from the
law's own values (:func:`shape_table`; no second copy of the equation), as monomials in the
piece's centred variable ``v`` in [-1/2, 1/2]. They are summed by Estrin's scheme (Knuth,
*TAOCP* vol. 2, 4.6.4), whose dependency chain is shorter than Horner's rule's (a plant step
218 against 253 ns, ``benchmarks/tyre_table.py``). The factor ``x`` keeps ``g`` odd and
``g(0) = 0`` exactly, and its error relative near zero slip. Beyond ``X_MAX`` (slips far past
the force peak), for a nan ``x`` and for a shape whose table misses ``FIT_BOUND`` on the check
sample (E below about -4.30 at C = 1, -3.67 at C = 1.3, -2.90 at C = 1.9, -2.77 at C near 2; every
C in [1, 2) with E in [-1, 1] gets one) the law itself is evaluated. The bound is met on the check
sample; between its points a table close to refusal may be up to about 2.3e-15 from the law (random
points at C = 1.999, E = -2.757); the presets' table is within 1.1e-15.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from evaluator.vehicle.tyres import magic_formula_shape

PIECE = 0.125
"""Width of a piece of ``|x|`` (a power of two: the centred variable is exact) [-]."""
X_MAX = 8.0
"""End of the table in ``|x| = |B alpha|`` [-] (``alpha`` 0.4-0.6 rad for the presets)."""
PIECES = int(X_MAX / PIECE)
DEGREE = 10
"""Degree of each piece's polynomial (written out in :func:`tabled_shape`'s Estrin sum)."""
COEFFICIENTS = DEGREE + 1
TABLE_SIZE = PIECES * COEFFICIENTS
"""Floats of one table (5.5 kB; a step reads the one or two cache lines of its piece)."""
FIT_BOUND = 2e-15
"""Largest ``|table - law|`` over the check sample for which a table is used [-] (``|g| <= 1``:
about 9 units in the last place of 1)."""
CHECK_POINTS = 64
"""Points per piece at which a built table is checked against the law."""


@njit(cache=True)
def tabled_shape(x: float, table: np.ndarray, start: int, pieces: float, C: float, E: float) -> float:
    """``g(x)`` from the table at ``table[start:start + TABLE_SIZE]`` (:func:`shape_table`)
    where ``|x| < pieces * PIECE``, from the law (:func:`magic_formula_shape`) elsewhere and
    for a nan ``x`` (``pieces`` = 0: the law everywhere)."""
    y = abs(x) * (1.0 / PIECE)
    if not y < pieces:
        return magic_formula_shape(x, C, E)
    k = int(y)
    v = y - (k + 0.5)
    i = start + k * COEFFICIENTS
    v2 = v * v
    v4 = v2 * v2
    q = ((table[i] + table[i + 1] * v) + v2 * (table[i + 2] + table[i + 3] * v)
         + v4 * ((table[i + 4] + table[i + 5] * v) + v2 * (table[i + 6] + table[i + 7] * v))
         + (v4 * v4) * ((table[i + 8] + table[i + 9] * v) + v2 * table[i + 10]))
    return x * q


@njit(cache=True)
def _law_shapes(x: np.ndarray, C: float, E: float) -> np.ndarray:
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = magic_formula_shape(x[i], C, E)
    return out


@njit(cache=True)
def _table_error(table: np.ndarray, x: np.ndarray, C: float, E: float) -> float:
    worst = 0.0
    for i in range(x.size):
        worst = max(worst, abs(tabled_shape(x[i], table, 0, PIECES, C, E) - magic_formula_shape(x[i], C, E)))
    return worst


def _chebyshev_to_centred_monomials() -> np.ndarray:
    """The matrix taking Chebyshev coefficients on a piece (``u`` in [-1, 1]) to the monomial
    coefficients in the centred variable ``v = u / 2`` (extended precision)."""
    T = np.zeros((COEFFICIENTS, COEFFICIENTS), dtype=np.longdouble)
    T[0, 0] = 1
    T[1, 1] = 1
    for j in range(2, COEFFICIENTS):
        T[j, 1:] += 2 * T[j - 1, :-1]
        T[j] -= T[j - 2]
    return T * np.longdouble(2) ** np.arange(COEFFICIENTS)


def check_sample() -> np.ndarray:
    """``CHECK_POINTS`` evenly spaced ``x`` per piece, both ends of each piece included (and
    their negatives: the table is odd by construction, the law's libm need not be)."""
    x = np.linspace(0.0, X_MAX, PIECES * CHECK_POINTS + 1)
    return np.concatenate((x, -x))


@functools.lru_cache(maxsize=64)
def shape_table(C: float, E: float) -> np.ndarray | None:
    """The table of the shape ``(C, E)`` (read-only, built once per process and shape), or
    None if it misses ``FIT_BOUND`` against the law on :func:`check_sample` (a shape far
    outside the presets': the plant then evaluates the law itself).

    Chebyshev interpolation of ``q(x) = g(x) / x`` at the ``COEFFICIENTS`` nodes of each
    piece (Trefethen, *Approximation Theory and Approximation Practice*, 2013, ch. 3), the
    node values from :func:`magic_formula_shape`, the sums in extended precision."""
    theta = (np.arange(COEFFICIENTS, dtype=np.longdouble) + np.longdouble(0.5)) * np.longdouble(np.pi) / COEFFICIENTS
    centres = (np.arange(PIECES) + 0.5) * PIECE
    x = (centres[:, None] + (0.5 * PIECE) * np.cos(theta).astype(float)[None, :]).ravel()
    q = (_law_shapes(x, C, E) / x).astype(np.longdouble).reshape(PIECES, COEFFICIENTS)
    weights = np.cos(np.arange(COEFFICIENTS)[:, None] * theta[None, :]) * (np.longdouble(2) / COEFFICIENTS)
    weights[0] /= 2
    chebyshev = q @ weights.T
    table = (chebyshev @ _chebyshev_to_centred_monomials()).astype(float).ravel()
    if not _table_error(table, check_sample(), C, E) <= FIT_BOUND:
        return None
    table.flags.writeable = False
    return table
