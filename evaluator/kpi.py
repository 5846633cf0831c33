"""Key performance indicators: pure functions of a trajectory, one registry.

A trajectory is a :class:`pandas.DataFrame` with one row per controller step and the logged
columns in SI units (``t`` [s], ``lateral_error`` [m], ``steer`` [rad], ``ay`` [m/s^2], ...).
Every KPI in :data:`KPIS` is a function ``(trajectory, settings) -> float``;
:func:`compute_kpis` evaluates all of them, in registry order, after an optional evaluation
window. The names are the ``kpis.csv`` columns; :data:`FAILURE_KPIS` adds the time and
distance a failed run ran (:func:`failure_kpis`) and :data:`RUN_KPIS` the two columns taken
from run metadata (:func:`run_kpis`).

Conventions shared by all KPIs:

- Time comes from the ``t`` column, which must be strictly increasing; the step need not be
  uniform. Mean values are time-weighted with trapezoid weights, so an RMS is
  ``sqrt(integral y^2 dt / duration)`` and a percentile is a share of time.
- The filter and spectrum KPIs first resample linearly onto a uniform grid at the median step.
- A trajectory with fewer than two rows, or without a column a KPI needs, gives NaN for it (a
  run that fails early still gets a row). NaN in a state signal propagates into the KPI; in the
  measured signals ``gap_leader``, ``ttc`` and ``controller_time`` it means "no value at this
  step" and is skipped.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from evaluator.errors import ConfigError
from evaluator.lowpass import butterworth_sections, lowpass_from_rest
from evaluator.validation import require_positive
from evaluator.vehicle.params import GRAVITY

CHATTERING_SEGMENT_PERIODS = 10.0
"""Welch segment length of the chattering index, in periods of its cut-off frequency (a
frequency resolution of a tenth of the cut-off)."""

STEER_ACTIVITY_FLOOR = 1e-6
"""RMS of the detrended steering angle [rad] below which there is no steering activity and the
chattering index is 0."""


@dataclass(frozen=True)
class KpiSettings:
    """Settings of the KPIs; record them with the results (:meth:`record`).

    Attributes
    ----------
    lateral_bound : safe-driving bound on |lateral error| [m] (Tagne et al.: 25 cm).
    chattering_cutoff : frequency above which steering energy counts as chattering [Hz].
    iso_cutoff : cut-off (-3 dB) frequency of the lateral-acceleration low-pass [Hz].
    iso_order : order of that Butterworth low-pass [-] (UN R79 03 series, Suppl. 2: fourth).
    iso_jerk_window : length of the moving average of the lateral jerk [s] (UN R79: 0.5 s).
    """

    lateral_bound: float = 0.25
    chattering_cutoff: float = 2.0
    iso_cutoff: float = 0.5
    iso_order: int = 4
    iso_jerk_window: float = 0.5

    def __post_init__(self) -> None:
        require_positive("KPI settings", lateral_bound=self.lateral_bound, chattering_cutoff=self.chattering_cutoff,
                         iso_cutoff=self.iso_cutoff, iso_jerk_window=self.iso_jerk_window)
        if isinstance(self.iso_order, bool) or not isinstance(self.iso_order, numbers.Integral) or self.iso_order < 1:
            raise ConfigError(f"KPI settings: iso_order must be a positive integer, got {self.iso_order!r}")

    def record(self) -> dict[str, float | int | str]:
        """The settings and the fixed method choices, as a flat mapping for the run manifest."""
        return {
            **dataclasses.asdict(self),
            "iso_filter": "causal Butterworth low-pass, starting in steady state at the first sample",
            "chattering_spectrum": (f"Welch, Hann window, 50 % overlap, linear detrend per segment, "
                                    f"segments of {CHATTERING_SEGMENT_PERIODS:g} cut-off periods"),
        }


@dataclass(frozen=True)
class KpiDef:
    """One KPI: its column ``name``, ``unit`` ("-" when dimensionless), a one-line
    ``description``, the ``function`` that computes it, the trajectory ``columns`` it needs
    (for :data:`RUN_KPIS`: the run metadata it takes), and whether it measures wall-clock time
    (``wall_clock``: such columns differ between identical runs)."""

    name: str
    unit: str
    description: str
    function: Callable[..., float]
    columns: tuple[str, ...]
    wall_clock: bool = False

    def evaluate(self, trajectory: pd.DataFrame, settings: KpiSettings) -> float:
        """The KPI of ``trajectory``, NaN with fewer than two rows or a missing column."""
        if len(trajectory) < 2 or not all(column in trajectory.columns for column in self.columns):
            return math.nan
        return float(self.function(trajectory, settings))


# --- helpers -------------------------------------------------------------------------------


def _values(trajectory: pd.DataFrame, column: str) -> np.ndarray:
    return trajectory[column].to_numpy(dtype=float)


def _time_weights(t: np.ndarray) -> np.ndarray:
    """Trapezoid weights [s]: half of each adjacent step, summing to the duration."""
    half_steps = np.diff(t) / 2.0
    weights = np.zeros_like(t)
    weights[:-1] += half_steps
    weights[1:] += half_steps
    return weights


def _time_rms(t: np.ndarray, y: np.ndarray) -> float:
    return math.sqrt(np.average(y**2, weights=_time_weights(t)))


def _max_abs(trajectory: pd.DataFrame, column: str) -> float:
    return float(np.max(np.abs(_values(trajectory, column))))


def _finite_min(trajectory: pd.DataFrame, column: str) -> float:
    """Smallest finite value, inf when there is none."""
    values = _values(trajectory, column)
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else math.inf


def _episodes(trajectory: pd.DataFrame, column: str) -> float:
    """Number of episodes of a 0/1 flag: rising edges, plus one if it is set at the start."""
    on = np.nan_to_num(_values(trajectory, column)) != 0
    return float(np.count_nonzero(on[1:] & ~on[:-1]) + on[0])


def _share_above(y: np.ndarray, level: float) -> np.ndarray:
    """Share of each step during which ``y``, linear between samples, exceeds ``level``."""
    low = np.minimum(y[:-1], y[1:])
    high = np.maximum(y[:-1], y[1:])
    crossing = (low <= level) & (level < high)
    return np.divide(high - level, high - low, out=(low > level).astype(float), where=crossing)


def _steer_rate(trajectory: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Steering rate [rad/s] over each step, and the steps [s]."""
    dt = np.diff(_values(trajectory, "t"))
    return np.diff(_values(trajectory, "steer")) / dt, dt


def _uniform(trajectory: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """``column`` resampled linearly onto a uniform grid at the median step: (t, values)."""
    t = _values(trajectory, "t")
    step = float(np.median(np.diff(t)))
    count = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    grid = t[0] + step * np.arange(count)
    return grid, np.interp(grid, t, _values(trajectory, column))


def _welch_density(y: np.ndarray, sample_rate: float, segment: int) -> tuple[np.ndarray, np.ndarray]:
    """Welch's one-sided power spectral density of ``y`` sampled at ``sample_rate`` [Hz]:
    (frequencies [Hz], density [unit^2/Hz]).

    Segments of ``segment`` samples overlapping by ``segment // 2`` (the samples after the last
    whole segment unused), each detrended by its least-squares line, weighted by the periodic
    Hann window ``w`` and transformed; the density is the mean over the segments of
    ``|FFT|^2 / (sample_rate sum(w^2))``, doubled except at 0 Hz and the Nyquist frequency.
    This is ``scipy.signal.welch(y, sample_rate, "hann", segment, segment // 2,
    detrend="linear")`` (tests/test_kpi.py compares them), with all segments detrended and
    transformed at once: scipy detrends one segment at a time by a least-squares solve, 3 of
    the 3.5 ms of a 90 s run's KPIs.
    """
    segments = np.lib.stride_tricks.sliding_window_view(y, segment)[::segment - segment // 2]
    offsets = np.arange(segment) - (segment - 1) / 2.0
    slopes = segments @ offsets / (offsets @ offsets)
    detrended = segments - segments.mean(axis=1, keepdims=True) - slopes[:, np.newaxis] * offsets
    window = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(segment) / segment)
    spectra = np.fft.rfft(detrended * window, axis=1)
    density = np.mean(spectra.real**2 + spectra.imag**2, axis=0) / (sample_rate * np.sum(window**2))
    density[1:(segment + 1) // 2] *= 2.0  # the one-sided density; an even segment's last bin is the Nyquist one
    return np.fft.rfftfreq(segment, 1.0 / sample_rate), density


def _iso_lateral_acceleration(trajectory: pd.DataFrame, settings: KpiSettings) -> tuple[np.ndarray, np.ndarray]:
    """``ay`` low-pass filtered as UN R79 prescribes: (uniform t [s], filtered ay [m/s^2]).

    UN R79 (03 series, Supplement 2, ACSF tests) filters the raw lateral acceleration with "a
    fourth order Butterworth filter with a cut-off frequency of 0.5 Hz" and asks for a sampling
    rate of at least 100 Hz; the phase is not specified. Here: a causal Butterworth filter of
    ``settings.iso_order`` with its -3 dB point at ``settings.iso_cutoff`` (bilinear transform
    with pre-warping) on the resampled signal, started in steady state at the first sample so
    that a window starting in a curve has no start-up transient. Causal rather than
    forward-backward: a zero-phase pass squares the magnitude response (twice the order, -6 dB
    at the cut-off), which is no longer the filter the regulation names, and it needs padding
    at the ends. The cost, a delay of under a second, does not change a maximum. The values
    are NaN when the cut-off is not below the Nyquist frequency.
    """
    t, ay = _uniform(trajectory, "ay")
    sample_rate = 1.0 / (t[1] - t[0])
    if settings.iso_cutoff >= sample_rate / 2.0:
        return t, np.full_like(ay, math.nan)
    return t, lowpass_from_rest(_iso_filter(settings.iso_order, settings.iso_cutoff, sample_rate), ay)


@functools.lru_cache(maxsize=16)
def _iso_filter(order: int, cutoff: float, sample_rate: float) -> np.ndarray:
    """Second-order sections of the Butterworth low-pass of :func:`_iso_lateral_acceleration`
    (``order``, -3 dB at ``cutoff`` [Hz], sampled at ``sample_rate`` [Hz]; read-only).
    Cached: both UN R79 KPIs of every run need the same one."""
    sections = butterworth_sections(order, cutoff, sample_rate)
    sections.flags.writeable = False
    return sections


# --- KPIs of the trajectory ----------------------------------------------------------------


def max_abs_lateral_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |lateral_error| [m]."""
    return _max_abs(trajectory, "lateral_error")


def rms_lateral_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of lateral_error [m]: sqrt(integral e^2 dt / duration)."""
    return _time_rms(_values(trajectory, "t"), _values(trajectory, "lateral_error"))


def p95_abs_lateral_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """95th percentile of |lateral_error| over time [m]: the smallest sample value that
    |e| does not exceed for at least 95 % of the time (trapezoid weights, inverted CDF)."""
    t = _values(trajectory, "t")
    return float(np.quantile(np.abs(_values(trajectory, "lateral_error")), 0.95,
                             weights=_time_weights(t), method="inverted_cdf"))


def time_over_lateral_bound(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time with |lateral_error| > ``settings.lateral_bound`` [s], the error taken linear
    between samples (crossings interpolated)."""
    t = _values(trajectory, "t")
    error = _values(trajectory, "lateral_error")
    share = _share_above(error, settings.lateral_bound) + _share_above(-error, settings.lateral_bound)
    return float(np.sum(np.diff(t) * share))


def max_abs_heading_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |heading_error| [rad]."""
    return _max_abs(trajectory, "heading_error")


def rms_heading_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of heading_error [rad]."""
    return _time_rms(_values(trajectory, "t"), _values(trajectory, "heading_error"))


def max_abs_yaw_rate_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |yaw_rate - yaw_rate_ref| [rad/s]."""
    return float(np.max(np.abs(_values(trajectory, "yaw_rate") - _values(trajectory, "yaw_rate_ref"))))


def max_abs_sideslip(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |beta|, the true sideslip angle at the centre of gravity [rad]."""
    return _max_abs(trajectory, "beta")


def max_abs_steer(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |steer|, the road-wheel angle after the actuator [rad]."""
    return _max_abs(trajectory, "steer")


def max_abs_steer_rate(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |d steer / dt| [rad/s], finite differences between consecutive rows."""
    rate, _ = _steer_rate(trajectory)
    return float(np.max(np.abs(rate)))


def rms_steer_rate(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """RMS of the finite-difference steering rate, weighted by each step's duration [rad/s]."""
    rate, dt = _steer_rate(trajectory)
    return math.sqrt(np.average(rate**2, weights=dt))


def steer_total_variation(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Total variation of steer, sum of |steer[k+1] - steer[k]| [rad]."""
    return float(np.sum(np.abs(np.diff(_values(trajectory, "steer")))))


def steer_chattering_index(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Share of the steering-angle energy above ``settings.chattering_cutoff`` [-], in [0, 1].

    ``steer`` is resampled onto a uniform grid (median step) and its power spectral density
    estimated with Welch's method: Hann window, segments of ``CHATTERING_SEGMENT_PERIODS``
    cut-off periods (the whole record when shorter), 50 % overlap, each segment linearly
    detrended (so a steady cornering angle or a slow ramp is not counted). The index is the sum
    of the density over frequencies strictly above the cut-off divided by its sum over all
    frequencies. It is 0 when the detrended RMS is below ``STEER_ACTIVITY_FLOOR``, and NaN when
    the record is shorter than one cut-off period or the Nyquist frequency is not above the
    cut-off.
    """
    t, steer = _uniform(trajectory, "steer")
    step = t[1] - t[0]
    cutoff = settings.chattering_cutoff
    if cutoff >= 0.5 / step or t.size * step < 1.0 / cutoff:
        return math.nan
    segment = min(t.size, round(CHATTERING_SEGMENT_PERIODS / (cutoff * step)))
    frequency, density = _welch_density(steer, 1.0 / step, segment)
    total = np.sum(density)
    if total * (frequency[1] - frequency[0]) <= STEER_ACTIVITY_FLOOR**2:
        return 0.0
    return float(np.sum(density[frequency > cutoff]) / total)


def max_abs_lateral_acceleration(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |ay| after the UN R79 low-pass [m/s^2].

    ``ay`` (at the centre of gravity) is filtered by a causal Butterworth low-pass of order
    ``settings.iso_order`` (default 4) with cut-off ``settings.iso_cutoff`` (default 0.5 Hz),
    see :func:`_iso_lateral_acceleration`; NaN when the sampling is too coarse for the cut-off.
    """
    _, filtered = _iso_lateral_acceleration(trajectory, settings)
    return float(np.max(np.abs(filtered)))


def max_abs_lateral_jerk(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |lateral jerk| as UN R79 defines it [m/s^3].

    The jerk is the moving average over ``settings.iso_jerk_window`` W (default 0.5 s) of the
    time derivative of the filtered lateral acceleration (as in
    :func:`max_abs_lateral_acceleration`), which is exactly ``(ay_f(t) - ay_f(t - W)) / W``;
    it is evaluated at every grid time with a full window behind it. NaN when the record is
    shorter than W.
    """
    t, filtered = _iso_lateral_acceleration(trajectory, settings)
    window = settings.iso_jerk_window
    ends = t[t >= t[0] + window]
    if ends.size == 0:
        return math.nan
    jerk = (np.interp(ends, t, filtered) - np.interp(ends - window, t, filtered)) / window
    return float(np.max(np.abs(jerk)))


def max_abs_longitudinal_acceleration(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |ax|, the longitudinal acceleration of the centre of gravity [m/s^2]."""
    return _max_abs(trajectory, "ax")


def max_friction_utilisation(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest combined acceleration over the friction limit, ``sqrt(ax^2 + ay^2) / (mu g)``
    [-] (the friction circle of :mod:`evaluator.longitudinal`; above 1 the tyres are asked
    for more than the road gives)."""
    combined = np.hypot(_values(trajectory, "ax"), _values(trajectory, "ay"))
    return float(np.max(combined / (_values(trajectory, "mu") * GRAVITY)))


def max_abs_longitudinal_jerk(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Largest |d ax / dt| [m/s^3], finite differences between consecutive rows (unfiltered:
    a step of the demanded acceleration shows as its size over one step)."""
    return float(np.max(np.abs(np.diff(_values(trajectory, "ax")) / np.diff(_values(trajectory, "t")))))


def rms_sideslip(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of the true sideslip ``beta`` [rad], the scale of
    :func:`rms_sideslip_estimate_error`."""
    return _time_rms(_values(trajectory, "t"), _values(trajectory, "beta"))


def rms_lateral_error_rate(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of the true lateral-error rate [m/s], the scale of
    :func:`rms_lateral_error_rate_estimate_error`."""
    return _time_rms(_values(trajectory, "t"), _values(trajectory, "lateral_error_rate"))


def rms_sideslip_estimate_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of ``meas_beta - beta`` [rad]: the sideslip the controller was given
    (estimated, or the delayed truth) against the true sideslip of the same row, so the
    sensing delay counts; 0 with ideal sensing."""
    return _time_rms(_values(trajectory, "t"), _values(trajectory, "meas_beta") - _values(trajectory, "beta"))


def rms_lateral_error_rate_estimate_error(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Time-weighted RMS of ``meas_lateral_error_rate - lateral_error_rate`` [m/s], counted
    like :func:`rms_sideslip_estimate_error`."""
    return _time_rms(_values(trajectory, "t"),
                     _values(trajectory, "meas_lateral_error_rate") - _values(trajectory, "lateral_error_rate"))


def lane_departure_count(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Number of lane departures [-]: entries of ``lane_departure`` into the set state, a
    departure already under way at the first row counting as one."""
    return _episodes(trajectory, "lane_departure")


def collision_count(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Number of collisions [-]: entries of ``collision`` into the set state, counted like
    :func:`lane_departure_count`."""
    return _episodes(trajectory, "collision")


def min_gap_to_leader(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Smallest ``gap_leader`` [m] over the rows with a leader; inf when there never is one."""
    return _finite_min(trajectory, "gap_leader")


def min_time_to_collision(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Smallest finite ``ttc`` [s]; inf when the ego never closes in on a leader."""
    return _finite_min(trajectory, "ttc")


def mean_controller_time(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Mean wall time of one controller call [s], over the rows with a timed call."""
    values = _values(trajectory, "controller_time")
    timed = values[np.isfinite(values)]
    return float(np.mean(timed)) if timed.size else math.nan


def max_controller_time(trajectory: pd.DataFrame, settings: KpiSettings) -> float:
    """Longest wall time of one controller call [s], over the rows with a timed call."""
    values = _values(trajectory, "controller_time")
    timed = values[np.isfinite(values)]
    return float(np.max(timed)) if timed.size else math.nan


_LATERAL = ("t", "lateral_error")
_STEER = ("t", "steer")

KPIS: dict[str, KpiDef] = {kpi.name: kpi for kpi in (
    KpiDef("max_abs_lateral_error", "m", "largest |lateral error|", max_abs_lateral_error, _LATERAL),
    KpiDef("rms_lateral_error", "m", "time-weighted RMS lateral error", rms_lateral_error, _LATERAL),
    KpiDef("p95_abs_lateral_error", "m", "95th percentile over time of |lateral error|",
           p95_abs_lateral_error, _LATERAL),
    KpiDef("time_over_lateral_bound", "s", "time with |lateral error| over the safety bound",
           time_over_lateral_bound, _LATERAL),
    KpiDef("max_abs_heading_error", "rad", "largest |heading error|", max_abs_heading_error, ("heading_error",)),
    KpiDef("rms_heading_error", "rad", "time-weighted RMS heading error", rms_heading_error,
           ("t", "heading_error")),
    KpiDef("max_abs_yaw_rate_error", "rad/s", "largest |yaw rate - reference yaw rate|",
           max_abs_yaw_rate_error, ("yaw_rate", "yaw_rate_ref")),
    KpiDef("max_abs_sideslip", "rad", "largest |sideslip angle beta|", max_abs_sideslip, ("beta",)),
    KpiDef("max_abs_steer", "rad", "largest |road-wheel steering angle|", max_abs_steer, ("steer",)),
    KpiDef("max_abs_steer_rate", "rad/s", "largest |steering rate|", max_abs_steer_rate, _STEER),
    KpiDef("rms_steer_rate", "rad/s", "time-weighted RMS steering rate", rms_steer_rate, _STEER),
    KpiDef("steer_total_variation", "rad", "sum of |steering angle increments|", steer_total_variation, ("steer",)),
    KpiDef("steer_chattering_index", "-", "share of steering energy above the chattering cut-off",
           steer_chattering_index, _STEER),
    KpiDef("max_abs_lateral_acceleration", "m/s^2", "largest |lateral acceleration|, UN R79 low-pass",
           max_abs_lateral_acceleration, ("t", "ay")),
    KpiDef("max_abs_lateral_jerk", "m/s^3", "largest |lateral jerk|, UN R79 low-pass and moving average",
           max_abs_lateral_jerk, ("t", "ay")),
    KpiDef("max_abs_longitudinal_acceleration", "m/s^2", "largest |longitudinal acceleration|",
           max_abs_longitudinal_acceleration, ("ax",)),
    KpiDef("max_friction_utilisation", "-", "largest combined acceleration over mu g",
           max_friction_utilisation, ("ax", "ay", "mu")),
    KpiDef("max_abs_longitudinal_jerk", "m/s^3", "largest |longitudinal jerk|", max_abs_longitudinal_jerk,
           ("t", "ax")),
    KpiDef("rms_sideslip", "rad", "time-weighted RMS of the true sideslip", rms_sideslip, ("t", "beta")),
    KpiDef("rms_lateral_error_rate", "m/s", "time-weighted RMS of the true lateral-error rate", rms_lateral_error_rate,
           ("t", "lateral_error_rate")),
    KpiDef("rms_sideslip_estimate_error", "rad", "time-weighted RMS error of the sideslip given to the controller",
           rms_sideslip_estimate_error, ("t", "beta", "meas_beta")),
    KpiDef("rms_lateral_error_rate_estimate_error", "m/s",
           "time-weighted RMS error of the lateral-error rate given to the controller",
           rms_lateral_error_rate_estimate_error, ("t", "lateral_error_rate", "meas_lateral_error_rate")),
    KpiDef("lane_departure_count", "-", "number of lane departures", lane_departure_count, ("lane_departure",)),
    KpiDef("collision_count", "-", "number of collisions", collision_count, ("collision",)),
    KpiDef("min_gap_to_leader", "m", "smallest gap to the leader", min_gap_to_leader, ("gap_leader",)),
    KpiDef("min_time_to_collision", "s", "smallest time to collision with the leader",
           min_time_to_collision, ("ttc",)),
    KpiDef("mean_controller_time", "s", "mean wall time of a controller call", mean_controller_time,
           ("controller_time",), wall_clock=True),
    KpiDef("max_controller_time", "s", "longest wall time of a controller call", max_controller_time,
           ("controller_time",), wall_clock=True),
)}
"""The trajectory KPIs by ``kpis.csv`` column name, in column order."""


# --- KPIs of the run -----------------------------------------------------------------------


def run_wall_time(wall_time: float, simulated_duration: float) -> float:
    """Wall-clock duration of the run [s], as measured by the runner; NaN if not finite or negative."""
    value = float(wall_time)
    return value if math.isfinite(value) and value >= 0 else math.nan


def real_time_factor(wall_time: float, simulated_duration: float) -> float:
    """Simulated seconds per wall-clock second [-] (above 1: faster than real time).

    NaN unless ``wall_time`` [s] is positive and ``simulated_duration`` [s] non-negative, both finite.
    """
    wall, simulated = float(wall_time), float(simulated_duration)
    if not (math.isfinite(wall) and wall > 0 and math.isfinite(simulated) and simulated >= 0):
        return math.nan
    return simulated / wall


RUN_KPIS: dict[str, KpiDef] = {kpi.name: kpi for kpi in (
    KpiDef("wall_time", "s", "wall-clock duration of the run", run_wall_time,
           ("wall_time", "simulated_duration"), wall_clock=True),
    KpiDef("real_time_factor", "-", "simulated time per wall-clock time", real_time_factor,
           ("wall_time", "simulated_duration"), wall_clock=True),
)}
"""KPIs from run metadata, ``function(wall_time, simulated_duration)``; their columns follow
those of :data:`KPIS`."""


# --- KPIs of a failure ---------------------------------------------------------------------


def _span_until_failure(status: str, trajectory: pd.DataFrame, column: str) -> float:
    """Last minus first value of ``column`` for a run that did not end ``ok``; inf for an
    ``ok`` run, NaN without two rows or the column."""
    if status == "ok":
        return math.inf
    if len(trajectory) < 2 or column not in trajectory.columns:
        return math.nan
    values = _values(trajectory, column)
    return float(values[-1] - values[0])


def time_to_failure(status: str, trajectory: pd.DataFrame) -> float:
    """Simulated time a run that did not end ``ok`` ran, first to last row [s]; inf for an
    ``ok`` run, NaN without two rows."""
    return _span_until_failure(status, trajectory, "t")


def distance_to_failure(status: str, trajectory: pd.DataFrame) -> float:
    """Arc length along the reference a run that did not end ``ok`` drove, first to last row
    [m]; inf for an ``ok`` run, NaN without two rows or ``s``."""
    return _span_until_failure(status, trajectory, "s")


FAILURE_KPIS: dict[str, KpiDef] = {kpi.name: kpi for kpi in (
    KpiDef("time_to_failure", "s", "time a failed run ran (inf: ok)", time_to_failure, ("status", "t")),
    KpiDef("distance_to_failure", "m", "distance a failed run drove (inf: ok)", distance_to_failure, ("status", "s")),
)}
"""KPIs of the run's status and its whole time series (not the evaluation window),
``function(status, trajectory)``; their columns follow those of :data:`KPIS`."""


def failure_kpis(status: str, trajectory: pd.DataFrame) -> dict[str, float]:
    """Every KPI of :data:`FAILURE_KPIS` for a run that ended with ``status``."""
    return {name: kpi.function(status, trajectory) for name, kpi in FAILURE_KPIS.items()}


# --- evaluation ----------------------------------------------------------------------------


def apply_window(trajectory: pd.DataFrame, window: tuple[float, float] | None) -> pd.DataFrame:
    """The rows with ``t_start <= t <= t_end`` for ``window = (t_start, t_end)`` [s].

    ``None`` keeps every row; ``t_end`` may be ``inf``. A trajectory without ``t`` has no rows
    in any window. Raises ConfigError for a window that is not two numbers with
    ``t_start < t_end``.
    """
    if window is None:
        return trajectory
    if not (isinstance(window, (tuple, list)) and len(window) == 2
            and all(isinstance(bound, numbers.Real) and not isinstance(bound, bool) for bound in window)):
        raise ConfigError(f"KPI window must be a pair (t_start, t_end) of numbers in s, got {window!r}")
    t_start, t_end = float(window[0]), float(window[1])
    if not t_start < t_end:
        raise ConfigError(f"KPI window: t_start must be below t_end, got ({t_start!r}, {t_end!r})")
    if "t" not in trajectory.columns:
        return trajectory.iloc[0:0]
    t = trajectory["t"].to_numpy(dtype=float)
    return trajectory[(t >= t_start) & (t <= t_end)]


def compute_kpis(trajectory: pd.DataFrame, window: tuple[float, float] | None = None,
                 settings: KpiSettings | None = None) -> dict[str, float]:
    """Every KPI of :data:`KPIS` for ``trajectory``, in registry order.

    Parameters
    ----------
    trajectory : one row per controller step, the columns of the module docstring.
    window : optional evaluation window ``(t_start, t_end)`` [s], applied before computing
        (see :func:`apply_window`), e.g. to skip the start-up transient.
    settings : KPI settings; the defaults of :class:`KpiSettings` when None.

    Returns
    -------
    dict
        KPI name -> value (float; NaN where the KPI cannot be computed).

    Raises
    ------
    ConfigError
        For a malformed window.
    ValueError
        When ``t`` is not finite and strictly increasing (a logging bug, not a run failure).
    """
    settings = KpiSettings() if settings is None else settings
    selected = apply_window(trajectory, window)
    if len(selected) >= 2 and "t" in selected.columns:
        t = selected["t"].to_numpy(dtype=float)
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
            raise ValueError("trajectory column t must be finite and strictly increasing")
    return {name: kpi.evaluate(selected, settings) for name, kpi in KPIS.items()}


def run_kpis(wall_time: float, simulated_duration: float) -> dict[str, float]:
    """Every KPI of :data:`RUN_KPIS` from the run's wall time [s] and simulated duration [s]."""
    return {name: kpi.function(wall_time, simulated_duration) for name, kpi in RUN_KPIS.items()}
