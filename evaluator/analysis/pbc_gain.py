"""Which PBC-PI gains ``kP = kI`` stabilise the loop, and the rule behind the shipped variant.

With ``kP = kI = g`` and the schedule frozen at ``ke``, the closed-loop matrix of
:func:`evaluator.analysis.stability.pbc_pi_loop_matrix` is affine in ``g``:
``M(g) = M(0) + g (M(1) - M(0))``. Its spectral abscissa (the largest real part of its
eigenvalues) is scanned on :data:`SCAN_POINTS` gains spaced logarithmically over
``[SCAN_LOW, SCAN_HIGH]`` [rad s/m]; every sign change is refined by bisection in ``log g`` to
a relative width of :data:`BISECTION_RTOL`. The stable set is the union of the intervals found;
a set of more than one interval is reported as such. A stable window narrower than the scan's
spacing (a factor 1.12) can be missed.

Units: ``g`` is ``kP`` [rad s/m] and ``kI`` [rad/m] at once (``kI = kP`` puts the PI's zero at
``s = -1``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from controllers.pbc_pi import PBCGains
from evaluator.analysis.stability import pbc_pi_loop_matrix, pbc_pi_loop_poles
from evaluator.vehicle.params import VehicleParams

SCAN_LOW, SCAN_HIGH, SCAN_POINTS = 1e-4, 1e2, 121
"""The scanned gains ``kP = kI`` [rad s/m]: six decades, 20 points a decade."""
BISECTION_RTOL = 1e-9
"""Relative width of a boundary's bracket after bisection [-]."""


@dataclass(frozen=True)
class StableGains:
    """The gains ``kP = kI`` [rad s/m] that make the loop stable at one speed.

    ``intervals``: ``(low, high)`` pairs in increasing order; ``high`` is ``math.inf`` when the
    loop is still stable at :data:`SCAN_HIGH` (the scan cannot say beyond). Each end is the
    stable side of its bisection bracket.
    """

    speed: float
    intervals: tuple[tuple[float, float], ...]

    @property
    def minimum(self) -> float:
        """The smallest stabilising gain; NaN when no scanned gain stabilises the loop."""
        return self.intervals[0][0] if self.intervals else math.nan

    @property
    def is_interval(self) -> bool:
        """Whether the stable set is one interval (False also when it is empty)."""
        return len(self.intervals) == 1

    def contains(self, gain: float) -> bool:
        return any(low <= gain <= high for low, high in self.intervals)


def abscissa_of_gain(plant: VehicleParams, mu: float, vx: float, gains: PBCGains, ke: float, actuator_lag: float,
                      delay: float):
    """``g -> max Re eig M(g)`` [1/s] for the loop with ``kP = kI = g``."""
    base = pbc_pi_loop_matrix(plant, mu, vx, dataclasses.replace(gains, kP=0.0, kI=0.0), ke, actuator_lag, delay)
    slope = pbc_pi_loop_matrix(plant, mu, vx, dataclasses.replace(gains, kP=1.0, kI=1.0), ke, actuator_lag,
                               delay) - base
    return lambda g: float(np.max(np.linalg.eigvals(base + g * slope).real))


def _boundary(abscissa, stable_end: float, unstable_end: float) -> float:
    """Bisection in ``log g`` between a stable and an unstable gain; the stable side's end."""
    while abs(stable_end - unstable_end) > BISECTION_RTOL * min(stable_end, unstable_end):
        middle = math.sqrt(stable_end * unstable_end)
        if abscissa(middle) < 0.0:
            stable_end = middle
        else:
            unstable_end = middle
    return stable_end


def stable_gains(plant: VehicleParams, mu: float, vx: float, gains: PBCGains = PBCGains(), ke: float = 1.0,
                 actuator_lag: float = 0.0, delay: float = 0.0) -> StableGains:
    """The stabilising ``kP = kI`` at speed ``vx`` [m/s] and friction ``mu`` [-], the other
    gains (``lam``) from ``gains``; ``ke`` frozen (1: the linearisation at ``e = 0``), an
    optional steering lag ``actuator_lag`` [s] and loop delay ``delay`` [s]. Scan, then
    bisection of every sign change (module docstring)."""
    abscissa = abscissa_of_gain(plant, mu, vx, gains, ke, actuator_lag, delay)
    scan = np.logspace(math.log10(SCAN_LOW), math.log10(SCAN_HIGH), SCAN_POINTS)
    stable = [abscissa(g) < 0.0 for g in scan]
    intervals, low = [], scan[0] if stable[0] else None
    for i in range(1, len(scan)):
        if stable[i] and not stable[i - 1]:
            low = _boundary(abscissa, scan[i], scan[i - 1])
        elif stable[i - 1] and not stable[i]:
            intervals.append((low, _boundary(abscissa, scan[i - 1], scan[i])))
    if stable[-1]:
        intervals.append((low, math.inf))
    return StableGains(vx, tuple((float(a), float(b)) for a, b in intervals))


MARGIN = 2.0
"""Gain margin [-] the shipped variant keeps on both sides of its stable interval at every speed."""
LAM_CANDIDATES = tuple(0.5 * k for k in range(1, 17))
"""The values of ``lam`` [1/s] the rule tries: 0.5 to 8 (the paper's) in steps of 0.5."""


def gain_margin(stable: StableGains, gain: float) -> float:
    """The factor by which ``gain`` can be divided or multiplied before the loop leaves the
    stable interval it lies in: ``min(gain / low, high / gain)``; 0 when it is unstable."""
    return max((min(gain / low, high / gain) for low, high in stable.intervals if low <= gain <= high), default=0.0)


def margin_window(sets: Sequence[StableGains], margin: float) -> tuple[tuple[float, float], ...]:
    """The gains whose :func:`gain_margin` is at least ``margin`` at every speed of ``sets``:
    the intersection over the speeds of the unions of ``[margin low, high / margin]``."""
    window = [(0.0, math.inf)]
    for stable in sets:
        window = [(max(a, margin * low), min(b, high / margin)) for a, b in window for low, high in stable.intervals
                  if max(a, margin * low) <= min(b, high / margin)]
    return tuple(sorted(window))


@dataclass(frozen=True)
class MarginChoice:
    """What the margin rule (:func:`margin_gains`) chose: ``lam`` [1/s], the ``window`` of gains
    ``kP = kI`` that keep :data:`MARGIN` at every speed, and the stable sets it came from."""

    lam: float
    window: tuple[tuple[float, float], ...]
    sets: tuple[StableGains, ...]

    @property
    def gain(self) -> float:
        """The smallest gain of the window (the least steering noise ``lam kP sigma_e``)."""
        return self.window[0][0]


def margin_gains(plant: VehicleParams, mu: float, speeds: Sequence[float], actuator_lag: float,
                 delay: float) -> MarginChoice | None:
    """The rule of the shipped PBC-PI variant (:data:`controllers.pbc_pi.MARGIN_GAINS`).

    With the steering lag and the loop delay of the runs, the gain ``kP = kI`` must keep a
    gain margin of :data:`MARGIN` on both sides (``ke = 1``) at every speed of ``speeds``. Of
    the ``lam`` in :data:`LAM_CANDIDATES` the largest for which such a gain exists (the
    fastest decay ``e ~ exp(-lam t)`` on ``z = 0``, the closest to the paper's 8), and of its
    gains the smallest. None when no candidate has one.
    """
    for lam in reversed(LAM_CANDIDATES):
        sets = tuple(stable_gains(plant, mu, vx, PBCGains(lam=lam), 1.0, actuator_lag, delay) for vx in speeds)
        window = margin_window(sets, MARGIN)
        if window:
            return MarginChoice(lam, window, sets)
    return None


DELAY_SCAN_HIGH, DELAY_SCAN_POINTS = 0.5, 101
"""The scanned loop delays [s]: 0 to 0.5 s in 5 ms steps."""


def delay_margin(plant: VehicleParams, mu: float, vx: float, gains: PBCGains, actuator_lag: float = 0.0) -> float:
    """The smallest loop delay [s] that makes the PBC-PI loop (``ke = 1``) unstable: 0 when it is
    unstable without delay, ``math.inf`` when it is stable up to :data:`DELAY_SCAN_HIGH`. A scan
    of :data:`DELAY_SCAN_POINTS` delays, then bisection to :data:`BISECTION_RTOL` (the delay
    as a Pade approximation, :data:`evaluator.analysis.stability.PADE_ORDER`)."""

    def stable(delay: float) -> bool:
        return bool(np.max(pbc_pi_loop_poles(plant, mu, vx, gains, 1.0, actuator_lag, delay).real) < 0.0)

    if not stable(0.0):
        return 0.0
    delays = np.linspace(0.0, DELAY_SCAN_HIGH, DELAY_SCAN_POINTS)
    for previous, delay in zip(delays[:-1], delays[1:]):
        if not stable(float(delay)):
            low, high = float(previous), float(delay)
            while high - low > BISECTION_RTOL * high:
                middle = 0.5 * (low + high)
                low, high = (middle, high) if stable(middle) else (low, middle)
            return low
    return math.inf
