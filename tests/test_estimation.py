"""The sideslip Kalman filter against the exact linear model simulated with scipy."""

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

from evaluator.analysis.transfer import BETA, E, E_DOT, R, design_model
from evaluator.errors import ConfigError
from evaluator.sensing.estimation import KalmanParams, SideslipKalmanFilter, phi_functions
from evaluator.vehicle.params import PRESETS, vehicle_preset, with_model_error

SEDAN = vehicle_preset("rajamani_sedan")
DT = 0.01
SETTLED = 200
"""Samples (2 s) left out of the RMS errors: the filter's transient from a wrong prior."""


def continuous_inputs(vehicle, mu, vx):
    """A and the input columns (delta, rho, w_a, w_r) of the design model (4)-(5) with the
    filter's disturbances: w_a [m/s^2] a lateral acceleration, w_r [rad/s^2] a yaw acceleration."""
    model = design_model(vehicle, mu, vx)
    w_a = np.array([1.0 / vx, 0.0, 1.0, 0.0])  # beta_dot += w_a/Vx, e_ddot = Vx (beta_dot + r) ... += w_a
    w_r = np.array([0.0, 1.0, 0.0, 0.0])
    return model.A, np.column_stack([model.B1, model.B2, w_a, w_r])


def zoh(vehicle, mu, vx, dt=DT):
    """Exact zero-order hold by scipy's matrix exponential of the augmented system."""
    A, B = continuous_inputs(vehicle, mu, vx)
    augmented = np.zeros((8, 8))
    augmented[:4, :4], augmented[:4, 4:] = A * dt, B * dt
    exp = scipy.linalg.expm(augmented)
    return exp[:4, :4], exp[:4, 4:]


def simulate(vehicle, mu, duration=30.0, disturbance_std=(0.0, 0.0), seed=0, scale_step_std=0.0):
    """A drive on the exact linear model: speed 10 -> 30 m/s over 20 s, curvature 0.01 sin(2 pi t/12),
    steer = feed-forward (7) + a PD on the true error + a 0.005 rad, 0.7 Hz excitation.
    Inputs are held over each step (the filter's assumption); ``disturbance_std`` draws w_a, w_r
    per step from ``default_rng(seed)``, and ``scale_step_std`` [-] the steps of random walks of
    the relative errors of Cf and Cr (the filter's c_f, c_r). Returns t, vx, rho, delta, x
    (x[k] at the end of step k)."""
    rng = np.random.default_rng(seed)
    n = round(duration / DT)
    t = DT * np.arange(1, n + 1)
    vx = 10.0 + 20.0 * np.clip(t / 20.0, 0.0, 1.0)
    rho = 0.01 * np.sin(2 * np.pi * t / 12.0)
    v, L = vehicle, vehicle.wheelbase
    delta = np.empty(n)
    states = np.empty((n, 4))
    x = np.zeros(4)
    scales = np.zeros(2)
    for k in range(n):
        feed_forward = (L + v.m * vx[k] ** 2 * (v.Lr * v.Cr - v.Lf * v.Cf) / (mu * v.Cf * v.Cr * L)) * rho[k]
        delta[k] = feed_forward - 0.04 * x[E] - 0.04 * x[E_DOT] + 0.005 * math.sin(2 * math.pi * 0.7 * t[k])
        truth = dataclasses.replace(v, Cf=v.Cf * (1.0 + scales[0]), Cr=v.Cr * (1.0 + scales[1]))
        phi, gamma = zoh(truth, mu, vx[k])
        w = rng.standard_normal(2) * np.asarray(disturbance_std)
        x = phi @ x + gamma @ np.array([delta[k], rho[k], w[0], w[1]])
        scales += scale_step_std * rng.standard_normal(2)
        states[k] = x
    return t, vx, rho, delta, states


def run_filter(kf, data, noise_std=(0.0, 0.0, 0.0), seed=1, heading=True):
    """Estimates (n, 4) and variances (n, 4) from measurements of the simulated drive."""
    t, vx, rho, delta, states = data
    rng = np.random.default_rng(seed)
    heading_error = states[:, E_DOT] / vx - states[:, BETA]  # small-angle e_dot = Vx (psi_e + beta)
    estimates, variances = np.empty_like(states), np.empty_like(states)
    for k in range(len(t)):
        noise = rng.standard_normal(3) * np.asarray(noise_std)
        kf.step(vx[k], delta[k], rho[k], states[k, R] + noise[0], states[k, E] + noise[1],
                heading_error[k] + noise[2] if heading else None)
        estimates[k] = kf.state
        variances[k] = np.diag(kf.covariance)[:4]
    return estimates, variances


def rms(errors):
    return np.sqrt(np.mean(errors[SETTLED:] ** 2, axis=0))


@pytest.fixture(scope="module")
def drive():
    return simulate(SEDAN, 1.0)


@pytest.mark.parametrize("name", sorted(PRESETS))
@pytest.mark.parametrize("vx", [1.0, 5.0, 20.0, 45.0])
def test_transition_is_the_exact_zero_order_hold(name, vx):
    vehicle, mu = vehicle_preset(name), 0.8
    kf = SideslipKalmanFilter(vehicle, mu, KalmanParams(), DT)
    phi, gamma = kf.transition(vx)
    expected_phi, expected_gamma = zoh(vehicle, mu, vx)
    np.testing.assert_allclose(phi, expected_phi, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(gamma, expected_gamma, rtol=1e-12, atol=1e-14 * np.abs(expected_gamma).max())
    # With the stiffness errors c_f = 0.3, c_r = -0.2: the model with Cf 1.3 and Cr 0.8 times.
    phi, gamma = kf.transition(vx, 0.3, -0.2)
    expected_phi, expected_gamma = zoh(dataclasses.replace(vehicle, Cf=1.3 * vehicle.Cf, Cr=0.8 * vehicle.Cr), mu, vx)
    np.testing.assert_allclose(phi, expected_phi, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(gamma, expected_gamma, rtol=1e-12, atol=1e-14 * np.abs(expected_gamma).max())


@pytest.mark.parametrize("z", [(0.0, 0.0, 0.0, 0.0), (-0.1, -0.009, 0.27, -0.1), (-2.4, 0.5, 0.3, -1.7),
                               (0.3, 1.2, -1.1, 0.2), (-5.0, 4.0, -3.0, -6.0)])
def test_phi_functions_match_the_augmented_exponential(z):
    """phi_k(Z) are the blocks of expm([[Z, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]).
    Absolute 1e-13: phi_k = Z phi_(k+1) + I/k! cancels when phi_k is small next to I (|Z| ~ 10)."""
    Z = np.array(z).reshape(2, 2)
    augmented = np.zeros((8, 8))
    augmented[:2, :2] = Z
    for block in range(3):
        augmented[2 * block:2 * block + 2, 2 * block + 2:2 * block + 4] = np.eye(2)
    exp = scipy.linalg.expm(augmented)
    for k, phi in enumerate(phi_functions(*z)):
        np.testing.assert_allclose(np.reshape(phi, (2, 2)), exp[:2, 2 * k:2 * k + 2], rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("z", [(math.inf, 0.0, 0.0, 0.0), (0.1, -math.inf, 0.0, 0.0), (math.nan, 0.0, 0.0, 0.0)])
def test_phi_functions_of_a_non_finite_matrix_are_nan_and_return(z):
    """A diverged state gives an infinite Z: the series' remainder bound never falls, so the
    term count must not be looped for. In a child process, so a regression fails instead of hanging."""
    code = ("import math, sys; from evaluator.sensing.estimation import phi_functions; "
            "blocks = phi_functions(*map(float, sys.argv[1:])); "
            "sys.exit(0 if all(math.isnan(v) for b in blocks for v in b) else 3)")
    done = subprocess.run([sys.executable, "-c", code, *map(str, z)], timeout=120,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert done.returncode == 0


def test_tracks_exactly_without_noise_from_the_true_initial_state(drive):
    """Same model, noise-free measurements, prior = truth: every innovation is zero up to
    rounding, so the estimate is the truth (rounding over 3000 steps: 1e-10)."""
    kf = SideslipKalmanFilter(SEDAN, 1.0, KalmanParams(), DT)
    t, vx, rho, delta, states = drive
    # The prior is the state at the first sample; the first call only corrects.
    kf.reset(*states[0])
    estimates, _ = run_filter(kf, (t, vx, rho, delta, states))
    np.testing.assert_allclose(estimates, states, rtol=0, atol=1e-10)


def test_converges_from_a_wrong_prior_and_its_covariance_bounds_the_error(drive):
    """Measurement noise only (the truth has no process noise). The filter's covariance assumes
    more noise than the truth has, so with seed 1 its variances bound the actual mean squared
    errors (RMS error over standard deviation 0.64-0.83; over seeds 0-5 at most 1.29, beta
    with seed 5); the RMS errors are asserted against those bounds and against the numbers
    measured with seed 1 (beta 0.22 mrad, e_dot 0.0066 m/s; at most 0.34 mrad and 0.0078 m/s
    over seeds 0-5), with 25 % margin. The former filter (an additive lateral-acceleration
    bias, white densities 0.03 and 0.1) gave 0.39 mrad and 0.0076 m/s."""
    params = KalmanParams()
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    kf.reset(beta=0.02, yaw_rate=0.05, lateral_error_rate=0.3, lateral_error=0.2)
    estimates, variances = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std,
                                                  params.heading_error_std))
    errors = estimates - drive[4]
    error_rms = rms(errors)
    bound = np.sqrt(np.mean(variances[SETTLED:], axis=0))
    assert np.all(error_rms <= bound)
    assert error_rms[BETA] < 0.43e-3 and error_rms[E_DOT] < 0.0098
    assert error_rms[BETA] < 0.1 * np.sqrt(np.mean(drive[4][:, BETA] ** 2))  # 10 % of beta's own RMS
    # From a 20 mrad prior error: within 2.3 mrad of the truth after 0.2 s (0.77 measured, 1.83
    # at most over seeds 0-5), and within 3 of the filter's standard deviations throughout.
    assert np.abs(errors[20:, BETA]).max() < 2.3e-3
    assert np.all(np.abs(errors[:, BETA]) < 3 * np.sqrt(variances[:, BETA]))


def test_covariance_is_consistent_when_the_truth_has_the_assumed_noise():
    """Truth driven by the filter's own process noise, measurements with its measurement noise:
    the mean squared errors equal the mean variances the filter reports (ratio 1 within the
    sampling spread of 2800 correlated samples and the extended filter's linearisation in the
    stiffness errors; measured 0.68-1.33 over seeds 0 and 2-5, 2.19 for beta with seed 1)."""
    params = KalmanParams()
    disturbance_std = (params.lateral_accel_density / math.sqrt(DT), params.yaw_accel_density / math.sqrt(DT))
    data = simulate(SEDAN, 1.0, disturbance_std=disturbance_std, seed=3,
                    scale_step_std=params.stiffness_scale_density * math.sqrt(DT))
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    estimates, variances = run_filter(kf, data, (params.yaw_rate_std, params.lateral_error_std,
                                                 params.heading_error_std))
    ratio = rms(estimates - data[4]) ** 2 / np.mean(variances[SETTLED:], axis=0)
    assert np.all((0.7 < ratio) & (ratio < 1.4)), ratio


@pytest.mark.parametrize("error, beta_rms_max", [({"Cf": 0.6}, 0.29e-3), ({"Cf": 1.4}, 0.35e-3),
                                                 ({"m": 1.2}, 1.0e-3)])
def test_robust_to_a_wrong_model(drive, error, beta_rms_max):
    """The paper's robustness case: the filter's model has a 40 % stiffness or 20 % mass error.
    Bounds: the largest RMS beta error over seeds 0-3 (0.23, 0.28, 0.80 mrad: the stiffness
    errors c_f, c_r take up a wrong Cf; the filter with an additive bias gave 2.7, 2.3, 1.9
    and the 4-state one 2.0, 3.1, 2.6) plus 25 %; all stay below 40 % of beta's own RMS (10
    mrad on this drive)."""
    params = KalmanParams()
    kf = SideslipKalmanFilter(with_model_error(SEDAN, error), 1.0, params, DT)
    estimates, _ = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std, params.heading_error_std))
    beta_error = rms(estimates - drive[4])[BETA]
    assert beta_error < beta_rms_max
    assert beta_error < 0.4 * np.sqrt(np.mean(drive[4][:, BETA] ** 2))


def test_without_heading_error_beta_is_still_observable(drive):
    """Yaw rate and lateral error only (the paper's sensors): beta is seen through the tyre
    model; from a wrong prior the estimate still converges, within the filter's own bound
    (0.19 mrad measured with seed 1, at most 0.24 over seeds 0-5, plus 25 %; 0.22 with the
    heading error: see the module docstring)."""
    params = KalmanParams()
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    kf.reset(beta=0.02)
    estimates, variances = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std, 0.0),
                                      heading=False)
    error_rms = rms(estimates - drive[4])
    assert np.all(error_rms <= np.sqrt(np.mean(variances[SETTLED:], axis=0)))
    assert error_rms[BETA] < 0.3e-3


def test_step_returns_the_estimate_and_its_spread():
    kf = SideslipKalmanFilter(SEDAN, 1.0, KalmanParams(), DT)
    first = kf.step(20.0, 0.0, 0.0, 0.01, 0.1, 0.0)
    # The first call only corrects: r and e move toward the measurements from the zero prior.
    assert 0.0 < first.yaw_rate < 0.01 and 0.0 < first.lateral_error < 0.1
    assert first.beta == kf.state[BETA] and first.lateral_error_rate == kf.state[E_DOT]
    assert first.beta_std == pytest.approx(math.sqrt(kf.covariance[BETA][BETA]))
    assert first.lateral_error_rate_std == pytest.approx(math.sqrt(kf.covariance[E_DOT][E_DOT]))
    P = np.array(kf.covariance)
    np.testing.assert_array_equal(P, P.T)
    assert np.all(np.linalg.eigvalsh(P) > 0)


def test_below_min_speed_the_model_is_evaluated_at_min_speed():
    params = KalmanParams(min_speed=2.0)
    slow, fast = (SideslipKalmanFilter(SEDAN, 1.0, params, DT) for _ in range(2))
    for kf, vx in ((slow, 0.3), (fast, 2.0)):
        for _ in range(3):
            kf.step(vx, 0.01, 0.0, 0.001, 0.01, 0.002)
    assert slow.state == fast.state


@pytest.mark.parametrize("field", ["yaw_rate_std", "lateral_error_std", "heading_error_std",
                                   "lateral_accel_density", "yaw_accel_density", "stiffness_scale_density",
                                   "min_speed"])
def test_params_are_validated(field):
    with pytest.raises(ConfigError, match=field):
        KalmanParams(**{field: -1.0})
    with pytest.raises(ConfigError, match=field):
        KalmanParams(**{field: math.nan})


def test_filter_arguments_are_validated():
    with pytest.raises(ConfigError, match="mu"):
        SideslipKalmanFilter(SEDAN, 0.0, KalmanParams(), DT)
    with pytest.raises(ConfigError, match="dt"):
        SideslipKalmanFilter(SEDAN, 1.0, KalmanParams(), 0.0)


@pytest.mark.parametrize("vx", [10.0, 20.0, 30.0])
def test_steady_state_covariance_is_the_riccati_solution(vx):
    """Zero inputs and measurements on a straight at constant speed: the estimate stays zero,
    so the axle forces are zero, the stiffness errors do not couple, and the design-model
    block of the covariance converges to the steady state of the discrete Riccati equation
    (scipy.linalg.solve_discrete_are, an independent solver) for Phi, the process noise and
    the three measurements. Its e_dot standard deviation is what the filter expects of its
    e_dot error with its noise model (README, "Estimation")."""
    params = KalmanParams()
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    for _ in range(20000):
        kf.step(vx, 0.0, 0.0, 0.0, 0.0, 0.0)
    phi, gamma = (np.array(matrix) for matrix in kf.transition(vx))
    G = gamma[:, 2:]
    Q = G @ np.diag([params.lateral_accel_density**2 / DT, params.yaw_accel_density**2 / DT]) @ G.T
    H = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-1.0, 0.0, 1.0 / vx, 0.0]])
    noise = np.diag([params.yaw_rate_std**2, params.lateral_error_std**2, params.heading_error_std**2])
    prior = scipy.linalg.solve_discrete_are(phi.T, H.T, Q, noise)
    posterior = prior - prior @ H.T @ np.linalg.solve(H @ prior @ H.T + noise, H @ prior)
    np.testing.assert_allclose(np.array(kf.covariance)[:4, :4], posterior, rtol=1e-6, atol=1e-14)
