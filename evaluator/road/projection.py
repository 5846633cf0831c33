"""Projection of a pose onto a sampled reference path, as one numba-compiled law.

:meth:`evaluator.road.reference_path.PolylinePath.project` and the compiled inner loop
(:mod:`evaluator.segment`) both call :func:`project_on_samples`. The path is given by its
samples every ``spacing`` [m]: positions ``xs, ys`` [m], unit tangents ``cs, sn`` (cos and sin
of the heading) and curvatures ``kappa`` [1/m]. The walk starts at sample ``k`` and goes at
most ``window`` samples; the foot point is where the pose lies on the path's normal, with the
normal interpolated linearly between samples. Beyond both ends the path continues straight
along its end headings with zero curvature.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def start_sample(s_hint: float, per_metre: float, last: int) -> int:
    """The sample a walk starts from for the hint ``s_hint`` [m] (``per_metre`` samples per m)."""
    k = int(s_hint * per_metre) if s_hint > 0.0 else 0
    return min(k, last - 1)


@njit(cache=True)
def value_at(values: np.ndarray, per_metre: float, s: float) -> float:
    """``values`` over the samples (``per_metre`` samples per m) at ``s`` [m], linear between
    samples and zero beyond both ends (as the curvature: the path continues straight)."""
    last = len(values) - 1
    position = s * per_metre
    if position < 0.0 or position > last:
        return 0.0
    k = min(int(position), last - 1)
    u = position - k
    return values[k] + u * (values[k + 1] - values[k])


@njit(cache=True)
def _beyond_end(xs: np.ndarray, ys: np.ndarray, cs: np.ndarray, sn: np.ndarray, spacing: float, k: int,
                x: float, y: float, yaw: float) -> tuple[float, float, float, float, float]:
    """Projection onto the straight continuation of the path beyond sample ``k`` (0 or last)."""
    tx, ty = cs[k], sn[k]
    rx, ry = x - xs[k], y - ys[k]
    heading = (math.atan2(ty, tx) + math.pi) % (2.0 * math.pi) - math.pi
    return (k * spacing + rx * tx + ry * ty, ry * tx - rx * ty,
            (yaw - heading + math.pi) % (2.0 * math.pi) - math.pi, heading, 0.0)


@njit(cache=True)
def project_on_samples(xs: np.ndarray, ys: np.ndarray, cs: np.ndarray, sn: np.ndarray, kappa: np.ndarray,
                       spacing: float, window: int, k: int, x: float, y: float,
                       yaw: float) -> tuple[float, float, float, float, float]:
    """``(s, lateral_error, heading_error, heading, curvature)`` [m, m, rad, rad, 1/m] of the
    pose (x [m], y [m], yaw [rad]), walking from sample ``k`` (see the module docstring)."""
    last = len(xs) - 1
    if k > last - 1:
        k = last - 1
    g = (x - xs[k]) * cs[k] + (y - ys[k]) * sn[k]
    if g < 0.0:
        low = k - window if k > window else 0
        while k > low and g < 0.0:
            k -= 1
            g = (x - xs[k]) * cs[k] + (y - ys[k]) * sn[k]
        if k == 0 and g < 0.0:
            return _beyond_end(xs, ys, cs, sn, spacing, 0, x, y, yaw)
    else:
        high = k + window if k + window < last - 1 else last - 1
        while k < high:
            j = k + 1
            if (x - xs[j]) * cs[j] + (y - ys[j]) * sn[j] < 0.0:
                break
            k = j
        if k == last - 1 and (x - xs[last]) * cs[last] + (y - ys[last]) * sn[last] >= 0.0:
            return _beyond_end(xs, ys, cs, sn, spacing, last, x, y, yaw)
    # Foot point on segment k: (P - p(u)) . t(u) = 0 with p and t linear in u: a u^2 + b u + c = 0.
    x0, y0, c0, s0 = xs[k], ys[k], cs[k], sn[k]
    dx, dy, dc, ds = xs[k + 1] - x0, ys[k + 1] - y0, cs[k + 1] - c0, sn[k + 1] - s0
    ax, ay = x - x0, y - y0
    c = ax * c0 + ay * s0
    b = ax * dc + ay * ds - (dx * c0 + dy * s0)
    a = -(dx * dc + dy * ds)
    root = b * b - 4.0 * a * c
    denominator = math.sqrt(root) - b if root > 0.0 else -b
    u = 2.0 * c / denominator if denominator > 0.0 else 1.0
    if u < 0.0:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    tx, ty = c0 + u * dc, s0 + u * ds
    norm = math.sqrt(tx * tx + ty * ty)
    tx, ty = tx / norm, ty / norm
    heading = math.atan2(ty, tx)
    if heading >= math.pi:
        heading -= 2.0 * math.pi
    curvature = kappa[k] + u * (kappa[k + 1] - kappa[k])
    return ((k + u) * spacing, (ay - u * dy) * tx - (ax - u * dx) * ty,
            (yaw - heading + math.pi) % (2.0 * math.pi) - math.pi, heading, curvature)
