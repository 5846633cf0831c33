"""The friction-circle cap of the longitudinal acceleration against hand-computed values."""

import math

import pytest
from hypothesis import given, strategies as st

from evaluator.longitudinal import friction_limited_acceleration

G = 9.81


def test_cap_is_the_remainder_of_the_friction_circle():
    # mu g = 0.5 * 9.81 = 4.905; with ay = 3 the remainder is sqrt(4.905^2 - 9) = 3.8808...
    remainder = math.sqrt(4.905 ** 2 - 9.0)
    assert friction_limited_acceleration(-8.0, 3.0, 0.5, G) == pytest.approx(-remainder, rel=1e-12)
    assert friction_limited_acceleration(8.0, -3.0, 0.5, G) == pytest.approx(remainder, rel=1e-12)
    assert friction_limited_acceleration(-13.7, 0.0, 0.3, G) == pytest.approx(-2.943, rel=1e-12)
    assert friction_limited_acceleration(-1.0, 3.0, 0.5, G) == -1.0  # inside the circle: unchanged


def test_no_grip_left_when_the_lateral_acceleration_uses_it_all():
    assert friction_limited_acceleration(-5.0, 3.0, 0.3, G) == 0.0  # |ay| 3 > mu g 2.943
    assert friction_limited_acceleration(-5.0, math.nan, 1.0, G) == 0.0


@given(ax=st.floats(-50, 50), ay=st.floats(-15, 15), mu=st.floats(0.05, 1.2))
def test_combined_acceleration_never_exceeds_mu_g_unless_ay_alone_does(ax, ay, mu):
    capped = friction_limited_acceleration(ax, ay, mu, G)
    assert abs(capped) <= abs(ax)
    assert capped * ax >= 0.0
    if abs(ay) <= mu * G:
        assert math.hypot(capped, ay) <= mu * G * (1.0 + 1e-12)
    else:
        assert capped == 0.0
