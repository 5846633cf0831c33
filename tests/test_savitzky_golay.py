"""Savitzky-Golay smoothing against closed-form polynomial fits and against scipy.signal's
savgol_filter (an independent implementation)."""

import numpy as np
import pytest
from scipy.signal import savgol_filter

from evaluator.road.savitzky_golay import savitzky_golay, savitzky_golay_weights


@pytest.mark.parametrize("length, order, deriv", [(5, 2, 0), (5, 2, 1), (5, 2, 2), (21, 2, 1), (41, 3, 2), (7, 4, 0)])
def test_matches_scipy_with_the_ends_padded(length, order, deriv):
    y = np.random.default_rng(length + deriv).normal(size=300).cumsum()
    expected = savgol_filter(y, length, order, deriv=deriv, delta=0.25, mode="nearest")
    np.testing.assert_allclose(savitzky_golay(y, length, order, deriv, 0.25), expected, rtol=0.0,
                               atol=1e-12 * np.max(np.abs(expected)))


def test_a_window_longer_than_the_samples_pads_with_the_ends():
    y = np.array([1.0, 2.0, 4.0, 3.0])
    np.testing.assert_allclose(savitzky_golay(y, 11, 2, 1, 0.5), savgol_filter(y, 11, 2, deriv=1, delta=0.5, mode="nearest"),
                               rtol=0.0, atol=1e-13)


def test_a_quadratic_passes_exactly_away_from_the_ends():
    s = 0.2 * np.arange(100)
    y = 3.0 - 0.5 * s + 0.07 * s**2
    inner = slice(10, -10)
    np.testing.assert_allclose(savitzky_golay(y, 21, 2, 0, 0.2)[inner], y[inner], rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(savitzky_golay(y, 21, 2, 1, 0.2)[inner], -0.5 + 0.14 * s[inner], rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(savitzky_golay(y, 21, 2, 2, 0.2)[inner], 0.14, rtol=0.0, atol=1e-10)


def test_the_order_2_weights_are_the_closed_form():
    m = 4  # half width; Savitzky & Golay's quadratic smoothing and first-derivative weights
    j = np.arange(-m, m + 1)
    smoothing = (3 * (3 * m**2 + 3 * m - 1) - 15 * j**2) / ((2 * m + 3) * (2 * m + 1) * (2 * m - 1))
    slope = 3 * j / (m * (m + 1) * (2 * m + 1))
    np.testing.assert_allclose(savitzky_golay_weights(2 * m + 1, 2, 0), smoothing, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(savitzky_golay_weights(2 * m + 1, 2, 1), slope, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("length, order, deriv", [(4, 2, 0), (5, 5, 0), (5, 2, 3)])
def test_bad_windows_are_refused(length, order, deriv):
    with pytest.raises(ValueError, match="Savitzky-Golay"):
        savitzky_golay_weights(length, order, deriv)
