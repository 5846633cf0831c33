"""PCHIP against scipy.interpolate.PchipInterpolator (an independent implementation) and
against what the method guarantees: it reproduces the points, keeps monotone data monotone and
is exact for straight lines."""

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from evaluator.road.pchip import pchip, pchip_slopes


@pytest.mark.parametrize("seed", range(4))
def test_matches_scipy_inside_and_beyond_the_points(seed):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.2, 3.0, size=40))
    y = rng.normal(size=40).cumsum()
    y[10:13] = y[9]  # a flat stretch
    at = np.linspace(x[0] - 2.0, x[-1] + 2.0, 2001)
    expected = PchipInterpolator(x, y)(at)
    np.testing.assert_allclose(pchip(x, y, at), expected, rtol=0.0, atol=1e-12 * np.max(np.abs(expected)))
    np.testing.assert_allclose(pchip_slopes(x, y), PchipInterpolator(x, y).derivative()(x), rtol=0.0, atol=1e-12)


def test_reproduces_points_keeps_monotone_data_monotone_and_lines_exact():
    x = np.array([0.0, 1.0, 1.5, 4.0, 4.2, 7.0])
    y = np.array([0.0, 0.1, 2.0, 2.1, 5.0, 5.0])
    np.testing.assert_allclose(pchip(x, y, x), y, rtol=0.0, atol=1e-15)
    # monotone up to rounding (the flat end holds 5.0 within a few ulp of it, 8.9e-16)
    assert np.all(np.diff(pchip(x, y, np.linspace(0.0, 7.0, 3001))) >= -1e-14)
    at = np.linspace(-1.0, 8.0, 50)
    np.testing.assert_allclose(pchip(x, 2.0 - 0.5 * x, at), 2.0 - 0.5 * at, rtol=0.0, atol=1e-13)


def test_two_points_give_the_line():
    np.testing.assert_allclose(pchip([1.0, 3.0], [2.0, 6.0], [0.0, 2.0, 4.0]), [0.0, 4.0, 8.0], rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("y", [[0.0, 1.0, 0.0, 1.0], [0.0, 1.0, 3.0, 2.9], [0.0, 1.0, 1.1, -2.0]])
def test_the_end_rules_match_scipy(y):
    x = np.array([0.0, 1.0, 1.3, 3.0])
    np.testing.assert_allclose(pchip_slopes(x, np.array(y)), PchipInterpolator(x, y).derivative()(x), rtol=0.0, atol=1e-13)


@pytest.mark.parametrize("x", [[0.0], [0.0, 1.0, 1.0], [0.0, 2.0, 1.0]])
def test_points_not_strictly_increasing_are_refused(x):
    with pytest.raises(ValueError, match="strictly increasing"):
        pchip(x, np.zeros(len(x)), [0.5])
