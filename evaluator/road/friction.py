"""Piecewise-constant road friction along the reference path, as one numba-compiled law
(:class:`evaluator.scenario.scenario.FrictionProfile` and the compiled inner loop call it)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def friction_law(starts: np.ndarray, ends: np.ndarray, mu: np.ndarray, default: float, s: float) -> float:
    """Friction [-] at arc length ``s`` [m]: ``mu[i]`` on ``[starts[i], ends[i])`` (zones sorted
    by start, not overlapping), ``default`` elsewhere."""
    i = np.searchsorted(starts, s, side="right") - 1
    if i >= 0 and s < ends[i]:
        return mu[i]
    return default
