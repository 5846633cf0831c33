"""Piecewise cubic Hermite interpolation that keeps the data's monotonicity (PCHIP; Fritsch &
Butland 1984; Moler, *Numerical Computing with MATLAB*, Section 3.6).

Between two points the interpolant is the cubic with the points' values and slopes ``d``; the
slope at an inner point is 0 where the data turn or are flat there, else the weighted harmonic
mean of the two neighbouring secant slopes ``m`` with the weights ``2 h_k + h_(k-1)`` and
``h_k + 2 h_(k-1)`` (``h``: the intervals); at an end it is the one-sided three-point estimate,
set to 0 if its sign differs from the first secant's and limited to three times that secant's
where the data turn next to the end. Two points give the straight line. Outside the points the
end cubics continue. This is ``scipy.interpolate.PchipInterpolator(x, y)(at)``
(tests/test_pchip.py compares them), written here because importing ``scipy.interpolate`` cost
about 0.1-0.2 s of every process that builds a reference path.
"""

from __future__ import annotations

import numpy as np


def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """The slope at an end point from its two nearest intervals ``h0``, ``h1`` and secant
    slopes ``m0``, ``m1`` (``h0``, ``m0`` at the end)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The slopes [unit of y per unit of x] at the points ``x`` (strictly increasing, at
    least two) of the values ``y``."""
    h = np.diff(x)
    if len(x) < 2 or not np.all(h > 0.0):
        raise ValueError("PCHIP needs at least two points in strictly increasing order")
    m = np.diff(y) / h
    if len(x) == 2:
        return np.array([m[0], m[0]])
    d = np.zeros(len(x))
    w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
    monotone = (np.sign(m[1:]) == np.sign(m[:-1])) & (m[1:] != 0.0) & (m[:-1] != 0.0)
    d[1:-1][monotone] = (w1 + w2)[monotone] / (w1[monotone] / m[:-1][monotone] + w2[monotone] / m[1:][monotone])
    d[0] = _end_slope(h[0], h[1], m[0], m[1])
    d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    return d


def pchip(x: np.ndarray, y: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The PCHIP interpolant of the values ``y`` at the points ``x`` (strictly increasing, at
    least two), evaluated at ``at``."""
    x, y, at = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(at, dtype=float)
    d = pchip_slopes(x, y)
    k = np.clip(np.searchsorted(x, at, side="right") - 1, 0, len(x) - 2)
    h = x[k + 1] - x[k]
    t = (at - x[k]) / h
    # The cubic Hermite basis on [0, 1].
    h00 = (1.0 + 2.0 * t) * (1.0 - t) ** 2
    h10 = t * (1.0 - t) ** 2
    h01 = t * t * (3.0 - 2.0 * t)
    h11 = t * t * (t - 1.0)
    return h00 * y[k] + h10 * h * d[k] + h01 * y[k + 1] + h11 * h * d[k + 1]
