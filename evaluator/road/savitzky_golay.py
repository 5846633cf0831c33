"""Savitzky-Golay smoothing and differentiation of uniformly sampled values, the ends padded
with the end values (Savitzky & Golay 1964; Press et al., *Numerical Recipes*, 3rd ed.,
Section 14.9).

The value or derivative at each sample is that of the least-squares polynomial of ``order``
through the ``length`` samples centred on it: a convolution with fixed weights, the row of the
pseudo-inverse of the window's Vandermonde matrix times ``deriv!``. This is
``scipy.signal.savgol_filter(y, length, order, deriv, delta, mode="nearest")``
(tests/test_savitzky_golay.py compares them), written here because importing ``scipy.signal``
cost about 0.5 s of every process that builds a reference path.
"""

from __future__ import annotations

import functools
import math

import numpy as np


@functools.lru_cache(maxsize=64)
def savitzky_golay_weights(length: int, order: int, deriv: int = 0) -> np.ndarray:
    """The weights [per sample step^deriv] of the samples ``-length//2 .. length//2`` for the
    ``deriv``-th derivative of the least-squares polynomial of ``order`` at the centre
    (``length`` odd, ``deriv <= order < length``; read-only)."""
    if length % 2 == 0 or not 0 <= deriv <= order < length:
        raise ValueError(f"Savitzky-Golay window {length} (odd), order {order} (below it), deriv {deriv} (at most the order)")
    offsets = np.arange(length) - length // 2
    vandermonde = offsets[:, np.newaxis] ** np.arange(order + 1).astype(float)
    weights = np.linalg.pinv(vandermonde)[deriv] * math.factorial(deriv)
    weights.flags.writeable = False
    return weights


def savitzky_golay(y: np.ndarray, length: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """The smoothed values (``deriv`` 0) or the ``deriv``-th derivative [unit of y per unit of
    delta^deriv] of ``y`` sampled every ``delta``, from the least-squares polynomial of
    ``order`` over windows of ``length`` (odd) samples; beyond the ends ``y`` continues with its
    end values."""
    weights = savitzky_golay_weights(length, order, deriv)
    padded = np.pad(np.asarray(y, dtype=float), length // 2, mode="edge")
    return np.correlate(padded, weights, mode="valid") / delta ** deriv
