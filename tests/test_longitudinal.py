"""The friction-circle cap of the longitudinal acceleration against hand-computed values, and
in a co-simulated braking manoeuvre against the stopping distance."""

import math

import pytest
from hypothesis import given, strategies as st

from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.kpi import compute_kpis
from evaluator.longitudinal import friction_limited_acceleration
from evaluator.vehicle.params import vehicle_preset
from test_bodies import parked_car_scenario

G = 9.81
SEDAN = vehicle_preset("rajamani_sedan")
NOMINAL = ControllerModel(SEDAN, 1.0)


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


def test_traffic_aware_braking_on_ice_is_friction_limited_and_ends_in_a_collision(tmp_path):
    # A car parked 63.45 m (bumper to bumper) ahead of an ego at 20 m/s: stopping needs
    # 20^2 / (2 mu g) = 68.0 m on mu 0.3, so even braking at the limit from the start cannot
    # avoid it; on mu 1 (20.4 m) the IDM stops the ego behind it.
    scenario = parked_car_scenario(tmp_path, 90.0)
    runs = {mu: run_cosim(RunConfig(scenario=scenario, controller="ii", vehicle=SEDAN, controller_model=NOMINAL,
                                    duration=15.0, traffic_aware=True, mu=mu)) for mu in (0.3, 1.0)}
    icy, dry = (compute_kpis(runs[mu].timeseries) for mu in (0.3, 1.0))
    assert runs[0.3].status == "collision", runs[0.3].message
    assert icy["max_abs_longitudinal_acceleration"] == pytest.approx(0.3 * G, rel=1e-9)
    assert icy["max_friction_utilisation"] <= 1.0 + 1e-9
    assert runs[1.0].status == "ok" and runs[1.0].timeseries.vx.iloc[-1] < 0.01
    assert 0.3 * G < dry["max_abs_longitudinal_acceleration"] < G
