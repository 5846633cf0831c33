"""Longitudinal speed profiles and the bounded-acceleration follower.

A profile is given as a mapping (from ``scenario.yaml`` or a campaign)::

    {type: constant, speed: 20}
    {type: time, points: [[t, v], ...]}          # piecewise linear in time [s] -> [m/s]
    {type: distance, points: [[s, v], ...]}      # piecewise linear in arc length [m] -> [m/s]
    {type: curvature_limited, max_lateral_acceleration: 3.0, min_speed: 5, max_speed: 30}

each with optional ``max_acceleration`` and ``max_deceleration`` [m/s^2] (defaults 2 and 3).
Distance-based targets (``distance``, ``curvature_limited``) are made reachable before they
are followed: a backward pass limits each speed so that the next one can be reached with
``max_deceleration``, a forward pass so that it can be reached with ``max_acceleration``
(on a 0.5 m grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numba import njit

from evaluator.errors import ConfigError
from evaluator.road.path import ReferencePath

PROFILE_TYPES = ("constant", "time", "distance", "curvature_limited")
GRID_STEP = 0.5
"""Arc-length grid of distance-based profiles [m]."""


@dataclass(frozen=True)
class SpeedProfile:
    """A validated speed profile (see the module docstring for the meaning of each field)."""

    type: str
    speed: float | None = None
    points: tuple[tuple[float, float], ...] = ()
    max_lateral_acceleration: float | None = None
    min_speed: float | None = None
    max_speed: float | None = None
    max_acceleration: float = 2.0
    max_deceleration: float = 3.0

    def target_on_grid(self, path: ReferencePath) -> tuple[np.ndarray, np.ndarray]:
        """Reachable target speed [m/s] on an arc-length grid [m] of ``path`` (distance-based
        types only)."""
        s = np.arange(0.0, path.length + GRID_STEP, GRID_STEP)
        if self.type == "distance":
            ps = np.array([p[0] for p in self.points])
            pv = np.array([p[1] for p in self.points])
            v = np.interp(s, ps, pv)
        elif self.type == "curvature_limited":
            kappa = np.abs(np.array([path.curvature_at(float(si)) for si in s]))
            with np.errstate(divide="ignore"):
                v = np.sqrt(self.max_lateral_acceleration / kappa)
            v = np.clip(v, self.min_speed, self.max_speed)
        else:
            raise ConfigError(f"speed profile of type {self.type!r} is not distance-based")
        return s, _reachable(v, GRID_STEP, self.max_acceleration, self.max_deceleration)

    def follower(self, path: ReferencePath) -> "SpeedFollower":
        """A follower of this profile along ``path``."""
        return SpeedFollower(self, path)

    def speed_along(self, s: np.ndarray, path: ReferencePath, dt: float = 0.01) -> np.ndarray:
        """The speed [m/s] the follower has when it passes each arc length in ``s`` [m]
        (increasing), driving along ``path`` without traffic from ``s[0]`` at t = 0."""
        s = np.asarray(s, dtype=float)
        if not s.size:
            return s
        follower = self.follower(path)
        t, pos = 0.0, float(s[0])
        vx = follower.initial_speed(pos)
        samples_s, samples_v = [pos], [vx]
        end = float(s[-1])
        while pos < end:
            vx_next = vx + follower.acceleration(t, pos, vx, dt) * dt
            pos += 0.5 * (vx + vx_next) * dt
            vx = vx_next
            t += dt
            samples_s.append(pos)
            samples_v.append(vx)
            if vx <= 0.0:
                raise ConfigError("speed profile: the vehicle stops before the end of the path")
        return np.interp(s, samples_s, samples_v)


# Follower kinds: how the target is read from the breakpoints.
CONSTANT, BY_TIME, BY_DISTANCE = 0, 1, 2


@njit(cache=True)
def _interpolate(xs: np.ndarray, ys: np.ndarray, x: float) -> float:
    """Piecewise-linear ``ys(x)`` through the breakpoints, held constant outside them."""
    i = np.searchsorted(xs, x, side="right")
    if i == 0:
        return ys[0]
    if i == len(xs):
        return ys[-1]
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


@njit(cache=True)
def follower_target(kind: int, xs: np.ndarray, vs: np.ndarray, speed: float, t: float, s: float) -> float:
    """Target speed [m/s] at time ``t`` [s] and arc length ``s`` [m]: ``speed`` for
    ``CONSTANT``, else interpolated in the breakpoints ``xs`` (time or distance) -> ``vs``."""
    if kind == CONSTANT:
        return speed
    return _interpolate(xs, vs, t if kind == BY_TIME else s)


@njit(cache=True)
def follower_acceleration(kind: int, xs: np.ndarray, vs: np.ndarray, speed: float, max_acceleration: float,
                          max_deceleration: float, t: float, s: float, vx: float, dt: float) -> float:
    """The constant acceleration [m/s^2] over the step from ``t`` to ``t + dt`` [s]:
    ``clip((v_target - vx)/dt, -max_deceleration, max_acceleration)``, the target taken one
    step ahead (at ``t + dt`` and ``s + vx dt``)."""
    wanted = follower_target(kind, xs, vs, speed, t + dt, s + vx * dt)
    return min(max((wanted - vx) / dt, -max_deceleration), max_acceleration)


@njit(cache=True)
def _reachable(v: np.ndarray, ds: float, acc: float, dec: float) -> np.ndarray:
    """``v`` [m/s] on a grid of ``ds`` [m] limited so that each speed can be reached from its
    neighbours with deceleration ``dec`` and acceleration ``acc`` [m/s^2] (compiled: one pass
    per run over thousands of grid points)."""
    v = v.copy()
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * dec * ds))
    for i in range(1, len(v)):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * acc * ds))
    return v


class SpeedFollower:
    """Follows a profile with bounded acceleration (:func:`follower_acceleration`); ``kind``,
    ``breakpoints``, ``speeds`` and ``constant`` are what the compiled law reads."""

    def __init__(self, profile: SpeedProfile, path: ReferencePath) -> None:
        self.profile = profile
        self.kind = {"constant": CONSTANT, "time": BY_TIME}.get(profile.type, BY_DISTANCE)
        self.constant = float(profile.speed) if profile.type == "constant" else math.nan
        if profile.type in ("distance", "curvature_limited"):
            self.breakpoints, self.speeds = profile.target_on_grid(path)
        elif profile.type == "time":
            self.breakpoints = np.array([p[0] for p in profile.points])
            self.speeds = np.array([p[1] for p in profile.points])
        else:
            self.breakpoints = self.speeds = np.zeros(1)

    def target(self, t: float, s: float) -> float:
        """Target speed [m/s] at time ``t`` [s] and arc length ``s`` [m]."""
        return follower_target(self.kind, self.breakpoints, self.speeds, self.constant, t, s)

    def initial_speed(self, s: float) -> float:
        """Speed at the start [m/s]: the target at t = 0 and ``s``."""
        return self.target(0.0, s)

    def acceleration(self, t: float, s: float, vx: float, dt: float) -> float:
        """The constant acceleration [m/s^2] over the step from ``t`` to ``t + dt`` [s]."""
        p = self.profile
        return follower_acceleration(self.kind, self.breakpoints, self.speeds, self.constant, p.max_acceleration,
                                     p.max_deceleration, t, s, vx, dt)


def _number(spec: Mapping[str, Any], key: str, where: str, *, positive: bool = True) -> float:
    value = spec[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: {key} must be a number, got {value!r}")
    if positive and value <= 0:
        raise ConfigError(f"{where}: {key} must be > 0, got {value!r}")
    return float(value)


_REQUIRED_KEYS = {
    "constant": {"speed"},
    "time": {"points"},
    "distance": {"points"},
    "curvature_limited": {"max_lateral_acceleration", "min_speed", "max_speed"},
}
_COMMON = {"type", "max_acceleration", "max_deceleration"}


def parse_speed_profile(spec: Any, where: str) -> SpeedProfile:
    """Validate a speed-profile mapping; ``where`` names the file and key for error messages."""
    if not isinstance(spec, Mapping):
        raise ConfigError(f"{where}: a speed profile must be a mapping with a 'type', got {spec!r}")
    kind = spec.get("type")
    if kind not in PROFILE_TYPES:
        raise ConfigError(f"{where}.type: {kind!r} is not a speed profile type; allowed: {', '.join(PROFILE_TYPES)}")
    required = _REQUIRED_KEYS[kind]
    for key in spec:
        if key not in required | _COMMON:
            raise ConfigError(f"{where}.{key}: unknown key for a {kind!r} profile; allowed: {', '.join(sorted(required | _COMMON))}")
    for key in sorted(required):
        if key not in spec:
            raise ConfigError(f"{where}: a {kind!r} profile needs {key!r}")
    fields: dict[str, Any] = {"type": kind}
    for key in ("max_acceleration", "max_deceleration"):
        if key in spec:
            fields[key] = _number(spec, key, where)
    if kind == "constant":
        fields["speed"] = _number(spec, "speed", where)
    elif kind in ("time", "distance"):
        fields["points"] = _parse_points(spec["points"], f"{where}.points")
    else:
        for key in ("max_lateral_acceleration", "min_speed", "max_speed"):
            fields[key] = _number(spec, key, where)
        if fields["min_speed"] > fields["max_speed"]:
            raise ConfigError(f"{where}: min_speed {fields['min_speed']} exceeds max_speed {fields['max_speed']}")
    return SpeedProfile(**fields)


def _parse_points(points: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(points, (list, tuple)) or len(points) < 1:
        raise ConfigError(f"{where}: must be a non-empty list of [position, speed] pairs")
    parsed = []
    for i, point in enumerate(points):
        if (not isinstance(point, (list, tuple)) or len(point) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in point)):
            raise ConfigError(f"{where}[{i}]: must be a pair of numbers [position, speed], got {point!r}")
        if point[1] <= 0:
            raise ConfigError(f"{where}[{i}]: speed must be > 0, got {point[1]!r}")
        if parsed and point[0] <= parsed[-1][0]:
            raise ConfigError(f"{where}[{i}]: positions must increase strictly")
        parsed.append((float(point[0]), float(point[1])))
    return tuple(parsed)


@dataclass(frozen=True)
class IDMParams:
    """Intelligent Driver Model (Treiber, Hennecke, Helbing, Phys. Rev. E 62, 2000):
    ``min_gap`` s0 [m], ``time_headway`` T [s], ``exponent`` delta [-]; the maximum
    acceleration and comfortable deceleration are those of the speed profile."""

    min_gap: float = 2.0
    time_headway: float = 1.5
    exponent: float = 4.0


def idm_acceleration(vx: float, desired: float, gap: float, leader_speed: float,
                     accel: float, decel: float, idm: IDMParams = IDMParams()) -> float:
    """IDM acceleration [m/s^2] behind a leader ``gap`` [m] ahead driving at ``leader_speed``
    [m/s], towards the ``desired`` speed [m/s] (:func:`idm_law`)."""
    return idm_law(vx, desired, gap, leader_speed, accel, decel, idm.min_gap, idm.time_headway, idm.exponent)


@njit(cache=True)
def idm_law(vx: float, desired: float, gap: float, leader_speed: float, accel: float, decel: float,
            min_gap: float, time_headway: float, exponent: float) -> float:
    """IDM acceleration [m/s^2] (Treiber et al. 2000, eqs. 1-2) with the fields of
    :class:`IDMParams` as floats."""
    closing = vx - leader_speed
    wanted_gap = min_gap + max(0.0, vx * time_headway + vx * closing / (2.0 * math.sqrt(accel * decel)))
    free = 1.0 - (vx / max(desired, 0.1)) ** exponent
    return accel * (free - (wanted_gap / max(gap, 0.01)) ** 2)
