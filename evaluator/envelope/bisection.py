"""Finding where a run stops passing: a coarse scan, then bisection (pure, no SUMO).

The search of one cell is a pure function of the outcomes known so far
(:meth:`Bisection.step`: value -> passed), so it can be replayed from recorded runs at any
time (a resumed envelope asks for exactly the runs it asked for before):

1. **Scan.** ``points`` values from ``low`` to ``high``, equally spaced (the inner ones rounded
   to :attr:`~evaluator.campaign.envelope_search.Search.decimals`), all asked for at once.
   The scan is *monotonic* when its outcome changes at most once along it.
2. **Choose the change.** One change: that one. Several (not monotonic): the change nearest the
   end of the range that passes, i.e. the edge of the passing region that holds that end (when
   both ends or neither pass, the change nearest ``low``).
3. **Bisect** the two scan values either side of that change: the rounded midpoint is asked for,
   and replaces the end with the same outcome, until the two are at most ``tolerance`` apart.

The result (:class:`Boundary`) is the pair of probed values closest to the change, one that
passes and one that fails; without a change in the scan it is ``all_pass`` or ``all_fail``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

from evaluator.campaign.values import Search

TOLERANCE_SLACK = 1e-9
"""Relative slack on the tolerance, so that 0.3 - 0.29 (0.010000000000000009) counts as 0.01."""

BRACKETED, ALL_PASS, ALL_FAIL = "bracketed", "all_pass", "all_fail"
"""What a search found: a passing and a failing value ``tolerance`` apart, or no change of
outcome over the scan."""


@dataclass(frozen=True)
class Boundary:
    """The end of one cell's search.

    Attributes
    ----------
    result : :data:`BRACKETED`, :data:`ALL_PASS` or :data:`ALL_FAIL`.
    passing, failing : the probed values closest to the change, one passing and one failing
        (None unless bracketed).
    monotonic : the scan's outcome changed at most once.
    values : every value the search used, scan first, in the order asked.
    """

    result: str
    passing: float | None
    failing: float | None
    monotonic: bool
    values: tuple[float, ...]


@dataclass(frozen=True)
class Bisection:
    """The search of one cell over ``search`` (:class:`~evaluator.campaign.envelope_search.Search`)."""

    search: Search

    def scan(self) -> tuple[float, ...]:
        """The coarse scan: ``points`` equally spaced values, ``low`` and ``high`` exactly as
        given, the inner ones rounded to ``decimals``."""
        s = self.search
        inner = (round(s.low + (s.high - s.low) * i / (s.points - 1), s.decimals) for i in range(1, s.points - 1))
        return (s.low, *inner, s.high)

    def midpoint(self, a: float, b: float) -> float:
        """The midpoint of ``a`` and ``b`` rounded to ``decimals`` (strictly between them while
        they are more than ``tolerance`` apart)."""
        return round((a + b) / 2, self.search.decimals)

    def step(self, outcomes: Mapping[float, bool]) -> tuple[float, ...] | Boundary:
        """The values to run next (all missing scan values, or one midpoint), or the
        :class:`Boundary` once ``outcomes`` (value -> passed) decide it."""
        scan = self.scan()
        missing = tuple(value for value in scan if value not in outcomes)
        if missing:
            return missing
        passed = [outcomes[value] for value in scan]
        changes = [i for i in range(len(scan) - 1) if passed[i] != passed[i + 1]]
        if not changes:
            return Boundary(ALL_PASS if passed[0] else ALL_FAIL, None, None, True, scan)
        change = changes[-1] if passed[-1] and not passed[0] else changes[0]
        side, a, b = passed[change], scan[change], scan[change + 1]   # a has outcome ``side``, b the other
        used = list(scan)
        while abs(b - a) > self.search.tolerance * (1 + TOLERANCE_SLACK):
            middle = self.midpoint(a, b)
            if middle not in outcomes:
                return (middle,)
            used.append(middle)
            if outcomes[middle] == side:
                a = middle
            else:
                b = middle
        passing, failing = (a, b) if side else (b, a)
        return Boundary(BRACKETED, passing, failing, len(changes) == 1, tuple(used))


def bisect(search: Search, passes) -> Boundary:
    """The boundary of ``passes`` (value -> bool) over ``search``, asking each value once:
    the search of :class:`Bisection` on a function instead of recorded runs."""
    bisection, outcomes = Bisection(search), {}
    while not isinstance(step := bisection.step(outcomes), Boundary):
        outcomes.update((value, bool(passes(value))) for value in step)
    return step


def runs_needed(search: Search) -> int:
    """Runs of one monotonic cell whose boundary lies inside the range: the scan and the
    bisection steps of one scan interval (the most, when the midpoints' rounding is kind)."""
    width = (search.high - search.low) / (search.points - 1)
    return search.points + max(0, math.ceil(math.log2(width / search.tolerance)))
