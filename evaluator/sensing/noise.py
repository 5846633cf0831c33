"""The measurement law of a noisy channel (numba-compiled, shared by
:class:`evaluator.sensing.sensors.Sensors` and the compiled inner loop)."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def noisy_value(value: float, bias: float, std: float, draw: float) -> float:
    """A measured channel: the (delayed) true ``value`` plus ``bias`` and ``std`` times a
    standard normal ``draw``."""
    return value + bias + std * draw
