"""A digital Butterworth low-pass in second-order sections, and a causal pass of it started in
steady state: the UN R79 lateral-acceleration filter of :mod:`evaluator.kpi`.

Written here rather than taken from ``scipy.signal`` because importing ``scipy.signal`` cost
about 0.5 s of every ``evaluate run`` process (a third of its start-up), for three small
functions.

Design (Oppenheim & Schafer, *Discrete-Time Signal Processing*, 3rd ed., Section 7.2): the
analog Butterworth poles of order ``N`` on the circle of the pre-warped cut-off
``Wc = 2 fs tan(pi fc / fs)``, ``s_k = Wc exp(i pi (2k + N + 1) / (2N))``, ``k = 0 .. N-1``;
the bilinear transform ``z = (2 fs + s) / (2 fs - s)`` maps them inside the unit circle and the
``N`` zeros at infinity to ``z = -1``. The magnitude response is then exactly
``1 / sqrt(1 + (tan(pi f / fs) / tan(pi fc / fs))^(2N))``, -3 dB at ``fc`` (tests/test_lowpass.py
checks it). Sections: one per pair of conjugate poles, ``(1 + z^-1)^2 / (1 - 2 Re p z^-1 + |p|^2
z^-2)``, and a first-order one ``(1 + z^-1) / (1 - p z^-1)`` for the real pole of an odd order,
each scaled to unit gain at 0 Hz. Rows ``(b0, b1, b2, 1, a1, a2)`` as ``scipy.signal``'s
``sos``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def butterworth_sections(order: int, cutoff: float, sample_rate: float) -> np.ndarray:
    """The second-order sections ``(b0, b1, b2, 1, a1, a2)`` by row of the digital Butterworth
    low-pass of ``order`` with its -3 dB point at ``cutoff`` [Hz] for samples at ``sample_rate``
    [Hz] (``0 < cutoff < sample_rate / 2``)."""
    if not 0.0 < cutoff < sample_rate / 2.0:
        raise ValueError(f"cut-off {cutoff} Hz not within (0, {sample_rate / 2.0}) Hz")
    twice_rate = 2.0 * sample_rate
    warped = twice_rate * math.tan(math.pi * cutoff / sample_rate)
    sections = []
    for k in range(order // 2):  # the poles in the upper half plane, one per conjugate pair
        analog = warped * complex(math.cos(math.pi * (2 * k + order + 1) / (2 * order)),
                                  math.sin(math.pi * (2 * k + order + 1) / (2 * order)))
        pole = (twice_rate + analog) / (twice_rate - analog)
        a1, a2 = -2.0 * pole.real, abs(pole) ** 2
        gain = (1.0 + a1 + a2) / 4.0  # unit gain at z = 1: numerator (1 + 1)^2
        sections.append((gain, 2.0 * gain, gain, 1.0, a1, a2))
    if order % 2:
        pole = (twice_rate - warped) / (twice_rate + warped)  # the real analog pole -warped
        gain = (1.0 - pole) / 2.0
        sections.append((gain, gain, 0.0, 1.0, -pole, 0.0))
    return np.array(sections)


@njit(cache=True)
def lowpass_from_rest(sections: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x`` filtered by the cascade of ``sections`` (:func:`butterworth_sections`), each in
    transposed direct form II, with every section's state at rest under a constant input
    ``x[0]``: a signal that starts constant passes unchanged until it changes."""
    y = x.copy()
    if len(x) == 0:
        return y
    level = x[0]  # unit gain at 0 Hz: every section's input and output at rest
    for i in range(sections.shape[0]):
        b0, b1, b2, a1, a2 = sections[i, 0], sections[i, 1], sections[i, 2], sections[i, 4], sections[i, 5]
        gain = (b0 + b1 + b2) / (1.0 + a1 + a2)
        z1 = (b2 - a2 * gain) * level
        z0 = (b1 - a1 * gain) * level + z1
        for n in range(len(y)):
            u = y[n]
            out = b0 * u + z0
            z0 = b1 * u - a1 * out + z1
            z1 = b2 * u - a2 * out
            y[n] = out
        level *= gain
    return y
