"""A reference path built from a polyline (the concatenated lane shapes of a SUMO route).

SUMO gives lanes as polylines and no curvature. The path is a smooth curve through the
polyline's points, sampled every ~0.5 m, whose positions, heading and curvature are one
curve (measured in ``docs/SUMO.md``, ``tests/test_reference_path.py`` and
``tests/test_sparse_geometry.py``):

1. the heading of every polyline segment, placed at the segment's midpoint (a chord of an arc
   has exactly the arc's tangent direction at its midpoint; a segment longer than its
   neighbour holds its heading up to half the neighbour's length from their common point),
   unwrapped and interpolated linearly onto the 0.5 m grid;
2. a Savitzky-Golay filter of order 2 over a window of ``curvature_window`` metres gives the
   smooth heading (value) and curvature (first derivative); the ends are padded with the end
   headings, i.e. the path continues straight;
3. positions: the smooth heading integrated from the first point (trapezoidal rule). On an
   arc this is the arc through the points; where the curvature changes, the heading
   interpolated between chord midpoints turns early or late and the curve drifts from the
   points by up to the chord bulge L^2 / 8R;
4. re-anchoring: each point's distance from that curve along its normal, interpolated
   linearly and smoothed by a Savitzky-Golay filter over 3 (or, if the path then does not
   follow the points, 2) curvature windows (ANCHOR_WINDOW_FACTORS; its ends pinned), is the lateral offset d(s) that takes the curve back through the points; the
   offset curve's heading and curvature follow from d, d', d'' in closed form
   (:func:`_offset_curve`), so positions, heading and curvature stay consistent;
5. the samples are re-parametrised so that every point's foot lies at its polyline arc
   length: ``s`` is the route's arc length as SUMO counts it along the lanes (the true arc
   length of the smooth curve differs by the chords' shortfall, about L^2 / 24R^2);
6. ``curvature_rate`` is d(curvature)/ds [1/m^2] of the curvature, ``heading_rate`` the
   heading's own d(heading)/ds [1/m] (central differences of the samples). They differ where
   the curvature changes: the Savitzky-Golay value and derivative are two different kernels,
   so the curvature is not exactly the derivative of the heading (up to 4.7e-4 1/m on
   paper_circuit, 2.4 % of its largest curvature). The curvature (the smoothed second
   derivative, within 2 % of arcs' 1/R) is what controllers are given; the heading rate is the
   path's yaw rate per metre, which the state estimator needs (``psi_ref_dot = vx
   heading_rate``, :mod:`evaluator.sensing.estimation`). Deriving the curvature from the
   heading instead puts the value kernel's edge jumps (3 % on arcs) into it, and one
   fourth-order kernel for both overshoots on sparse lane points (0.0177 instead of 0.01 1/m
   on an R 100 m curve mapped every 10 m).

So the lateral error measured against the path holds no polyline component (no chord
ripple): inside arcs the path is off the true arc by at most half the chords' bulge L^2 / 8R
near the arc's ends and a quarter beyond the re-anchoring's reach (netconvert lanes, 1 m
points), and within 1.5 cm of arcs sampled every 50 m (bulge 0.29-0.54 m).

The window is chosen automatically unless given: 10 m, or three times the spacing of the
points on curves (90th percentile) when they are sparse (OpenStreetMap ways, junction lanes
with few points), at most 40 m; then narrower (NARROWER_WINDOWS) while a lane point lies more
than POINT_TOLERANCE from the path or a corner's radius exceeds a circle fitted to its lane
points by more than CORNER_TOLERANCE (:mod:`evaluator.road.fidelity`), so tight corners are
not flattened. With 10 m a curvature step is spread over 6.5 m (10 % to 90 %).

Projection walks from ``s_hint`` along the samples: the foot point at ``s`` is where the pose
lies on the path's normal, with the normal interpolated linearly between samples, so ``s`` is
continuous in the pose and :meth:`PolylinePath.pose_at` and :meth:`PolylinePath.project` are
exact inverses. ``s`` keeps increasing along the route (a sequence of lanes); a circuit driven
for several laps is a route that repeats its edges. Beyond both ends the path continues
straight along its end headings with zero curvature. The projection
(:mod:`evaluator.road.projection`) reads only the plain arrays of ``samples``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from evaluator.errors import ConfigError
from evaluator.road.path import PathPoint, wrap_angle
from evaluator.road.pchip import pchip
from evaluator.road.projection import project_on_samples, start_sample, value_at
from evaluator.road.savitzky_golay import savitzky_golay

SAMPLE_SPACING = 0.5
"""Target spacing of the path samples [m]."""
MIN_CURVATURE_WINDOW = 10.0
"""Narrowest Savitzky-Golay window [m]."""
MAX_CURVATURE_WINDOW = 40.0
"""Widest automatically chosen window [m]."""
WINDOW_PER_POINT_SPACING = 3.0
"""Automatic window = this many times the spacing of the polyline points on curves."""
CURVED_VERTEX_TURN = 1e-3
"""A polyline vertex turning by more than this [rad] lies on a curve."""
NARROWER_WINDOWS = (30.0, 20.0, 15.0, 10.0)
"""Windows [m] the automatic choice falls back to, in turn, while the path does not follow
the lane points (see :meth:`PolylinePath.from_points`)."""
CORNER_TOLERANCE = 0.05
"""A corner's radius may exceed the circle fit on its lane points by this share."""
POINT_TOLERANCE = 0.05
"""A lane point may lie this far [m] from the path."""
ANCHOR_WINDOW_FACTORS = (3.0, 2.0)
"""The re-anchoring offset is smoothed over this many curvature windows: the first, or the
second while the path does not follow the lane points."""
MERGE_DISTANCE = 0.01
"""Polyline points closer than this to the previous one are dropped [m]."""
SEARCH_WINDOW = 50.0
"""How far along ``s`` [m] a projection may walk from its hint."""


def _smoothstep(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smoothstep h(t) = 10t^3 - 15t^4 + 6t^5 and its first two derivatives."""
    return (t ** 3 * (10.0 - 15.0 * t + 6.0 * t * t),
            30.0 * t * t * (1.0 - t) ** 2,
            60.0 * t * (1.0 - t) * (1.0 - 2.0 * t))


@dataclass(frozen=True)
class LateralOffset:
    """Lateral offset ``d(s)`` [m] (left positive) of the reference from the lanes of the
    route, through ``points`` (route arc length [m], offset [m]).

    Between two points the offset follows a quintic smoothstep, so its slope and its second
    derivative are zero at every point (the offset path's curvature is continuous); before the
    first and after the last point it is constant.
    """

    points: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if len(self.points) < 1:
            raise ConfigError("lateral offset: needs at least one [s, offset] point")
        for i, point in enumerate(self.points):
            if len(point) != 2 or not all(math.isfinite(v) for v in point):
                raise ConfigError(f"lateral offset: point {i} must be two finite numbers [s, offset], got {point!r}")
            if i and point[0] <= self.points[i - 1][0]:
                raise ConfigError(f"lateral offset: point {i}: positions must increase strictly, got {point[0]!r}")

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Offset [m], its slope d'(s) [-] and d''(s) [1/m] at the route arc lengths ``s`` [m]."""
        s = np.asarray(s, dtype=float)
        ps = np.array([p[0] for p in self.points])
        pd = np.array([p[1] for p in self.points])
        d = np.interp(s, ps, pd)
        d1 = np.zeros_like(s)
        d2 = np.zeros_like(s)
        for (s0, v0), (s1, v1) in zip(self.points, self.points[1:]):
            inside = (s >= s0) & (s < s1)
            span = s1 - s0
            h, h1, h2 = _smoothstep((s[inside] - s0) / span)
            d[inside] = v0 + (v1 - v0) * h
            d1[inside] = (v1 - v0) * h1 / span
            d2[inside] = (v1 - v0) * h2 / span ** 2
        return d, d1, d2


def _merge_close_points(points: np.ndarray) -> np.ndarray:
    """Drop points closer than MERGE_DISTANCE to the previously kept one (the last point of
    the polyline is kept in place of the one before it)."""
    kept = [points[0]]
    for point in points[1:]:
        if math.dist(point, kept[-1]) >= MERGE_DISTANCE:
            kept.append(point)
    if len(kept) > 1 and math.dist(points[-1], kept[-1]) > 0.0:
        kept[-1] = points[-1]
    return np.array(kept)


def automatic_curvature_window(segment_lengths: np.ndarray, segment_headings: np.ndarray) -> float:
    """The widest Savitzky-Golay window [m] the automatic choice tries for a polyline with
    these segment lengths [m] and unwrapped headings [rad]: WINDOW_PER_POINT_SPACING times
    the 90th percentile of the spacing at vertices that turn (the shorter adjacent segment),
    within [MIN_CURVATURE_WINDOW, MAX_CURVATURE_WINDOW]."""
    turns = np.abs(np.diff(segment_headings))
    curved = turns > CURVED_VERTEX_TURN
    if not curved.any():
        return MIN_CURVATURE_WINDOW
    spacing = np.minimum(segment_lengths[:-1], segment_lengths[1:])[curved]
    window = WINDOW_PER_POINT_SPACING * float(np.percentile(spacing, 90))
    return round(min(max(window, MIN_CURVATURE_WINDOW), MAX_CURVATURE_WINDOW), 1)


def _grid_heading(points: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Unwrapped segment headings [rad] interpolated onto ``grid`` (arc lengths [m]).

    A segment's heading is placed at its midpoint when its neighbours are as long as it is;
    a segment longer than a neighbour holds its heading up to half the neighbour's length
    from their common point, so the turn at every point is spread over the spacing of the
    points around it (a long straight next to a densely sampled arc stays straight). Before
    the first and after the last midpoint the heading changes at the rate of the nearest ramp.
    """
    d = np.diff(points, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    nodes = np.concatenate(([0.0], np.cumsum(lengths)))
    headings = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    before = np.minimum(lengths, np.concatenate((lengths[:1], lengths[:-1])))
    after = np.minimum(lengths, np.concatenate((lengths[1:], lengths[-1:])))
    knots = np.column_stack((nodes[:-1] + 0.5 * before, nodes[1:] - 0.5 * after)).ravel()
    values = np.repeat(headings, 2)
    theta = np.interp(grid, knots, values)
    if len(headings) > 1:
        # Between the end points and the end segments' midpoints the turn goes on at the rate
        # of the nearest ramp (a route that ends inside a sampled curve keeps turning to its
        # end), scaled down by (neighbour / end segment length)^2 when the end segment is
        # the longer one (a long straight holds its heading, as above).
        for edge, inner, ramp, (end, neighbour) in ((grid < knots[0], 0, (1, 2), lengths[:2]),
                                                    (grid > knots[-1], -1, (-3, -2), lengths[:-3:-1])):
            rate = (values[ramp[1]] - values[ramp[0]]) / max(knots[ramp[1]] - knots[ramp[0]], 1e-9)
            theta[edge] = values[inner] + rate * min(1.0, neighbour / end) ** 2 * (grid[edge] - knots[inner])
    return theta


def _offset_curve(x: np.ndarray, y: np.ndarray, heading: np.ndarray, kappa0: np.ndarray, kappa0_rate: np.ndarray,
                  d: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, ...]:
    """The curve ``d`` [m] left of the curve (x, y, heading, curvature kappa0, its rate
    kappa0') given at its arc lengths s0, with d' = ``d1`` and d'' = ``d2``: its x, y [m],
    heading [rad], curvature [1/m] and ds/ds0 [-], all at s0.

    With A = 1 - kappa0 d and B = d' the shifted curve has ds/ds0 = sqrt(A^2 + B^2),
    heading heading0 + atan2(B, A) and curvature
    (kappa0 (A^2 + B^2) + A d'' + B (kappa0' d + kappa0 d')) / (A^2 + B^2)^(3/2).
    """
    a = 1.0 - kappa0 * d
    stretch = np.hypot(a, d1)
    curvature = (kappa0 * stretch ** 2 + a * d2 + d1 * (kappa0_rate * d + kappa0 * d1)) / stretch ** 3
    return (x - d * np.sin(heading), y + d * np.cos(heading), heading + np.arctan2(d1, a), curvature, stretch)


def _integrate_heading(heading: np.ndarray, step: float, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions x, y [m] of the curve from ``start`` with ``heading`` [rad] sampled every
    ``step`` [m] of arc length (trapezoidal rule)."""
    cos, sin = np.cos(heading), np.sin(heading)
    x = start[0] + np.concatenate(([0.0], np.cumsum(0.5 * (cos[1:] + cos[:-1]) * step)))
    y = start[1] + np.concatenate(([0.0], np.cumsum(0.5 * (sin[1:] + sin[:-1]) * step)))
    return x, y


def _anchor(points: np.ndarray, nodes: np.ndarray, grid: np.ndarray, x: np.ndarray, y: np.ndarray,
            heading: np.ndarray, curvature: np.ndarray, step: float, window: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lateral offset d [m] (left positive) that re-anchors the integrated curve (x, y,
    heading, curvature on ``grid``) to the polyline ``points`` (at arc lengths ``nodes``), with d' [-]
    and d'' [1/m]: each point's distance from the curve along its normal, interpolated
    linearly between the points and smoothed by a Savitzky-Golay filter (order 2) over
    ``window`` [m]."""
    h = np.interp(nodes, grid, heading)
    residual = (points[:, 1] - np.interp(nodes, grid, y)) * np.cos(h) - (points[:, 0] - np.interp(nodes, grid, x)) * np.sin(h)
    # Between two samples the curve bulges from their chord by kappa step^2 u (1 - u) / 2.
    u = np.clip(nodes / step - np.floor(nodes / step), 0.0, 1.0)
    residual += 0.5 * np.interp(nodes, grid, curvature) * step ** 2 * u * (1.0 - u)
    raw = np.interp(grid, nodes, residual)
    length = 2 * max(1, round(0.5 * window / step)) + 1
    if length > len(grid):
        length = len(grid) - (1 - len(grid) % 2)
    if length < 3:
        return raw, np.gradient(raw, step), np.zeros_like(raw)
    d, d1, d2 = (savitzky_golay(raw, length, 2, deriv=k, delta=step) for k in range(3))
    # Pin both ends to their points: blend the end errors out over the window (quintic smoothstep).
    span = min(window, grid[-1])
    for error, u, sign in ((raw[0] - d[0], grid / span, 1.0), (raw[-1] - d[-1], (grid[-1] - grid) / span, -1.0)):
        near = u < 1.0
        h, h1, h2 = _smoothstep(u[near])
        d[near] += error * (1.0 - h)
        d1[near] -= sign * error * h1 / span
        d2[near] -= error * h2 / span ** 2
    return d, d1, d2


def _match_arc_length(points: np.ndarray, nodes: np.ndarray, grid: np.ndarray, x: np.ndarray, y: np.ndarray,
                      heading: np.ndarray, curvature: np.ndarray) -> tuple[np.ndarray, ...]:
    """The curve (x, y, heading, curvature on ``grid``) re-parametrised so that the foot point
    of every polyline point lies at that point's polyline arc length (``nodes``): each
    point's distance along the tangent from the curve, interpolated monotonically (PCHIP),
    shifts where the samples are taken."""
    h = np.interp(nodes, grid, heading)
    along = (points[:, 0] - np.interp(nodes, grid, x)) * np.cos(h) + (points[:, 1] - np.interp(nodes, grid, y)) * np.sin(h)
    shift = pchip(nodes, along, grid) if len(nodes) > 2 else np.interp(grid, nodes, along)
    where = grid + shift
    # Beyond the ends the curve continues straight along its end headings.
    beyond = np.where(where < 0.0, where, np.where(where > grid[-1], where - grid[-1], 0.0))
    end_heading = np.where(where < 0.0, heading[0], heading[-1])
    return (np.interp(where, grid, x) + beyond * np.cos(end_heading), np.interp(where, grid, y) + beyond * np.sin(end_heading),
            np.interp(where, grid, heading), np.interp(where, grid, curvature))


def _savitzky_golay(theta: np.ndarray, spacing: float, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Smooth heading [rad] and curvature [1/m] of grid headings ``theta`` sampled every
    ``spacing`` [m]; order 2 over ``window`` [m]; padded with the end values."""
    half = max(1, round(0.5 * window / spacing))
    length = 2 * half + 1
    heading = savitzky_golay(theta, length, 2)
    curvature = savitzky_golay(theta, length, 2, deriv=1, delta=spacing)
    return heading, curvature


def _vertex_noise(points: np.ndarray, nodes: np.ndarray, grid: np.ndarray, curvature: np.ndarray) -> float:
    """Robust estimate [m] of the lateral scatter of the polyline's inner points: the sag of
    each point from the chord of its neighbours, less the sag the smooth curvature explains
    (kappa a b / 2), scaled from a second difference to one point."""
    if len(points) < 3:
        return 0.0
    a = points[1:-1] - points[:-2]
    chord = points[2:] - points[:-2]
    chord_length = np.hypot(chord[:, 0], chord[:, 1])
    sag = (chord[:, 0] * a[:, 1] - chord[:, 1] * a[:, 0]) / chord_length
    before = np.diff(nodes)[:-1]
    after = np.diff(nodes)[1:]
    kappa = np.interp(nodes[1:-1], grid, curvature)
    residual = sag + 0.5 * kappa * before * after
    mad = np.median(np.abs(residual - np.median(residual)))
    return float(1.4826 * mad / math.sqrt(1.5))


def _curvature_noise(pts: np.ndarray, nodes: np.ndarray, grid: np.ndarray, curvature: np.ndarray, step: float,
                     window: float) -> float:
    """RMS [1/m] of the curvature change caused by scattering every inner point sideways
    by the estimated point scatter (:func:`_vertex_noise`); a fixed-seed draw, so the same
    polyline always gives the same estimate."""
    scatter = _vertex_noise(pts, nodes, grid, curvature)
    if scatter == 0.0:
        return 0.0
    d = np.diff(pts, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    normal_heading = np.concatenate((heading[:1], 0.5 * (heading[:-1] + heading[1:]), heading[-1:]))
    shift = scatter * np.random.default_rng(0).standard_normal(len(pts))
    shift[[0, -1]] = 0.0
    moved = pts + shift[:, None] * np.column_stack((-np.sin(normal_heading), np.cos(normal_heading)))
    moved_nodes = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(moved, axis=0).T))))
    moved_grid = grid * (moved_nodes[-1] / nodes[-1])
    _, moved_curvature = _savitzky_golay(_grid_heading(moved, moved_grid), step, window)
    return float(np.sqrt(np.mean((moved_curvature - curvature) ** 2)))


class PolylinePath:
    """A reference path sampled every ``spacing`` [m] of arc length (see the module docstring).

    Build it with :meth:`from_points`; :meth:`with_offset` gives the path shifted by a
    :class:`LateralOffset`. Read-only arrays over the samples: ``s`` [m], ``x``, ``y`` [m],
    ``heading`` (unwrapped) [rad], ``curvature`` [1/m], ``curvature_rate`` d(curvature)/ds
    [1/m^2], ``heading_rate`` d(heading)/ds [1/m] (central differences), ``route_s`` the arc length of the route's lanes at each sample [m] (equal to
    ``s`` without a lateral offset). ``curvature_window`` [m] is the smoothing window and
    ``curvature_noise`` [1/m] the estimated scatter of ``curvature`` caused by the scatter of
    the polyline's points.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, heading: np.ndarray, curvature: np.ndarray, *,
                 spacing: float, curvature_window: float, curvature_noise: float = 0.0,
                 route_s: np.ndarray | None = None, search_window: float = SEARCH_WINDOW) -> None:
        n = len(x)
        if n < 2 or not all(len(a) == n for a in (y, heading, curvature)) or not spacing > 0:
            raise ConfigError(f"reference path: needs at least 2 samples of equal count and a positive spacing, "
                              f"got {n} samples and spacing {spacing!r}")
        self.spacing = float(spacing)
        self.length = self.spacing * (n - 1)
        self.curvature_window = float(curvature_window)
        self.curvature_noise = float(curvature_noise)
        self.s = self._frozen(np.arange(n) * self.spacing)
        self.x = self._frozen(x)
        self.y = self._frozen(y)
        self.heading = self._frozen(heading)
        self.curvature = self._frozen(curvature)
        self.curvature_rate = self._frozen(np.gradient(self.curvature, self.spacing))
        self.heading_rate = self._frozen(np.gradient(self.heading, self.spacing))
        self.route_s = self.s if route_s is None else self._frozen(route_s)
        self._window = max(1, math.ceil(search_window / self.spacing))
        self._per_metre = 1.0 / self.spacing
        self._last = n - 1
        self._xs = self.x.tolist()
        self._ys = self.y.tolist()
        self._cos = np.cos(self.heading).tolist()
        self._sin = np.sin(self.heading).tolist()
        self._kappa = self.curvature.tolist()
        self.samples = (self.x, self.y, self._frozen(np.cos(self.heading)), self._frozen(np.sin(self.heading)),
                        self.curvature)
        """``(x, y, cos heading, sin heading, curvature)`` over the samples, the arrays
        :func:`evaluator.road.projection.project_on_samples` reads."""
        self.walk_window = self._window
        """How many samples a projection may walk from its hint."""

    @staticmethod
    def _frozen(values: np.ndarray) -> np.ndarray:
        array = np.array(values, dtype=float)
        array.flags.writeable = False
        return array

    @classmethod
    def from_points(cls, points: Sequence[Sequence[float]] | np.ndarray, *, spacing: float = SAMPLE_SPACING,
                    curvature_window: float | None = None, search_window: float = SEARCH_WINDOW) -> "PolylinePath":
        """The path along a polyline of (x, y) ``points`` [m]; ``curvature_window`` [m]
        overrides the automatic window: :func:`automatic_curvature_window`, or the first of
        the NARROWER_WINDOWS with which the path follows the points (:meth:`_follows`); for
        each window the re-anchoring tries the ANCHOR_WINDOW_FACTORS in turn."""
        raw = np.asarray(points, dtype=float)
        if raw.ndim != 2 or raw.shape[1] != 2 or len(raw) < 2 or not np.isfinite(raw).all():
            raise ConfigError("reference path: needs at least two finite (x, y) points")
        if not (math.isfinite(spacing) and spacing > 0):
            raise ConfigError(f"reference path: spacing must be a positive number of metres, got {spacing!r}")
        pts = _merge_close_points(raw)
        d = np.diff(pts, axis=0)
        lengths = np.hypot(d[:, 0], d[:, 1])
        nodes = np.concatenate(([0.0], np.cumsum(lengths)))
        total = float(nodes[-1])
        if total < 2.0 * spacing:
            raise ConfigError(f"reference path: the polyline is {total:.3f} m long; it must be at least {2 * spacing} m")
        if curvature_window is None:
            widest = automatic_curvature_window(lengths, np.unwrap(np.arctan2(d[:, 1], d[:, 0])))
            windows = (widest,) + tuple(w for w in NARROWER_WINDOWS if w < widest)
        elif not (math.isfinite(curvature_window) and curvature_window >= 2.0 * spacing):
            raise ConfigError(f"reference path: curvature_window must be at least {2 * spacing} m, got {curvature_window!r}")
        else:
            windows = (curvature_window,)
        grid = np.linspace(0.0, total, math.ceil(total / spacing) + 1)
        theta = _grid_heading(pts, grid)
        tries = [(window, factor) for window in windows for factor in ANCHOR_WINDOW_FACTORS]
        for window, factor in tries:
            path = cls._smoothed(pts, nodes, grid, theta, window, factor * window, search_window)
            if (window, factor) == tries[-1] or path._follows(pts):
                break
        step = grid[1] - grid[0]
        _, curvature = _savitzky_golay(theta, step, window)
        path.curvature_noise = _curvature_noise(pts, nodes, grid, curvature, step, window)
        return path

    @classmethod
    def _smoothed(cls, pts: np.ndarray, nodes: np.ndarray, grid: np.ndarray, theta: np.ndarray, window: float,
                  anchor_window: float, search_window: float) -> "PolylinePath":
        """The path through ``pts`` (at arc lengths ``nodes``) from the grid headings
        ``theta`` smoothed over ``window`` [m], re-anchored over ``anchor_window`` [m] (the
        steps 2 to 5 of the module docstring), without its noise estimate."""
        step = grid[1] - grid[0]
        heading, curvature = _savitzky_golay(theta, step, window)
        x, y = _integrate_heading(heading, step, pts[0])
        offset = _anchor(pts, nodes, grid, x, y, heading, curvature, step, anchor_window)
        x, y, heading, curvature, _ = _offset_curve(x, y, heading, curvature, np.gradient(curvature, step), *offset)
        x, y, heading, curvature = _match_arc_length(pts, nodes, grid, x, y, heading, curvature)
        return cls(x, y, heading, curvature, spacing=step, curvature_window=window, search_window=search_window)

    def _follows(self, points: np.ndarray) -> bool:
        """Whether every lane point lies within POINT_TOLERANCE of the path and no corner's
        radius exceeds the circle fit on its lane points by more than CORNER_TOLERANCE."""
        from evaluator.road.fidelity import corners, point_distances

        if point_distances(self, points).max() > POINT_TOLERANCE:
            return False
        return all(not math.isfinite(c.fit_radius) or c.radius <= (1.0 + CORNER_TOLERANCE) * c.fit_radius
                   for c in corners(self, points))

    def with_offset(self, offset: LateralOffset) -> "PolylinePath":
        """This path shifted left by ``offset`` (a function of the route arc length), with the
        shifted curve's own arc length, heading and curvature.

        (:func:`_offset_curve`)."""
        if self.route_s is not self.s:
            raise ConfigError("reference path: a lateral offset applies to a route's path, not to an offset path")
        d, d1, d2 = offset.evaluate(self.s)
        a = 1.0 - self.curvature * d
        if a.min() <= 0.1:
            worst = int(np.argmin(a))
            raise ConfigError(f"lateral offset: {d[worst]:.2f} m at s = {self.s[worst]:.1f} m reaches the centre "
                              f"of the curve (radius {1.0 / abs(self.curvature[worst]):.1f} m)")
        x, y, heading, curvature, stretch = _offset_curve(self.x, self.y, self.heading, self.curvature,
                                                          self.curvature_rate, d, d1, d2)
        s_new = np.concatenate(([0.0], np.cumsum(0.5 * (stretch[1:] + stretch[:-1]) * self.spacing)))
        count = math.ceil(s_new[-1] / self.spacing)
        grid = np.linspace(0.0, s_new[-1], count + 1)
        return PolylinePath(np.interp(grid, s_new, x), np.interp(grid, s_new, y), np.interp(grid, s_new, heading),
                            np.interp(grid, s_new, curvature), spacing=s_new[-1] / count,
                            curvature_window=self.curvature_window, curvature_noise=self.curvature_noise,
                            route_s=np.interp(grid, s_new, self.s), search_window=self._window * self.spacing)

    def route_s_at(self, s: float | np.ndarray) -> float | np.ndarray:
        """Route arc length [m] at path arc length ``s`` [m]."""
        return np.interp(s, self.s, self.route_s)

    def s_at_route_s(self, route_s: float | np.ndarray) -> float | np.ndarray:
        """Path arc length [m] at route arc length ``route_s`` [m]."""
        return np.interp(route_s, self.route_s, self.s)

    def _segment(self, s: float) -> tuple[int, float]:
        """Sample index k and fraction u in [0, 1] with s = (k + u) spacing (0 <= s <= length)."""
        k = min(int(s / self.spacing), self._last - 1)
        return k, s / self.spacing - k

    def _tangent(self, k: int, u: float) -> tuple[float, float]:
        """Unit tangent interpolated linearly between samples k and k + 1 at fraction u."""
        tx = self._cos[k] + u * (self._cos[k + 1] - self._cos[k])
        ty = self._sin[k] + u * (self._sin[k + 1] - self._sin[k])
        norm = math.hypot(tx, ty)
        return tx / norm, ty / norm

    def pose_at(self, s: float, offset: float = 0.0) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad]) of the point ``offset`` [m] left of the path at arc
        length ``s`` [m]."""
        if s <= 0.0 or s >= self.length:
            k = 0 if s <= 0.0 else self._last
            tx, ty = self._cos[k], self._sin[k]
            along = s - k * self.spacing
            px, py = self._xs[k] + along * tx, self._ys[k] + along * ty
        else:
            k, u = self._segment(s)
            tx, ty = self._tangent(k, u)
            px = self._xs[k] + u * (self._xs[k + 1] - self._xs[k])
            py = self._ys[k] + u * (self._ys[k + 1] - self._ys[k])
        return px - offset * ty, py + offset * tx, wrap_angle(math.atan2(ty, tx))

    def curvature_at(self, s: float) -> float:
        """Curvature [1/m] at arc length ``s`` [m] (zero beyond the ends)."""
        if s < 0.0 or s > self.length:
            return 0.0
        k, u = self._segment(s)
        return self._kappa[k] + u * (self._kappa[k + 1] - self._kappa[k])

    def heading_rate_at(self, s: float) -> float:
        """d(heading)/ds [1/m] at arc length ``s`` [m], linear between samples (zero beyond the
        ends), the same law as the compiled loop's (:func:`evaluator.road.projection.value_at`)."""
        return float(value_at(self.heading_rate, self._per_metre, float(s)))

    def project(self, x: float, y: float, yaw: float, s_hint: float | None = None) -> PathPoint:
        """The pose (x [m], y [m], yaw [rad]) in the path frame.

        With ``s_hint`` (the previous ``s`` [m]) the foot point is searched by walking along
        the samples from the hint, at most SEARCH_WINDOW metres, so ``s`` follows the pose
        continuously even where the path passes close to itself. Without a hint the walk
        starts at the nearest sample (use a hint on paths that cross themselves).
        """
        if s_hint is None:
            k = min(int(np.argmin((self.x - x) ** 2 + (self.y - y) ** 2)), self._last - 1)
        else:
            k = start_sample(s_hint, self._per_metre, self._last)
        return PathPoint(*project_on_samples(*self.samples, self.spacing, self._window, k, x, y, yaw))
