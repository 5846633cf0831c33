"""KPIs against closed forms, an independent analog-filter oracle and invariants."""

import dataclasses
import math
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings, strategies as st
from scipy import signal

from evaluator.errors import ConfigError
from evaluator.kpi import KPIS, RUN_KPIS, KpiSettings, apply_window, compute_kpis, failure_kpis, run_kpis

DEFAULTS = KpiSettings()
SUMO_COLUMNS = ("gap_leader", "ttc", "lane_departure", "collision")
STATE_COLUMNS = ("x", "y", "yaw", "vx", "vy", "ax", "yaw_rate", "beta", "lateral_error", "lateral_error_rate",
                 "heading_error", "curvature_ref", "yaw_rate_ref", "steer_cmd", "steer", "ay", "s",
                 "controller_time", "lane_departure", "collision", "meas_beta", "meas_lateral_error_rate")


def trajectory(t, **columns):
    """A trajectory on times ``t`` [s]: every logged column zero unless given, mu 1, no leader."""
    t = np.asarray(t, dtype=float)
    data = {"t": t, **{name: np.zeros_like(t) for name in STATE_COLUMNS}, "mu": np.ones_like(t),
            "gap_leader": np.full_like(t, np.nan), "ttc": np.full_like(t, np.inf)}
    data.update({name: np.broadcast_to(np.asarray(value, dtype=float), t.shape) for name, value in columns.items()})
    return pd.DataFrame(data)


def kpis(df, **overrides):
    return compute_kpis(df, settings=dataclasses.replace(DEFAULTS, **overrides))


def analog_butterworth_step(order, cutoff, tau):
    """Unit step response of the analog Butterworth low-pass [-] at uniform times ``tau`` >= 0 [s]."""
    return signal.step(signal.butter(order, 2 * np.pi * cutoff, analog=True), T=tau)[1]


# --- closed forms --------------------------------------------------------------------------


def test_sinusoidal_lateral_error_statistics():
    amplitude, frequency = 0.4, 0.5
    t = np.linspace(0.0, 20.0, 2001)  # ten periods, the peaks on the grid
    result = compute_kpis(trajectory(t, lateral_error=amplitude * np.sin(2 * np.pi * frequency * t)))
    assert result["max_abs_lateral_error"] == pytest.approx(amplitude, rel=1e-12)
    assert result["rms_lateral_error"] == pytest.approx(amplitude / math.sqrt(2), rel=1e-9)
    # |A sin| spends a share (2/pi) asin(q/A) of the time below q
    assert result["p95_abs_lateral_error"] == pytest.approx(amplitude * math.sin(0.95 * math.pi / 2), abs=1e-3)
    share_over = 1 - 2 / math.pi * math.asin(DEFAULTS.lateral_bound / amplitude)
    # chords between samples misplace each of the 40 crossings by at most |e''| h^2 / (8 |e'|)
    omega, step, bound = 2 * np.pi * frequency, t[1] - t[0], DEFAULTS.lateral_bound
    slope_at_crossing = omega * math.sqrt(amplitude**2 - bound**2)
    tolerance = 40 * amplitude * omega**2 * step**2 / (8 * slope_at_crossing)
    assert result["time_over_lateral_bound"] == pytest.approx(20.0 * share_over, abs=tolerance)


def test_time_over_bound_interpolates_crossings_exactly():
    df = trajectory([0.0, 1.0, 2.0, 3.0], lateral_error=[0.0, 1.0, -1.0, 0.0])
    # over 0.5 in [0.5, 1.25], under -0.5 in [1.75, 2.5]
    assert kpis(df, lateral_bound=0.5)["time_over_lateral_bound"] == pytest.approx(1.5, rel=1e-12)
    assert kpis(df, lateral_bound=1.0)["time_over_lateral_bound"] == 0.0
    assert kpis(df, lateral_bound=0.25)["time_over_lateral_bound"] == pytest.approx(2.25, rel=1e-12)


def test_heading_yaw_rate_sideslip_and_steer_maxima():
    t = np.linspace(0.0, 10.0, 1001)
    df = trajectory(t, heading_error=0.05 * np.cos(t), yaw_rate=0.3 + 0.02 * np.sin(t), yaw_rate_ref=0.3,
                    beta=-0.04 * np.sin(t), steer=0.1 * np.sin(t))
    result = compute_kpis(df)
    assert result["max_abs_heading_error"] == pytest.approx(0.05, rel=1e-12)
    assert result["rms_heading_error"] == pytest.approx(0.05 * math.sqrt(0.5 + math.sin(20) / 40), rel=1e-4)
    assert result["max_abs_yaw_rate_error"] == pytest.approx(0.02, rel=1e-6)
    assert result["max_abs_sideslip"] == pytest.approx(0.04, rel=1e-6)
    assert result["max_abs_steer"] == pytest.approx(0.1, rel=1e-6)


def test_steer_ramp_rate_and_total_variation_on_a_jittered_clock():
    rng = np.random.default_rng(3)
    t = np.cumsum(np.full(500, 0.02) + rng.uniform(-0.005, 0.005, 500))
    slope = 0.15
    result = compute_kpis(trajectory(t, steer=0.01 + slope * t))
    assert result["max_abs_steer_rate"] == pytest.approx(slope, rel=1e-9)
    assert result["rms_steer_rate"] == pytest.approx(slope, rel=1e-9)
    assert result["steer_total_variation"] == pytest.approx(slope * (t[-1] - t[0]), rel=1e-9)


def test_steer_triangle_total_variation():
    df = trajectory([0.0, 1.0, 2.0, 3.0], steer=[0.0, 0.2, -0.1, 0.0])
    result = compute_kpis(df)
    assert result["steer_total_variation"] == pytest.approx(0.6, rel=1e-12)
    assert result["max_abs_steer_rate"] == pytest.approx(0.3, rel=1e-12)
    assert result["rms_steer_rate"] == pytest.approx(math.sqrt((0.04 + 0.09 + 0.01) / 3), rel=1e-12)


@pytest.mark.parametrize("frequency, expected", [(10.0, 1.0), (0.2, 0.0)])
def test_chattering_of_pure_oscillations(frequency, expected):
    t = np.arange(0.0, 20.0, 0.01)
    steer = 0.02 * np.sin(2 * np.pi * frequency * t)
    assert compute_kpis(trajectory(t, steer=steer))["steer_chattering_index"] == pytest.approx(expected, abs=1e-3)
    # a steady cornering angle and a slow ramp are detrended away
    drifting = trajectory(t, steer=steer + 0.05 + 0.002 * t)
    assert compute_kpis(drifting)["steer_chattering_index"] == pytest.approx(expected, abs=1e-3)


def test_chattering_cutoff_setting_and_mixture():
    t = np.arange(0.0, 20.0, 0.01)
    # equal amplitudes at 1 Hz and 6 Hz: half of the energy each
    steer = 0.01 * np.sin(2 * np.pi * 1.0 * t) + 0.01 * np.sin(2 * np.pi * 6.0 * t)
    df = trajectory(t, steer=steer)
    assert kpis(df, chattering_cutoff=2.0)["steer_chattering_index"] == pytest.approx(0.5, abs=5e-3)
    assert kpis(df, chattering_cutoff=0.5)["steer_chattering_index"] == pytest.approx(1.0, abs=1e-3)
    assert kpis(df, chattering_cutoff=8.0)["steer_chattering_index"] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("samples", [301, 2000, 4731])
def test_chattering_index_is_that_of_scipys_welch_estimate(samples):
    # scipy.signal.welch as the oracle: a whole record shorter than a segment (301 samples, odd),
    # whole segments and a remainder the estimate leaves out; a random walk plus 3 Hz, sampled
    # at 128 Hz so that the step is exact and the resampling changes nothing
    t = np.arange(samples) / 128.0
    steer = np.cumsum(np.random.default_rng(samples).normal(size=samples)) * 1e-3 + 0.01 * np.sin(2 * np.pi * 3.0 * t)
    segment = min(samples, 640)  # ten periods of the 2 Hz cut-off
    frequency, density = signal.welch(steer, fs=128.0, window="hann", nperseg=segment, noverlap=segment // 2,
                                      detrend="linear")
    expected = np.sum(density[frequency > DEFAULTS.chattering_cutoff]) / np.sum(density)
    assert 0.01 < expected < 0.99
    # 1e-12: the same sums of the same spectra, in another order
    assert compute_kpis(trajectory(t, steer=steer))["steer_chattering_index"] == pytest.approx(expected, rel=1e-12)


def test_chattering_without_activity_or_resolution():
    t = np.arange(0.0, 5.0, 0.01)
    assert compute_kpis(trajectory(t, steer=0.03))["steer_chattering_index"] == 0.0
    assert compute_kpis(trajectory(t, steer=0.03 * t))["steer_chattering_index"] == 0.0
    short = np.arange(0.0, 0.4, 0.01)  # shorter than one 2 Hz period
    assert math.isnan(compute_kpis(trajectory(short, steer=np.sin(60 * short)))["steer_chattering_index"])
    coarse = np.arange(0.0, 30.0, 0.3)  # Nyquist 1.67 Hz, below the cut-off
    assert math.isnan(compute_kpis(trajectory(coarse, steer=np.sin(coarse)))["steer_chattering_index"])


@pytest.mark.parametrize("order", [2, 4])
def test_iso_lateral_acceleration_step_matches_analog_butterworth(order):
    height, t_step, window = 2.0, 3.0, DEFAULTS.iso_jerk_window
    t = np.arange(0.0, 20.0, 0.01)
    result = kpis(trajectory(t, ay=np.where(t >= t_step, height, 0.0)), iso_order=order)
    tau = np.arange(0.0, 17.0, 0.001)
    response = height * analog_butterworth_step(order, DEFAULTS.iso_cutoff, tau)
    delayed = np.interp(tau - window, tau, response, left=0.0)
    expected_jerk = np.max(response - delayed) / window
    assert result["max_abs_lateral_acceleration"] == pytest.approx(np.max(response), rel=5e-4)
    assert result["max_abs_lateral_jerk"] == pytest.approx(expected_jerk, rel=1e-3)
    assert result["max_abs_lateral_jerk"] < height / window  # an unfiltered step averages to height / W
    if order == 2:  # overshoot of a damping ratio 1/sqrt(2): exp(-pi)
        assert result["max_abs_lateral_acceleration"] == pytest.approx(height * (1 + math.exp(-math.pi)), rel=2e-3)


def test_iso_filter_starts_in_steady_state():
    t = np.arange(0.0, 10.0, 0.01)
    result = compute_kpis(trajectory(t, ay=-3.0))
    assert result["max_abs_lateral_acceleration"] == pytest.approx(3.0, rel=1e-9)
    assert result["max_abs_lateral_jerk"] == pytest.approx(0.0, abs=1e-9)


def test_iso_kpis_nan_when_too_coarse_or_too_short():
    coarse = np.arange(0.0, 30.0, 1.0)  # Nyquist 0.5 Hz, not above the cut-off
    result = compute_kpis(trajectory(coarse, ay=np.sin(coarse)))
    assert math.isnan(result["max_abs_lateral_acceleration"]) and math.isnan(result["max_abs_lateral_jerk"])
    short = np.arange(0.0, 0.4, 0.01)
    result = compute_kpis(trajectory(short, ay=short))
    assert math.isfinite(result["max_abs_lateral_acceleration"]) and math.isnan(result["max_abs_lateral_jerk"])


def test_episode_counts_gap_and_ttc():
    flags = [1, 1, 0, 0, 1, 0, 1, 1]
    t = np.arange(len(flags)) * 0.1
    gap = [np.nan, 30.0, 12.5, np.nan, 20.0, np.nan, np.nan, 40.0]
    ttc = [np.inf, np.nan, 4.0, 2.5, np.inf, np.nan, 7.0, np.inf]
    collisions = [0, 0, 1, 1, 0, 0, 0, 1]
    result = compute_kpis(trajectory(t, lane_departure=flags, collision=collisions, gap_leader=gap, ttc=ttc))
    assert result["lane_departure_count"] == 3.0  # one under way at the start
    assert result["collision_count"] == 2.0
    assert result["min_gap_to_leader"] == 12.5
    assert result["min_time_to_collision"] == 2.5
    quiet = compute_kpis(trajectory(t))
    assert quiet["lane_departure_count"] == quiet["collision_count"] == 0.0
    assert quiet["min_gap_to_leader"] == quiet["min_time_to_collision"] == math.inf


def test_lane_departure_accepts_booleans():
    df = trajectory(np.arange(5.0)).assign(lane_departure=[False, True, True, False, True])
    assert compute_kpis(df)["lane_departure_count"] == 2.0


def test_controller_time_skips_untimed_rows():
    df = trajectory(np.arange(4) * 0.05, controller_time=[np.nan, 1e-4, 3e-4, 2e-4])
    result = compute_kpis(df)
    assert result["mean_controller_time"] == pytest.approx(2e-4, rel=1e-12)
    assert result["max_controller_time"] == 3e-4
    untimed = compute_kpis(trajectory(np.arange(4.0), controller_time=np.nan))
    assert math.isnan(untimed["mean_controller_time"]) and math.isnan(untimed["max_controller_time"])


def test_run_kpis():
    assert run_kpis(wall_time=4.0, simulated_duration=60.0) == {"wall_time": 4.0, "real_time_factor": 15.0}
    for wall, simulated in [(0.0, 60.0), (-1.0, 60.0), (math.nan, 60.0), (4.0, math.nan), (4.0, -1.0)]:
        assert math.isnan(run_kpis(wall, simulated)["real_time_factor"])
    assert math.isnan(run_kpis(-1.0, 60.0)["wall_time"])


# --- windows, missing data, registry, settings ---------------------------------------------


def test_window_skips_the_start_up_transient():
    t = np.arange(0.0, 10.0, 0.01)
    error = np.where(t < 2.0, 1.0, 0.1 * np.sin(t))
    df = trajectory(t, lateral_error=error, steer=np.where(t < 2.0, 0.3, 0.0))
    assert compute_kpis(df)["max_abs_lateral_error"] == 1.0
    windowed = compute_kpis(df, window=(2.0, math.inf))
    assert windowed["max_abs_lateral_error"] == pytest.approx(0.1, rel=1e-4)
    assert windowed["max_abs_steer"] == 0.0
    assert windowed["time_over_lateral_bound"] == 0.0
    assert len(apply_window(df, (2.0, 5.0))) == 301  # both ends included
    assert all(math.isnan(value) for value in compute_kpis(df, window=(50.0, 60.0)).values())


@pytest.mark.parametrize("window", [(5.0, 1.0), (1.0, 1.0), (math.nan, 3.0), (1.0,), (1.0, 2.0, 3.0), "0-5",
                                    (True, 3.0), ("0", "5")])
def test_bad_windows_are_config_errors(window):
    with pytest.raises(ConfigError, match="window"):
        compute_kpis(trajectory(np.arange(10.0)), window=window)


def test_empty_and_one_row_trajectories_give_nan():
    for df in (pd.DataFrame(), trajectory([]), trajectory([0.0])):
        result = compute_kpis(df)
        assert list(result) == list(KPIS)
        assert all(math.isnan(value) for value in result.values())
    assert all(math.isnan(value) for value in compute_kpis(pd.DataFrame(), window=(0.0, 1.0)).values())


def test_estimate_errors_are_time_weighted_rms_of_the_differences():
    """A constant sideslip offset of 2 mrad and an e_dot error 0.01 sin(2 pi t) over whole
    periods: RMS 2e-3 and 0.01/sqrt(2) (closed forms; trapezoid weights on 1001 points give the
    sine's mean square within 1e-12 relative over ten whole periods)."""
    t = np.linspace(0.0, 10.0, 1001)
    beta = 0.01 * np.cos(t)
    e_dot = 0.3 * np.sin(0.5 * t)
    result = compute_kpis(trajectory(t, beta=beta, meas_beta=beta + 2e-3, lateral_error_rate=e_dot,
                                     meas_lateral_error_rate=e_dot + 0.01 * np.sin(2 * np.pi * t)))
    assert result["rms_sideslip_estimate_error"] == pytest.approx(2e-3, rel=1e-12)
    assert result["rms_lateral_error_rate_estimate_error"] == pytest.approx(0.01 / math.sqrt(2), rel=1e-9)
    # The truths: 0.01 cos(t) over 10 s, mean square (1/2 + sin(20)/40) 1e-4, and 0.3 sin(t/2),
    # mean square (1/2 - sin(10)/20) 0.09 (closed forms; trapezoid error below 1e-5 relative).
    assert result["rms_sideslip"] == pytest.approx(0.01 * math.sqrt(0.5 + math.sin(20.0) / 40.0), rel=1e-5)
    assert result["rms_lateral_error_rate"] == pytest.approx(0.3 * math.sqrt(0.5 - math.sin(10.0) / 20.0), rel=1e-5)


def test_sumo_free_run_gives_nan_only_for_sumo_kpis():
    t = np.arange(0.0, 10.0, 0.01)
    result = compute_kpis(trajectory(t, ay=np.sin(t), steer=0.01 * np.sin(t)).drop(columns=list(SUMO_COLUMNS)))
    sumo_kpis = {"lane_departure_count", "collision_count", "min_gap_to_leader", "min_time_to_collision"}
    assert {name for name, value in result.items() if math.isnan(value)} == sumo_kpis


def test_missing_column_gives_nan_for_its_kpis_only():
    t = np.arange(0.0, 10.0, 0.01)
    result = compute_kpis(trajectory(t).drop(columns=["steer"]))
    assert {name for name, value in result.items() if math.isnan(value)} == {
        "max_abs_steer", "max_abs_steer_rate", "rms_steer_rate", "steer_total_variation", "steer_chattering_index"}


def test_time_must_increase():
    with pytest.raises(ValueError, match="strictly increasing"):
        compute_kpis(trajectory([0.0, 0.1, 0.1, 0.2]))
    with pytest.raises(ValueError, match="strictly increasing"):
        compute_kpis(trajectory([0.0, np.nan, 0.2]))


def test_registry_names_units_and_order_are_stable():
    assert list(KPIS) == [
        "max_abs_lateral_error", "rms_lateral_error", "p95_abs_lateral_error", "time_over_lateral_bound",
        "max_abs_heading_error", "rms_heading_error", "max_abs_yaw_rate_error", "max_abs_sideslip",
        "max_abs_steer", "max_abs_steer_rate", "rms_steer_rate", "steer_total_variation",
        "steer_chattering_index", "max_abs_lateral_acceleration", "max_abs_lateral_jerk",
        "max_abs_longitudinal_acceleration", "max_friction_utilisation", "max_abs_longitudinal_jerk",
        "rms_sideslip", "rms_lateral_error_rate", "rms_sideslip_estimate_error", "rms_lateral_error_rate_estimate_error",
        "lane_departure_count", "collision_count", "min_gap_to_leader", "min_time_to_collision",
        "mean_controller_time", "max_controller_time"]
    assert list(RUN_KPIS) == ["wall_time", "real_time_factor"]
    definitions = {**KPIS, **RUN_KPIS}
    assert len(definitions) == len(KPIS) + len(RUN_KPIS)
    for name, definition in definitions.items():
        assert definition.name == name and re.fullmatch(r"[a-z][a-z0-9_]*", name)
        assert definition.unit and definition.description and definition.function.__doc__
    assert [name for name, definition in definitions.items() if definition.wall_clock] == [
        "mean_controller_time", "max_controller_time", "wall_time", "real_time_factor"]


@pytest.mark.parametrize("field, value", [
    ("lateral_bound", 0.0), ("lateral_bound", -0.25), ("lateral_bound", math.nan), ("lateral_bound", "0.25"),
    ("chattering_cutoff", math.inf), ("chattering_cutoff", True), ("iso_cutoff", 0), ("iso_cutoff", None),
    ("iso_jerk_window", -0.5), ("iso_order", 0), ("iso_order", 2.0), ("iso_order", True)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        KpiSettings(**{field: value})


def test_settings_record_holds_every_field_and_the_method():
    record = KpiSettings(iso_order=np.int64(2), lateral_bound=np.float64(0.3)).record()
    assert {field.name for field in dataclasses.fields(KpiSettings)} <= set(record)
    assert record["iso_order"] == 2 and record["lateral_bound"] == 0.3
    assert "causal" in record["iso_filter"] and "Welch" in record["chattering_spectrum"]


# --- properties ----------------------------------------------------------------------------

signals = st.lists(st.floats(-2.0, 2.0), min_size=2, max_size=120)


@st.composite
def clocked(draw):
    """A signal on a strictly increasing, jittered clock: (t, values)."""
    values = np.array(draw(signals))
    step = draw(st.floats(0.005, 0.05))
    jitter = np.array(draw(st.lists(st.floats(0.8, 1.2), min_size=values.size, max_size=values.size)))
    return np.cumsum(step * jitter) + draw(st.floats(-5.0, 5.0)), values


@settings(max_examples=60, deadline=None)
@given(clocked(), st.floats(0.01, 1.0))
def test_lateral_statistics_are_ordered(data, bound):
    t, error = data
    result = kpis(trajectory(t, lateral_error=error), lateral_bound=bound)
    largest = result["max_abs_lateral_error"]
    assert result["rms_lateral_error"] <= largest * (1 + 1e-12)
    assert result["p95_abs_lateral_error"] <= largest
    assert 0.0 <= result["time_over_lateral_bound"] <= (t[-1] - t[0]) * (1 + 1e-12)
    looser = kpis(trajectory(t, lateral_error=error), lateral_bound=bound * 2)["time_over_lateral_bound"]
    assert looser <= result["time_over_lateral_bound"] + 1e-12


@settings(max_examples=60, deadline=None)
@given(clocked(), st.floats(-1.0, 1.0))
def test_rate_spectrum_and_jerk_kpis_ignore_constant_offsets(data, offset):
    t, values = data
    invariant = ["max_abs_steer_rate", "rms_steer_rate", "steer_total_variation", "steer_chattering_index",
                 "max_abs_lateral_jerk", "max_abs_yaw_rate_error"]
    base = compute_kpis(trajectory(t, steer=values, ay=values, yaw_rate=values, yaw_rate_ref=0.5 * values))
    shifted = compute_kpis(trajectory(t, steer=values + offset, ay=values + offset, yaw_rate=values + offset,
                                      yaw_rate_ref=0.5 * values + offset))
    for name in invariant:
        assert shifted[name] == pytest.approx(base[name], rel=1e-6, abs=1e-6, nan_ok=True), name
    assert math.isnan(base["steer_chattering_index"]) or 0.0 <= base["steer_chattering_index"] <= 1.0


@settings(max_examples=40, deadline=None)
@given(clocked(), st.floats(-100.0, 100.0))
def test_kpis_ignore_the_clock_origin(data, shift):
    t, values = data
    columns = dict(lateral_error=values, heading_error=values, steer=values, ay=values)
    base = compute_kpis(trajectory(t, **columns))
    shifted = compute_kpis(trajectory(t + shift, **columns))
    for name in base:
        assert shifted[name] == pytest.approx(base[name], rel=1e-6, abs=1e-6, nan_ok=True), name


def test_longitudinal_kpis_against_hand_computed_values():
    # ax steps from 0 to -2.4 m/s^2 between t = 0.1 and 0.2 s while ay is 1.8 m/s^2 on mu 0.5:
    # combined sqrt(2.4^2 + 1.8^2) = 3.0 m/s^2 = 3.0 / 4.905 of mu g; jerk 2.4 / 0.1 = 24 m/s^3.
    t = np.arange(0.0, 1.0, 0.1)
    ax = np.where(t > 0.15, -2.4, 0.0)
    result = compute_kpis(trajectory(t, ax=ax, ay=1.8, mu=0.5))
    assert result["max_abs_longitudinal_acceleration"] == pytest.approx(2.4)
    assert result["max_friction_utilisation"] == pytest.approx(3.0 / (0.5 * 9.81))
    assert result["max_abs_longitudinal_jerk"] == pytest.approx(24.0)


def test_time_and_distance_to_failure():
    t = np.arange(2.0, 12.0, 0.5)
    run = trajectory(t, s=100.0 + 15.0 * (t - 2.0))
    assert failure_kpis("collision", run) == {"time_to_failure": 9.5, "distance_to_failure": 142.5}
    assert failure_kpis("ok", run) == {"time_to_failure": math.inf, "distance_to_failure": math.inf}
    assert all(math.isnan(value) for value in failure_kpis("error", trajectory([0.0])).values())
