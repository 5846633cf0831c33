"""Plants, tyres, actuator and parameters against closed forms and each other."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from controllers.base import ControllerModel
from controllers.feedforward import steady_state_sideslip, steady_state_steer
from evaluator.errors import ConfigError
from evaluator.vehicle.actuator import ActuatorParams, actuator_step
from evaluator.vehicle.integrators import SMALL_ROTATION, advance, rotated
from evaluator.vehicle.params import PRESETS, vehicle_preset, with_model_error
from evaluator.vehicle.plants import LINEAR, NONLINEAR, R, VY, pack_params
from evaluator.vehicle.tyres import magic_formula_axle_force

SEDAN = vehicle_preset("rajamani_sedan")
IDEAL = ActuatorParams.ideal()


def simulate(model, vehicle, delta, vx, mu, duration, h=0.001, record_every=10):
    """Step-steer response from rest: arrays of (t, yaw rate, vy)."""
    p = pack_params(vehicle)
    x = np.zeros(5)
    n = round(duration / h / record_every)
    t, r, vy = [0.0], [0.0], [0.0]
    wheel = delta
    for k in range(n):
        wheel, _ = advance(model, x, wheel, delta, vx, 0.0, mu, p, 0.0, math.inf, math.inf, h, record_every)
        t.append((k + 1) * record_every * h)
        r.append(x[R])
        vy.append(x[VY])
    return np.array(t), np.array(r), np.array(vy), x


@pytest.mark.parametrize("name", sorted(PRESETS))
@pytest.mark.parametrize("mu", [1.0, 0.5])
def test_linear_steady_state_yaw_rate_gain_is_closed_form(name, mu):
    vehicle, vx, delta = vehicle_preset(name), 20.0, 0.01
    _, r, _, _ = simulate(LINEAR, vehicle, delta, vx, mu, duration=8.0)
    # r/delta = Vx / (L + K_us Vx^2 / mu) (Rajamani 2012, eq. 3.12, friction-scaled stiffness).
    expected = vx / (vehicle.wheelbase + vehicle.understeer_gradient / mu * vx**2) * delta
    assert r[-1] == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("rho", [0.01, -0.02])
def test_linear_plant_settles_at_tagne_equilibrium_6_7(rho):
    vx, mu = 18.0, 0.8
    model = ControllerModel(SEDAN, mu)
    delta_star = steady_state_steer(model, vx, rho)
    _, r, vy, _ = simulate(LINEAR, SEDAN, delta_star, vx, mu, duration=8.0)
    assert r[-1] == pytest.approx(vx * rho, rel=1e-7)  # r* (6)
    assert vy[-1] / vx == pytest.approx(steady_state_sideslip(model, vx, rho), rel=1e-7)  # beta* (6)


def test_rotation_of_the_rk4_stages_is_exact_to_double_rounding():
    rng = np.random.default_rng(7)
    # the Taylor series of a small angle: cos and sin to within an ulp of libm's
    for angle in np.concatenate((rng.uniform(-SMALL_ROTATION, SMALL_ROTATION, 500), [SMALL_ROTATION, 0.0, 1e-300])):
        c, s = rotated(1.0, 0.0, angle)
        assert abs(c - math.cos(angle)) <= math.ulp(1.0) and abs(s - math.sin(angle)) <= math.ulp(abs(math.sin(angle)))
    # any heading, small and large angles, both multiples of 2^-40 so that psi + angle is exact:
    # cos and sin of the sum within 4e-16 (the roundings of the inputs and the products)
    psis = rng.integers(-2**42, 2**42, 1000) * 2.0**-40
    angles = np.concatenate((rng.integers(-2**34, 2**34, 500), rng.integers(-2**41, 2**41, 500))) * 2.0**-40
    for psi, angle in zip(psis, angles):
        c, s = rotated(math.cos(psi), math.sin(psi), angle)
        assert c == pytest.approx(math.cos(psi + angle), abs=4e-16) and s == pytest.approx(math.sin(psi + angle), abs=4e-16)


def test_rk4_position_at_the_equilibrium_follows_the_circle():
    """At the design model's equilibrium (6) the velocity (vx, vy) turns at r* = vx rho: the
    centre of gravity runs on a circle of radius hypot(vx, vy*) / r*. 1e-8 m after 10 s:
    RK4's error on the circle is about t V (h r)^4, 1e-11 m here."""
    vx, mu, rho, h, steps = 20.0, 1.0, 0.02, 0.001, 10000
    model = ControllerModel(SEDAN, mu)
    beta, delta = steady_state_sideslip(model, vx, rho), steady_state_steer(model, vx, rho)
    x = np.array([0.0, 0.0, 0.3, vx * beta, vx * rho])  # vy = vx beta in the design model (1)
    for _ in range(steps // 10):
        advance(LINEAR, x, delta, delta, vx, 0.0, mu, pack_params(SEDAN), 0.0, math.inf, math.inf, h, 10)
    r, vy = vx * rho, vx * beta
    assert x[VY] == pytest.approx(vy, rel=1e-9) and x[R] == pytest.approx(r, rel=1e-9)
    course0, t = 0.3 + math.atan2(vy, vx), steps * h  # direction of the velocity at the start
    radius = math.hypot(vx, vy) / r
    expected_x = radius * (math.sin(course0 + r * t) - math.sin(course0))
    expected_y = -radius * (math.cos(course0 + r * t) - math.cos(course0))
    assert x[0] == pytest.approx(expected_x, abs=1e-8) and x[1] == pytest.approx(expected_y, abs=1e-8)


def test_equilibrium_6_7_solves_the_design_model_4():
    """x* = (beta*, r*, 0, 0) with delta* is a zero of A x + B1 delta + B2 rho, eq. (4)-(5)."""
    v, vx, mu, rho = SEDAN, 25.0, 0.7, 0.015
    m, Iz, Lf, Lr, Cf, Cr = v.m, v.Iz, v.Lf, v.Lr, v.Cf, v.Cr
    a11, a12 = -mu * (Cf + Cr) / (m * vx), -(1 + mu * (Lf * Cf - Lr * Cr) / (m * vx**2))
    a21, a22 = -mu * (Lf * Cf - Lr * Cr) / Iz, -mu * (Lf**2 * Cf + Lr**2 * Cr) / (Iz * vx)
    b1, b2 = mu * Cf / (m * vx), mu * Lf * Cf / Iz
    model = ControllerModel(v, mu)
    beta, r = steady_state_sideslip(model, vx, rho), vx * rho
    delta = steady_state_steer(model, vx, rho)
    beta_dot = a11 * beta + a12 * r + b1 * delta
    r_dot = a21 * beta + a22 * r + b2 * delta
    e_ddot = vx * (beta_dot + r) - vx**2 * rho
    assert max(abs(beta_dot), abs(r_dot), abs(e_ddot)) < 1e-12


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_nonlinear_matches_linear_at_small_slip(name):
    """Yaw-rate response to a 0.5 degree step steer at 20 m/s within 1 %."""
    vehicle = vehicle_preset(name)
    delta = math.radians(0.5)
    _, r_lin, _, _ = simulate(LINEAR, vehicle, delta, 20.0, 1.0, duration=5.0)
    _, r_nl, _, _ = simulate(NONLINEAR, vehicle, delta, 20.0, 1.0, duration=5.0)
    assert np.max(np.abs(r_nl - r_lin)) <= 0.01 * np.max(np.abs(r_lin))


def test_nonlinear_slides_on_low_friction_and_stays_finite():
    """A 5 degree step steer at 25 m/s on mu = 0.3: the tyres saturate, the car slides."""
    mu, vx = 0.3, 25.0
    t, r, vy, x = simulate(NONLINEAR, SEDAN, math.radians(5.0), vx, mu, duration=6.0)
    assert np.all(np.isfinite(x))
    linear_r = vx / (SEDAN.wheelbase + SEDAN.understeer_gradient / mu * vx**2) * math.radians(5.0)
    # Lateral acceleration cannot exceed mu g; the linear model would ask for vx * r_lin.
    assert vx * linear_r > 2 * mu * 9.81
    ay = np.abs(np.diff(vy) / np.diff(t) + vx * r[1:])
    assert ay[-100:].max() <= mu * 9.81 * 1.001
    # Sliding: the sideslip is several times its linear steady-state value.
    assert abs(vy[-1] / vx) > 3 * abs(steady_state_sideslip(ControllerModel(SEDAN, mu), vx, linear_r / vx))


@settings(max_examples=300, deadline=None)
@given(alpha=st.floats(-1.5, 1.5), mu=st.floats(0.05, 1.5), load=st.floats(0.0, 3.0),
       C=st.floats(1.0, 1.99), E=st.floats(-3.0, 1.0))
def test_magic_formula_never_exceeds_mu_fz(alpha, mu, load, C, E):
    Fz0 = 8000.0
    Fz = load * Fz0
    Fy = magic_formula_axle_force(alpha, mu, Fz, 150_000.0, Fz0, C, E)
    assert abs(Fy) <= mu * Fz * (1 + 1e-12) + 1e-9


def test_magic_formula_slope_at_zero_is_mu_times_axle_stiffness():
    Fz0, C_axle, mu, a = 8000.0, 150_000.0, 0.7, 1e-7
    slope = magic_formula_axle_force(a, mu, Fz0, C_axle, Fz0, 1.35, -0.5) / a
    assert slope == pytest.approx(mu * C_axle, rel=1e-9)


def test_actuator_lag_rate_and_angle_limits():
    # Lag alone: exact first-order response 1 - exp(-t/tau) after 50 steps of 1 ms.
    delta = 0.0
    for _ in range(50):
        delta = actuator_step(delta, 0.1, 0.001, 0.05, math.inf, math.inf)
    assert delta == pytest.approx(0.1 * (1 - math.exp(-1.0)), rel=1e-12)
    # Rate limit: 0.5 rad/s for 0.1 s moves 0.05 rad; angle limit clips at 0.03 rad.
    delta = 0.0
    for _ in range(100):
        delta = actuator_step(delta, 1.0, 0.001, 0.0, 0.5, math.inf)
    assert delta == pytest.approx(0.05, rel=1e-12)
    assert actuator_step(0.0, 1.0, 0.001, 0.0, math.inf, 0.03) == 0.03


@pytest.mark.parametrize("field", ["m", "Iz", "Lf", "Cf", "Cr"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_parameters_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        dataclasses.replace(SEDAN, **{field: value})


def test_unknown_preset_lists_the_allowed_names():
    with pytest.raises(ConfigError, match="rajamani_sedan"):
        vehicle_preset("tesla")


def test_model_error_multiplies_only_the_named_field():
    wrong = with_model_error(SEDAN, {"Cf": 0.6, "m": 1.2})
    assert wrong.Cf == pytest.approx(0.6 * SEDAN.Cf) and wrong.m == pytest.approx(1.2 * SEDAN.m)
    assert wrong.Cr == SEDAN.Cr and wrong.Iz == SEDAN.Iz
    with pytest.raises(ConfigError, match="Lf"):
        with_model_error(SEDAN, {"Lf": 1.1})
