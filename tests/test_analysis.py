"""Transfer functions, mu0, Routh and closed-loop poles against independent computations."""

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from scipy.optimize import brentq

from controllers.base import ControllerModel
from controllers.ii import IIGains
from controllers.pbc_pi import MARGIN_GAINS, PBCGains
from controllers.smc import SMCGains
from evaluator.analysis.passivity import min_re_h0, mu0
from evaluator.analysis.pbc_gain import MARGIN, delay_margin, gain_margin, margin_window, stable_gains
from evaluator.analysis.stability import (ii_error_polynomial, ii_loop_poles, pbc_pi_loop_poles, routh_table,
                                          smc_sliding_poles)
from evaluator.analysis.transfer import BETA, E, E_DOT, R, design_model, h0, h0_coefficients, h1, hz
from evaluator.cli import main
from evaluator.errors import ConfigError
from evaluator.vehicle.params import PRESETS, vehicle_preset, with_model_error
from evaluator.vehicle.plants import LINEAR, STATE_SIZE, VY, derivatives, pack_params
from evaluator.vehicle.plants import R as PLANT_R

SEDAN = vehicle_preset("rajamani_sedan")
BMW = vehicle_preset("commonroad_bmw320i")
OMEGA = np.logspace(-2, 3, 4001)


def state_space_h0(vehicle, mu, vx, omega):
    """delta~ -> e_ddot from the state-space model: the e_ddot row of (4) as the output,
    C (jw I - A)^-1 B1 + D, solved per frequency on the (beta, r) block."""
    model = design_model(vehicle, mu, vx)
    block = slice(BETA, R + 1)
    A, B, C, D = model.A[block, block], model.B1[block], model.A[E_DOT, block], model.B1[E_DOT]
    jw = 1j * np.asarray(omega)[:, None, None]
    x = np.linalg.solve(jw * np.eye(2) - A, np.broadcast_to(B[:, None], (len(omega), 2, 1)))
    return (C @ x)[:, 0] + D


def sweep_min_re(vehicle, mu, vx, omega=OMEGA):
    return state_space_h0(vehicle, mu, vx, omega).real.min()


@pytest.mark.parametrize("vehicle", [SEDAN, BMW], ids=lambda v: v.name)
def test_design_model_matches_the_linear_plant(vehicle):
    """A, B1, B2 of (4)-(5) against the linear plant's right-hand side (vy = Vx beta) and (3)."""
    vx, mu, rho = 17.0, 0.6, 0.0
    p = pack_params(vehicle)
    model = design_model(vehicle, mu, vx)
    out = np.empty(STATE_SIZE)
    for state, delta, column in (((1.0, 0.0), 0.0, model.A[:, BETA]), ((0.0, 1.0), 0.0, model.A[:, R]),
                                 ((0.0, 0.0), 1.0, model.B1)):
        x = np.zeros(STATE_SIZE)
        x[VY], x[PLANT_R] = vx * state[0], state[1]
        derivatives(LINEAR, x, delta, vx, 0.0, mu, p, out)
        beta_dot, r_dot = out[VY] / vx, out[PLANT_R]
        lateral_accel = out[VY] + vx * x[PLANT_R]
        np.testing.assert_allclose(column, [beta_dot, r_dot, lateral_accel - vx**2 * rho, 0.0], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(model.A[:, E_DOT], [0, 0, 0, 1])
    np.testing.assert_array_equal(model.B2, [0, 0, -vx**2, 0])


@pytest.mark.parametrize("vehicle", [SEDAN, BMW], ids=lambda v: v.name)
@pytest.mark.parametrize("mu, vx", [(1.0, 20.0), (0.3, 35.0), (0.05, 8.0)])
def test_h0_37_matches_the_state_space_map(vehicle, mu, vx):
    omega = np.array([0.0, 0.1, 1.0, 7.0, 30.0, 400.0])
    expected = state_space_h0(vehicle, mu, vx, omega)
    np.testing.assert_allclose(h0(vehicle, mu, vx)(1j * omega), expected, rtol=1e-10)
    w = omega[1:]
    np.testing.assert_allclose(h1(vehicle, mu, vx)(1j * w), expected[1:] / (1j * w), rtol=1e-10)
    np.testing.assert_allclose(hz(vehicle, mu, vx, 8.0)(1j * w), expected[1:] * (1j * w + 8.0) / (1j * w) ** 2,
                               rtol=1e-10)


@pytest.mark.parametrize("vehicle", [SEDAN, BMW], ids=lambda v: v.name)
@pytest.mark.parametrize("mu, vx", [(1.0, 10.0), (1.0, 20.0), (0.3, 30.0), (0.1, 25.0)])
def test_min_re_h0_is_the_minimum_of_a_dense_sweep(vehicle, mu, vx):
    exact = min_re_h0(vehicle, mu, vx)
    omega = np.concatenate([[0.0], np.logspace(-3, 4, 200001)])
    swept = state_space_h0(vehicle, mu, vx, omega).real
    assert exact.value <= swept.min() + 1e-9 * abs(swept.min())
    assert exact.value == pytest.approx(swept.min(), rel=1e-6, abs=1e-9)
    if math.isfinite(exact.omega):
        assert exact.omega == pytest.approx(omega[np.argmin(swept)], rel=1e-2, abs=1e-3)
    assert exact.at_infinity == pytest.approx(mu * vehicle.Cf / vehicle.m)


@pytest.mark.parametrize("vehicle", [SEDAN, BMW], ids=lambda v: v.name)
@pytest.mark.parametrize("vx", [10.0, 20.0, 30.0, 40.0])
def test_mu0_agrees_with_an_independent_frequency_sweep(vehicle, vx):
    swept = brentq(lambda mu: sweep_min_re(vehicle, mu, vx), 1e-4, 1.5, xtol=1e-10)
    exact = mu0(vehicle, vx)
    assert exact == pytest.approx(swept, rel=0.01)
    below, above = min_re_h0(vehicle, exact * (1 - 1e-6), vx), min_re_h0(vehicle, exact * (1 + 1e-6), vx)
    assert not below.strongly_spr and above.strongly_spr


def test_mu0_of_a_neutral_steer_car_scales_with_speed_squared():
    """The BMW preset has Lf Cf = Lr Cr (f2 = 0); then (37) depends on mu and Vx only through
    mu/Vx^2 up to factors that do not change the sign of Re H0, so mu0 is proportional to Vx^2."""
    assert BMW.Lf * BMW.Cf == pytest.approx(BMW.Lr * BMW.Cr, rel=1e-12)
    assert mu0(BMW, 30.0) == pytest.approx(9.0 * mu0(BMW, 10.0), rel=1e-9)


def test_mu0_of_an_oversteering_car_includes_its_instability():
    """Below the friction where f = 0 an oversteering car is unstable at that speed, H0 is not SSPR."""
    oversteer = dataclasses.replace(SEDAN, Cf=240000.0, Cr=120000.0)
    vx = 30.0
    critical = (oversteer.Lf * oversteer.Cf - oversteer.Lr * oversteer.Cr) * oversteer.m * vx**2 / (
        oversteer.Cf * oversteer.Cr * oversteer.wheelbase**2)
    assert not min_re_h0(oversteer, 0.99 * critical, vx).hurwitz
    swept = brentq(lambda mu: sweep_min_re(oversteer, mu, vx), 1e-3, 1.5, xtol=1e-10)
    assert mu0(oversteer, vx) == pytest.approx(swept, rel=0.01)
    assert mu0(oversteer, vx) >= critical


def test_mu0_limits():
    assert mu0(SEDAN, 40.0, mu_max=0.5) == math.inf  # not SSPR anywhere up to 0.5
    with pytest.raises(ConfigError, match="vx"):
        mu0(SEDAN, -1.0)
    with pytest.raises(ConfigError, match="mu"):
        design_model(SEDAN, 0.0, 20.0)


def test_routh_table_of_the_paper_ii_gains():
    table = routh_table(ii_error_polynomial(IIGains()))
    # s^3 + 10 s^2 + 16.5 s + 4: the s^1 entry is (10 * 16.5 - 4) / 10.
    assert table.rows == ((1.0, 16.5), (10.0, 4.0), (16.1, 0.0), (4.0, 0.0))
    assert table.hurwitz and table.rhp_roots == 0


@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=6), st.floats(0.1, 5.0))
def test_routh_counts_the_right_half_plane_roots_of_numpy_roots(tail, leading):
    coefficients = [leading] + tail
    roots = np.roots(coefficients)
    assume(len(roots) == len(tail) and np.all(np.abs(roots.real) > 1e-3 * (1 + np.abs(roots))))
    table = routh_table(coefficients)
    assume(table.complete)
    assert table.rhp_roots == int(np.sum(roots.real > 0))
    assert table.hurwitz == bool(np.all(roots.real < 0))


def test_routh_zero_in_the_first_column_is_not_hurwitz():
    table = routh_table([1.0, 0.0, 4.0])  # s^2 + 4: roots +/- 2j
    assert not table.complete and not table.hurwitz and table.rhp_roots is None


@settings(max_examples=60, deadline=None)
@given(lam=st.floats(0.05, 30.0), K1=st.floats(0.05, 30.0), K2=st.floats(0.05, 30.0),
       vx=st.floats(3.0, 45.0), mu=st.floats(0.05, 1.5), name=st.sampled_from(sorted(PRESETS)))
def test_ii_loop_with_positive_gains_is_stable(lam, K1, K2, vx, mu, name):
    """The full linear loop (design model + law (30), exact model): its poles are the roots of
    (29) and the zeros of H0, all in the left half-plane."""
    vehicle = vehicle_preset(name)
    gains = IIGains(lam=lam, K1=K1, K2=K2)
    poles = ii_loop_poles(vehicle, mu, vx, ControllerModel(vehicle, mu), gains)
    assert np.all(poles.real < 0)
    assert routh_table(ii_error_polynomial(gains)).hurwitz
    # (29) factors as (s + lam)(s^2 + K1 s + K2).
    expected = np.concatenate([[-lam], np.roots([1.0, K1, K2]), np.roots(h0_coefficients(vehicle, mu, vx).numerator)])
    for pole in expected:
        assert np.min(np.abs(poles - pole)) <= 1e-6 * (1 + abs(pole))


def test_ii_loop_with_a_wrong_model_matches_the_law_30_written_out():
    model_vehicle = with_model_error(SEDAN, {"Cf": 0.6, "m": 1.2})
    model_mu, plant_mu, vx, g = 0.8, 1.0, 22.0, IIGains()
    m, Cf, Cr, Lf, Lr = model_vehicle.m, model_vehicle.Cf, model_vehicle.Cr, model_vehicle.Lf, model_vehicle.Lr
    k = m / (model_mu * Cf)
    # delta = -k (K1+lam) e_dot - k (K1 lam + K2) e - k K2 lam int(e) + (Cf+Cr)/Cf beta + (Lf Cf - Lr Cr)/(Cf Vx) r
    gains_x = np.array([(Cf + Cr) / Cf, (Lf * Cf - Lr * Cr) / (Cf * vx), -k * (g.K1 + g.lam), -k * (g.K1 * g.lam + g.K2)])
    plant = design_model(SEDAN, plant_mu, vx)
    closed = np.zeros((5, 5))
    closed[:4, :4] = plant.A + np.outer(plant.B1, gains_x)
    closed[:4, 4] = plant.B1 * (-k * g.K2 * g.lam)
    closed[4, E] = 1.0
    expected = np.linalg.eigvals(closed)
    poles = ii_loop_poles(SEDAN, plant_mu, vx, ControllerModel(model_vehicle, model_mu), g)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected), rtol=1e-9)
    exact = ii_loop_poles(SEDAN, plant_mu, vx, ControllerModel(SEDAN, plant_mu), g)
    assert np.max(np.abs(np.sort_complex(poles) - np.sort_complex(exact))) > 0.1


@pytest.mark.parametrize("ke", [1.0, 2.0, PBCGains().ke_max])
@pytest.mark.parametrize("vx", [10.0, 20.0, 35.0])
def test_pbc_pi_poles_are_the_roots_of_the_loop_characteristic_polynomial(vx, ke):
    """1 + ke (kP + kI/s) Hz(s) = 0 with Hz = H0 (s + lam)/s^2:
    s^3 (s^2 + d s + f) + ke (kP s + kI)(s + lam)(a s^2 + b s + c) = 0."""
    g, mu = PBCGains(), 0.9
    k = h0_coefficients(SEDAN, mu, vx)
    polynomial = np.polyadd(np.polymul([1, 0, 0, 0], k.denominator),
                            ke * np.polymul(np.polymul([g.kP, g.kI], [1, g.lam]), k.numerator))
    expected = np.sort_complex(np.roots(polynomial))
    np.testing.assert_allclose(np.sort_complex(pbc_pi_loop_poles(SEDAN, mu, vx, g, ke)), expected, rtol=1e-8)


def test_pbc_pi_with_the_paper_gains_is_unstable_at_zero_error():
    """Finding: Hz has a double pole at s = 0, so it is not positive real and the passivity
    argument does not cover the loop; at ke = 1 the paper's gains leave it unstable."""
    poles = pbc_pi_loop_poles(SEDAN, 1.0, 20.0, PBCGains())
    unstable = poles[poles.real > 0]
    np.testing.assert_allclose(np.sort_complex(unstable), [0.1617 - 3.8203j, 0.1617 + 3.8203j], atol=1e-3)
    assert np.all(pbc_pi_loop_poles(SEDAN, 1.0, 20.0, PBCGains(), PBCGains().ke_max).real < 0)
    with pytest.raises(ConfigError, match="ke"):
        pbc_pi_loop_poles(SEDAN, 1.0, 20.0, PBCGains(), 0.5)


@pytest.mark.parametrize("vehicle", [SEDAN, BMW], ids=lambda v: v.name)
def test_smc_sliding_poles_are_minus_lambda_and_the_zeros_of_h0(vehicle):
    mu, vx = 0.7, 27.0
    sliding = smc_sliding_poles(vehicle, mu, vx, SMCGains(lam=6.0))
    assert sliding.surface == -6.0
    zeros = np.sort_complex(np.roots(h0_coefficients(vehicle, mu, vx).numerator))
    np.testing.assert_allclose(sliding.zero_dynamics, zeros, rtol=1e-10)


def test_cli_prints_mu0_for_the_default_vehicle_from_10_to_40(capsys):
    assert main(["analyze"]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = {}
    for line in out:
        parts = line.split()
        if len(parts) == 3 and all(p.replace(".", "", 1).isdigit() for p in parts):
            rows[float(parts[0])] = float(parts[1])
    assert sorted(rows) == [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0]
    for vx, value in rows.items():
        assert value == pytest.approx(mu0(SEDAN, vx), abs=5e-6)
    assert any("Routh" in line and "Hurwitz" in line for line in out)
    assert any(line.strip().startswith("ii ") for line in out)
    assert any(line.strip().startswith("smc ") and "surface -8" in line for line in out)


@pytest.mark.parametrize("argv, words", [
    (["--mu", "2"], ["--mu", "(0, 1.5]"]),
    (["--mu", "0"], ["--mu", "(0, 1.5]"]),
    (["--speed", "-5"], ["--speed", "> 0"]),
    (["--speed", "fast"], ["--speed", "number"]),
    (["--speeds", "10:40"], ["--speeds", "START:STOP:STEP"]),
    (["--speeds", "40:10:5"], ["--speeds", "STOP"]),
    (["--vehicle", "tesla"], ["tesla", "rajamani_sedan"]),
    (["--model-error", "Cf"], ["--model-error", "FIELD=FACTOR"]),
    (["--model-mu", "3"], ["--model-mu", "(0, 1.5]"]),
])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, argv, words):
    assert main(["analyze", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and all(word in err[0] for word in words)
    assert captured.out == ""


def test_cli_gives_the_controllers_the_wrong_model(capsys):
    argv = ["analyze", "--vehicle", "commonroad_bmw320i", "--speed", "30", "--mu", "0.5", "--speeds", "30:30:1",
            "--model-error", "Cf=0.6", "--model-mu", "0.8"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "controller model Cf x0.6, mu = 0.8" in out
    poles = ii_loop_poles(BMW, 0.5, 30.0, ControllerModel(with_model_error(BMW, {"Cf": 0.6}), 0.8), IIGains())
    ii_line = next(line for line in out.splitlines() if line.strip().startswith("ii "))
    assert f"{poles[0].real:.4g}" in ii_line
    assert f"{mu0(BMW, 30.0):.5f}" in out


# ------------------------------------------------------------------ PBC-PI stable gains

REVIEW_MIN_GAIN = {10.0: 0.0158, 20.0: 0.0241, 30.0: 0.107, 40.0: 0.183}
"""Smallest kP = kI making the PBC-PI loop (ke = 1, lam = 8) stable on the design model, sedan,
mu = 1, from an independent review of the analysis, given to three significant figures:
ours must round to the same figures."""


def _three_figures(value):
    return float(f"{value:.3g}")


def hand_built_pbc_loop(vehicle, mu, vx, lam, gain):
    """(beta, r, e_dot, e, int z) under delta = -gain (z + int z), z = e_dot + lam e, written
    out from Tagne (1) and (3) without the code's design model."""
    v = vehicle
    a11 = -mu * (v.Cf + v.Cr) / (v.m * vx)
    a12 = -1.0 - mu * (v.Lf * v.Cf - v.Lr * v.Cr) / (v.m * vx**2)
    a21 = -mu * (v.Lf * v.Cf - v.Lr * v.Cr) / v.Iz
    a22 = -mu * (v.Lf**2 * v.Cf + v.Lr**2 * v.Cr) / (v.Iz * vx)
    b1, b2 = mu * v.Cf / (v.m * vx), mu * v.Lf * v.Cf / v.Iz
    delta = -gain * np.array([0.0, 0.0, 1.0, lam, 1.0])  # steer per state
    rows = np.array([[a11, a12, 0, 0, 0], [a21, a22, 0, 0, 0], [vx * a11, vx * (a12 + 1), 0, 0, 0],
                     [0, 0, 1, 0, 0], [0, 0, 1, lam, 0]], dtype=float)
    return rows + np.outer([b1, b2, vx * b1, 0.0, 0.0], delta)


def test_pbc_pi_min_stable_gain_matches_the_independent_review():
    for vx, figure in REVIEW_MIN_GAIN.items():
        stable = stable_gains(SEDAN, 1.0, vx, PBCGains())
        assert stable.is_interval and math.isinf(stable.intervals[0][1])
        assert _three_figures(stable.minimum) == figure
        # The boundary is where the hand-built loop's largest real part crosses zero.
        below = np.linalg.eigvals(hand_built_pbc_loop(SEDAN, 1.0, vx, 8.0, stable.minimum * (1 - 1e-6)))
        above = np.linalg.eigvals(hand_built_pbc_loop(SEDAN, 1.0, vx, 8.0, stable.minimum * (1 + 1e-6)))
        assert below.real.max() > 0 > above.real.max()
    poles = np.linalg.eigvals(hand_built_pbc_loop(SEDAN, 1.0, 20.0, 8.0, 0.015))
    np.testing.assert_allclose(np.sort_complex(poles[poles.real > 0]), [0.162 - 3.820j, 0.162 + 3.820j], atol=5e-4)


def test_pbc_pi_loop_matrix_is_the_hand_built_one():
    g = PBCGains(lam=3.0, kP=0.2, kI=0.2)
    np.testing.assert_allclose(np.sort_complex(pbc_pi_loop_poles(SEDAN, 0.8, 17.0, g)),
                               np.sort_complex(np.linalg.eigvals(hand_built_pbc_loop(SEDAN, 0.8, 17.0, 3.0, 0.2))),
                               rtol=1e-9)


def test_gain_boundaries_with_lag_and_delay_are_the_exact_delay_gain_margins():
    """With the 0.05 s lag and a 20 ms delay the loop is stable for g between the gains
    1/|L(jw)| at the two frequencies where L(s) = (1 + 1/s) Hz(s) e^(-sT)/(tau s + 1), exact
    delay, crosses the negative real axis (the code uses a Pade approximation); within 0.2 %."""
    lam, vx, tau, delay = 8.0, 20.0, 0.05, 0.02
    k = h0_coefficients(SEDAN, 1.0, vx)

    def loop(w):
        s = 1j * w
        h0_value = (k.a * s**2 + k.b * s + k.c) / (s**2 + k.d * s + k.f)
        return (1 + 1 / s) * h0_value * (s + lam) / s**2 * np.exp(-s * delay) / (tau * s + 1)

    grid = np.logspace(-1, 2, 3001)  # up to 100 rad/s: above, the delay alone turns the phase (small |L|)
    imag = loop(grid).imag
    crossings = [brentq(lambda w: loop(w).imag, grid[i], grid[i + 1]) for i in np.flatnonzero(np.diff(np.sign(imag)))
                 if loop(grid[i]).real < 0]
    assert len(crossings) == 2
    expected = sorted(1.0 / abs(loop(w)) for w in crossings)
    stable = stable_gains(SEDAN, 1.0, vx, PBCGains(), actuator_lag=tau, delay=delay)
    assert stable.is_interval
    np.testing.assert_allclose(stable.intervals[0], expected, rtol=2e-3)


def test_a_stable_set_that_is_not_an_interval_is_reported():
    """lam = 0.5 at 30 m/s with the lag and the delay: two stable windows (see the stability map)."""
    stable = stable_gains(SEDAN, 1.0, 30.0, PBCGains(lam=0.5), actuator_lag=0.05, delay=0.02)
    assert len(stable.intervals) == 2 and not stable.is_interval
    (_, gap_low), (gap_high, _) = stable.intervals
    middle = math.sqrt(gap_low * gap_high)
    assert pbc_pi_loop_poles(SEDAN, 1.0, 30.0, PBCGains(lam=0.5, kP=middle, kI=middle), 1.0, 0.05, 0.02).real.max() > 0
    assert not stable.contains(middle) and stable.contains(gap_low * 0.99)


def test_shipped_margin_gains_keep_a_margin_of_two_where_larger_lam_cannot():
    speeds = np.arange(5.0, 30.01, 1.0)
    shipped = PBCGains(**MARGIN_GAINS)
    sets = [stable_gains(SEDAN, 1.0, vx, shipped, actuator_lag=0.05, delay=0.02) for vx in speeds]
    assert min(gain_margin(s, shipped.kP) for s in sets) >= MARGIN
    assert shipped.kP == shipped.kI
    larger = [stable_gains(SEDAN, 1.0, vx, PBCGains(lam=1.0), actuator_lag=0.05, delay=0.02) for vx in speeds]
    assert margin_window(larger, MARGIN) == ()


def test_cli_json_is_one_object_with_the_review_figures(capsys):
    assert main(["analyze", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    gains = {row["speed"]: row["gain"] for row in result["pbc_pi_min_stable_gain"]}
    for vx, figure in REVIEW_MIN_GAIN.items():
        assert _three_figures(gains[vx]) == figure
    assert [row["speed"] for row in result["mu0"]] == [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0]
    assert result["mu0"][0]["mu0"] == pytest.approx(mu0(SEDAN, 10.0), rel=1e-12)
    assert result["positive_real"]["h0_strongly_spr"] is True and result["positive_real"]["hz_positive_real"] is False
    unstable = [pair for pair in result["poles"]["pbc_pi"] if pair[0] > 0]
    np.testing.assert_allclose(sorted(unstable), [[0.1617, -3.8203], [0.1617, 3.8203]], atol=1e-3)
    assert result["poles"]["smc"]["surface"] == [[-8.0, 0.0]]
    assert len(result["poles"]["ii"]) == 5 and all(len(pair) == 2 for pair in result["poles"]["ii"])
    choice = result["pbc_pi_gain_choice"]
    assert choice["variants"]["pbc_pi_margin"]["gains"]["kP"] == MARGIN_GAINS["kP"]
    margins = {row["speed"]: row for row in choice["variants"]["pbc_pi_margin"]["per_speed"]}
    assert all(margins[vx]["gain_margin"] >= MARGIN for vx in (10.0, 20.0, 30.0))
    assert margins[20.0]["delay_margin"] > choice["sensing_delay"]
    assert len(margins[30.0]["stable_set"]) == 2 and len(margins[20.0]["stable_set"]) == 1  # cf. the stability map
    assert all(row["gain_margin"] == 0 and row["delay_margin"] == 0 for row in choice["variants"]["pbc_pi"]["per_speed"])


def test_cli_stability_map_writes_png_and_pdf(tmp_path, capsys):
    assert main(["analyze", "--stability-map", str(tmp_path / "map"), "--speeds", "20:20:1"]) == 0
    assert (tmp_path / "map.png").stat().st_size > 10000 and (tmp_path / "map.pdf").is_file()
    assert "min kP = kI" in capsys.readouterr().out


def test_delay_margin_is_the_exact_phase_margin_over_the_crossover_frequency():
    """pbc_pi_margin at 20 m/s behind the 0.05 s lag: the delay that destabilises the loop is
    min over the gain crossovers w_c (|L(jw_c)| = 1, L without delay, exact) of PM / w_c, with PM
    the phase margin there; within 0.5 % (the code uses a Pade approximation)."""
    gains, vx, tau = PBCGains(**MARGIN_GAINS), 20.0, 0.05
    k = h0_coefficients(SEDAN, 1.0, vx)

    def loop(w):
        s = 1j * w
        h0_value = (k.a * s**2 + k.b * s + k.c) / (s**2 + k.d * s + k.f)
        return (gains.kP + gains.kI / s) * h0_value * (s + gains.lam) / s**2 / (tau * s + 1)

    grid = np.logspace(-2, 3, 5001)
    magnitude = np.abs(loop(grid)) - 1.0
    crossovers = [brentq(lambda w: abs(loop(w)) - 1.0, grid[i], grid[i + 1])
                  for i in np.flatnonzero(np.diff(np.sign(magnitude)))]
    delays = [np.mod(np.angle(loop(w)) + np.pi, 2 * np.pi) / w for w in crossovers]
    assert delay_margin(SEDAN, 1.0, vx, gains, tau) == pytest.approx(min(delays), rel=5e-3)
    assert delay_margin(SEDAN, 1.0, vx, PBCGains(), tau) == 0.0  # the paper's gains: unstable without delay
