"""The sideslip Kalman filter against the exact linear model simulated with scipy, and with
Magic Formula tyres against the nonlinear single-track model integrated by scipy."""

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from evaluator.analysis.transfer import BETA, E, E_DOT, R, design_model
from evaluator.errors import ConfigError
from evaluator.sensing.estimation import ACCELERATION, SPEED, KalmanParams, SideslipKalmanFilter, phi_functions
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import PRESETS, vehicle_preset, with_model_error
from evaluator.vehicle.plants import static_axle_loads
from evaluator.vehicle.tyres import (magic_formula_axle_force, magic_formula_factor, magic_formula_force,
                                      magic_formula_slope)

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


def held(samples, k):
    """What the filter holds over step k: the mean of the samples at the step's ends (the
    first step, which the filter does not predict, holds its own sample)."""
    return 0.5 * (samples[max(k - 1, 0)] + samples[k])


def simulate(vehicle, mu, duration=30.0, disturbance_std=(0.0, 0.0), seed=0, scale_step_std=0.0):
    """A drive on the exact linear model: speed 10 -> 30 m/s over 20 s, curvature 0.01 sin(2 pi t/12),
    steer = feed-forward (7) + a PD on the true error + a 0.005 rad, 0.7 Hz excitation.
    Speed, steer and curvature are sampled at the end of each step and the truth holds over
    step k the mean of the samples k - 1 and k (the filter's assumption); ``disturbance_std``
    draws w_a, w_r per step from ``default_rng(seed)``, and ``scale_step_std`` [-] the steps of
    random walks of the relative errors of Cf, Cr and 1/Iz (the filter's c_f, c_r, c_z).
    Returns t, vx, rho, delta, x (x[k] at the end of step k)."""
    rng = np.random.default_rng(seed)
    n = round(duration / DT)
    t = DT * np.arange(1, n + 1)
    vx = 10.0 + 20.0 * np.clip(t / 20.0, 0.0, 1.0)
    rho = 0.01 * np.sin(2 * np.pi * t / 12.0)
    v, L = vehicle, vehicle.wheelbase
    delta = np.empty(n)
    states = np.empty((n, 4))
    x = np.zeros(4)
    scales = np.zeros(3)
    for k in range(n):
        feed_forward = (L + v.m * vx[k] ** 2 * (v.Lr * v.Cr - v.Lf * v.Cf) / (mu * v.Cf * v.Cr * L)) * rho[k]
        delta[k] = feed_forward - 0.04 * x[E] - 0.04 * x[E_DOT] + 0.005 * math.sin(2 * math.pi * 0.7 * t[k])
        truth = dataclasses.replace(v, Cf=v.Cf * (1.0 + scales[0]), Cr=v.Cr * (1.0 + scales[1]),
                                    Iz=v.Iz / (1.0 + scales[2]))
        phi, gamma = zoh(truth, mu, held(vx, k))
        w = rng.standard_normal(2) * np.asarray(disturbance_std)
        x = phi @ x + gamma @ np.array([held(delta, k), held(rho, k), w[0], w[1]])
        scales += scale_step_std * rng.standard_normal(3)
        states[k] = x
    return t, vx, rho, delta, states


def linear_filter(vehicle, params=KalmanParams()):
    """The filter with the design model's linear tyres, Tagne (1): the truth of :func:`simulate`."""
    return SideslipKalmanFilter(vehicle, 1.0, params, DT, tyres="linear")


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
    # And the yaw-acceleration gain error c_z = 0.25: the inertia Iz / 1.25.
    phi, gamma = kf.transition(vx, 0.3, -0.2, 0.25)
    expected_phi, expected_gamma = zoh(dataclasses.replace(vehicle, Cf=1.3 * vehicle.Cf, Cr=0.8 * vehicle.Cr,
                                                            Iz=vehicle.Iz / 1.25), mu, vx)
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
    kf = linear_filter(SEDAN)
    t, vx, rho, delta, states = drive
    # The prior is the state at the first sample; the first call only corrects.
    kf.reset(*states[0])
    estimates, _ = run_filter(kf, (t, vx, rho, delta, states))
    np.testing.assert_allclose(estimates, states, rtol=0, atol=1e-10)


def test_converges_from_a_wrong_prior_and_its_covariance_bounds_the_error(drive):
    """Measurement noise only (the truth has no process noise). With seed 1 the filter's
    covariance bounds the actual RMS errors of r, e_dot and e (RMS error over standard
    deviation 0.51-1.03 over seeds 0-5); beta's, whose error follows that of the slowly
    converging stiffness errors c_f, c_r, c_z, reaches 1.47 of its standard deviation with
    seed 1 (0.51-1.47 over seeds 0-5: few independent samples, and the extended filter is
    overconfident in beta, see the next test). The RMS errors are asserted against the
    numbers measured with seed 1 (beta 0.30 mrad, e_dot 0.0028 m/s; at most 0.30 mrad and
    0.0039 m/s over seeds 0-5) with 25 % margin; the filter with the densities 0.003, 0.003
    and 0.01 and no c_z gave 0.22 mrad and 0.0066 m/s, the one with an additive
    lateral-acceleration bias 0.39 mrad and 0.0076 m/s."""
    params = KalmanParams()
    kf = linear_filter(SEDAN, params)
    kf.reset(beta=0.02, yaw_rate=0.05, lateral_error_rate=0.3, lateral_error=0.2)
    estimates, variances = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std,
                                                  params.heading_error_std))
    errors = estimates - drive[4]
    error_rms = rms(errors)
    bound = np.sqrt(np.mean(variances[SETTLED:], axis=0))
    assert np.all(error_rms[[R, E_DOT, E]] <= bound[[R, E_DOT, E]])
    assert error_rms[BETA] < 1.6 * bound[BETA]
    assert error_rms[BETA] < 0.38e-3 and error_rms[E_DOT] < 0.0049
    assert error_rms[BETA] < 0.1 * np.sqrt(np.mean(drive[4][:, BETA] ** 2))  # 10 % of beta's own RMS
    # From a 20 mrad prior error: within 2.3 mrad of the truth after 0.2 s (1.33 measured, 1.90
    # at most over seeds 0-5), and within 3 of the filter's standard deviations throughout.
    assert np.abs(errors[20:, BETA]).max() < 2.3e-3
    assert np.all(np.abs(errors[:, BETA]) < 3 * np.sqrt(variances[:, BETA]))


@pytest.mark.parametrize("seed", [1, 3])
def test_covariance_is_consistent_when_the_truth_has_the_assumed_noise(seed):
    """Truth driven by the filter's own process noise, measurements with its measurement noise:
    the mean squared errors equal the mean variances the filter reports. With the scales known
    (their prior and random walk 1e-6: a linear Kalman filter) the ratio is 1 within the
    sampling spread of 2800 correlated samples (0.50-1.31 over seeds 0-5, 0.58-0.96 with seeds
    1 and 3). With the scales estimated, r, e_dot and e stay within that spread (0.75-1.49
    over seeds 0-5); beta's ratio is 2.1-3.2 (seed 1: 3.16, seed 3: 2.13): the extended
    filter is overconfident in beta, by 1.5-1.8 in standard deviation, and more so the lower
    its densities (1.8-2.5 with the densities 0.001, 0.002, 0.001, 0.001; the filter with
    0.003, 0.003, 0.01 and no c_z: 0.68-1.33, 2.19 with seed 1). A Jacobian of the scales
    taken at the step's midpoint (1-4 % off a finite difference of the step, 2-11 % at its
    start) did not change that."""
    known = KalmanParams(stiffness_scale_density=1e-6, yaw_gain_scale_density=1e-6,
                         initial_stiffness_scale_std=1e-6, initial_yaw_gain_scale_std=1e-6)
    for params, scale_density in ((known, 0.0), (KalmanParams(), KalmanParams().stiffness_scale_density)):
        disturbance_std = (params.lateral_accel_density / math.sqrt(DT), params.yaw_accel_density / math.sqrt(DT))
        data = simulate(SEDAN, 1.0, disturbance_std=disturbance_std, seed=seed, scale_step_std=scale_density * math.sqrt(DT))
        kf = linear_filter(SEDAN, params)
        estimates, variances = run_filter(kf, data, (params.yaw_rate_std, params.lateral_error_std,
                                                     params.heading_error_std))
        ratio = rms(estimates - data[4]) ** 2 / np.mean(variances[SETTLED:], axis=0)
        if params is known:
            assert np.all((0.5 < ratio) & (ratio < 1.4)), ratio
        else:
            assert np.all((0.6 < ratio[[R, E_DOT, E]]) & (ratio[[R, E_DOT, E]] < 1.5)), ratio
            assert 1.0 < ratio[BETA] < 4.0, ratio


@pytest.mark.parametrize("error, beta_rms_max", [({"Cf": 0.6}, 0.29e-3), ({"Cf": 1.4}, 0.35e-3),
                                                 ({"m": 1.2}, 0.33e-3), ({"m": 1.4}, 0.37e-3),
                                                 ({"m": 0.6}, 0.71e-3)])
def test_robust_to_a_wrong_model(drive, error, beta_rms_max):
    """The paper's robustness case: the filter's model has a 40 % stiffness or a 20 % or 40 %
    mass error. Bounds: the largest RMS beta error over seeds 0-3 (0.29, 0.35, 0.26, 0.30,
    0.57 mrad: c_f, c_r take up a wrong Cf, and with c_z a wrong mass, which scales both axle
    forces and, to the yaw acceleration, the inverse inertia; without c_z m 1.2 gave 0.80 mrad,
    the filter with an additive bias 2.7, 2.3, 1.9, the 4-state one 2.0, 3.1, 2.6) plus 25 %,
    or the former bounds where they still hold (Cf); all stay below 40 % of beta's own RMS
    (10 mrad on this drive)."""
    params = KalmanParams()
    kf = linear_filter(with_model_error(SEDAN, error), params)
    estimates, _ = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std, params.heading_error_std))
    beta_error = rms(estimates - drive[4])[BETA]
    assert beta_error < beta_rms_max
    assert beta_error < 0.4 * np.sqrt(np.mean(drive[4][:, BETA] ** 2))


def test_without_heading_error_beta_is_still_observable(drive):
    """Yaw rate and lateral error only (the paper's sensors): beta is seen through the tyre
    model; from a wrong prior the estimate still converges (0.31 mrad with seed 1, 0.12-0.65
    over seeds 0-5, plus 25 %; with the heading error 0.12-0.30; the filter with the densities
    0.003, 0.003, 0.01 and no c_z gave 0.19, at most 0.24), within 1.5 of the filter's own
    bound for beta (within it for r, e_dot and e)."""
    params = KalmanParams()
    kf = linear_filter(SEDAN, params)
    kf.reset(beta=0.02)
    estimates, variances = run_filter(kf, drive, (params.yaw_rate_std, params.lateral_error_std, 0.0),
                                      heading=False)
    error_rms = rms(estimates - drive[4])
    bound = np.sqrt(np.mean(variances[SETTLED:], axis=0))
    assert np.all(error_rms[[R, E_DOT, E]] <= bound[[R, E_DOT, E]])
    assert error_rms[BETA] < 1.5 * bound[BETA]
    assert error_rms[BETA] < 0.39e-3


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
                                   "yaw_gain_scale_density", "initial_yaw_gain_scale_std", "min_speed"])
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
    with pytest.raises(ConfigError, match="tyres 'pacejka' is not allowed; allowed: linear, magic_formula"):
        SideslipKalmanFilter(SEDAN, 1.0, KalmanParams(), DT, tyres="pacejka")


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


@pytest.mark.parametrize("alpha", [-0.3, -0.05, 0.0, 0.01, 0.08, 0.4])
def test_magic_formula_slope_is_the_derivative_of_the_force(alpha):
    """Against a central difference of evaluator.vehicle.tyres.magic_formula_force (step 1e-6
    rad: truncation about 1e-12 relative)."""
    tyre = SEDAN.tyre_front
    load = static_axle_loads(SEDAN.m, SEDAN.Lf, SEDAN.Lr)[0]
    B = magic_formula_factor(SEDAN.Cf, load, tyre.C)
    h = 1e-6
    numeric = (magic_formula_force(alpha + h, 0.9, load, B, tyre.C, tyre.E)
               - magic_formula_force(alpha - h, 0.9, load, B, tyre.C, tyre.E)) / (2 * h)
    assert magic_formula_slope(alpha, 0.9 * load, B, tyre.C, tyre.E) == pytest.approx(numeric, rel=1e-8, abs=1e-3)


def nonlinear_drive(vehicle, mu, vx=20.0, duration=12.0, acceleration=0.0, curvature=0.015):
    """The design model's states with the Magic Formula axle forces of the vehicle's tyres
    (the front force along the wheel), small-angle slips, the speed ``vx + acceleration t``
    and the axle loads with the load transfer ``m acceleration h / L``: curvature
    ``curvature sin(2 pi t/8)`` (lateral acceleration up to 6 m/s^2 at 20 m/s with the
    default, 0.6 of the peak),
    steer = feed-forward (7) + a PD on the true error + a 0.01 rad, 0.7 Hz excitation, held
    over each step at the mean of its end samples; integrated step by step by scipy's
    solve_ivp (DOP853, rtol 1e-11). Returns t, vx (sampled), rho, delta, x."""
    v, L = vehicle, vehicle.wheelbase
    static = static_axle_loads(v.m, v.Lf, v.Lr)
    transfer = v.m * acceleration * v.h_cg / L
    loads = (static[0] - transfer, static[1] + transfer)
    n = round(duration / DT)
    t = DT * np.arange(1, n + 1)
    speeds = vx + acceleration * t
    rho = curvature * np.sin(2 * np.pi * t / 8.0)
    delta = np.empty(n)
    states = np.empty((n, 4))

    def rates(time, x, steer, curvature):
        beta, r, u = x[BETA], x[R], vx + acceleration * time
        front = magic_formula_axle_force(steer - beta - v.Lf * r / u, mu, loads[0], v.Cf, static[0], v.tyre_front.C,
                                         v.tyre_front.E) * math.cos(steer)
        rear = magic_formula_axle_force(-beta + v.Lr * r / u, mu, loads[1], v.Cr, static[1], v.tyre_rear.C,
                                        v.tyre_rear.E)
        beta_dot = (front + rear) / (v.m * u) - r
        return [beta_dot, (v.Lf * front - v.Lr * rear) / v.Iz, u * (beta_dot + r) - u**2 * curvature, x[E_DOT]]

    x = np.zeros(4)
    for k in range(n):
        u = speeds[k]
        feed_forward = (L + v.m * u**2 * (v.Lr * v.Cr - v.Lf * v.Cf) / (mu * v.Cf * v.Cr * L)) * rho[k]
        delta[k] = feed_forward - 0.04 * x[E] - 0.04 * x[E_DOT] + 0.01 * math.sin(2 * math.pi * 0.7 * t[k])
        x = scipy.integrate.solve_ivp(rates, (t[k] - DT, t[k]), x, method="DOP853", rtol=1e-11, atol=1e-13,
                                      args=(held(delta, k), held(rho, k))).y[:, -1]
        states[k] = x
    return t, speeds, rho, delta, states


def test_magic_formula_filter_follows_the_nonlinear_model_it_assumes():
    """Noise-free measurements of the nonlinear drive, prior = truth: the Magic Formula filter
    linearises the forces at its estimate over each step, so it tracks the truth up to the
    curvature of the tyre law over a step (RMS 2.5e-7 rad of beta and 8.8e-6 m/s of e_dot
    measured, bounds 3-4 times that); the linear-tyre filter misses the force's fall-off
    (RMS 1.7 mrad and 0.058 m/s, its c_f, c_r, c_z near -0.1 absorbing part of it). With the
    truth's Cf 20 % lower than the filter's model (a wrong cornering stiffness, the tyre law at
    (1 + c_f) alpha) c_f converges to -0.2 (-0.19998 measured)."""
    params = KalmanParams()
    t, vx, rho, delta, states = data = nonlinear_drive(SEDAN, 1.0)
    results = {}
    for tyres in ("magic_formula", "linear"):
        kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT, tyres=tyres)
        kf.reset(*states[0])
        estimates, _ = run_filter(kf, data)
        results[tyres] = rms(estimates - states)
    assert results["magic_formula"][BETA] < 1e-6 and results["magic_formula"][E_DOT] < 2.6e-5
    assert results["linear"][BETA] > 1000 * results["magic_formula"][BETA]
    softer = dataclasses.replace(SEDAN, Cf=0.8 * SEDAN.Cf)
    t, vx, rho, delta, states = data = nonlinear_drive(softer, 1.0)
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    kf.reset(*states[0])
    run_filter(kf, data)
    assert kf.scales[0] == pytest.approx(-0.2, abs=1e-3)


def test_the_estimate_is_predicted_over_the_sensing_delay():
    """Exact linear model at a constant speed and curvature, noise-free measurements taken
    ``delay`` steps late, prior = truth: given the wheel angles since the measurements'
    instant, the filter's beta and e_dot are those of the truth now (rounding: 1e-10); the
    filtered state stays at the measurements' instant."""
    delay, n, vx, curvature = 3, 600, 20.0, 0.004
    v = SEDAN
    phi, gamma = zoh(v, 1.0, vx)
    t = DT * np.arange(1, n + 1)
    delta = (v.wheelbase + v.understeer_gradient * vx**2) * curvature + 0.01 * np.sin(2 * np.pi * 0.9 * t)
    states = np.empty((n, 4))
    x = np.zeros(4)
    for k in range(n):
        x = phi @ x + gamma @ np.array([held(delta, k), curvature, 0.0, 0.0])
        states[k] = x
    kf = linear_filter(v)
    kf.reset(*states[0])
    heading_error = states[:, E_DOT] / vx - states[:, BETA]
    for k in range(delay, n):
        old = k - delay
        if old == 0:
            kf.step(vx, delta[0], curvature, states[0, R], states[0, E], heading_error[0])
            continue
        estimate = kf.step(vx, delta[old], curvature, states[old, R], states[old, E], heading_error[old],
                           steer_since=delta[old + 1:k + 1])
        assert estimate.beta == pytest.approx(states[k, BETA], abs=1e-10)
        assert estimate.lateral_error_rate == pytest.approx(states[k, E_DOT], abs=1e-10)
        assert kf.state == pytest.approx(tuple(states[old]), abs=1e-10)


def test_the_speed_tracker_finds_a_constant_acceleration():
    """Noise-free speeds of a constant acceleration (the tracker's model without jerk): its
    acceleration converges from the zero prior to the truth (1.5e-10 m/s^2 off after 1 s,
    1e-13 after 10 s)."""
    kf = SideslipKalmanFilter(SEDAN, 1.0, KalmanParams(), DT)
    for step in range(1001):
        kf.step(10.0 + 1.5 * DT * step, 0.0, 0.0, 0.0, 0.0, 0.0)
        if step == 100:
            assert kf.x[ACCELERATION] == pytest.approx(1.5, abs=1e-9)
    assert kf.x[ACCELERATION] == pytest.approx(1.5, abs=1e-12)
    assert kf.x[SPEED] == pytest.approx(25.0, abs=1e-9)


def test_the_load_transfer_of_the_tracked_acceleration_is_modelled():
    """The nonlinear drive accelerating at 1.5 m/s^2 from 12 to 24 m/s (front axle 5 % lighter,
    rear 8 % heavier; curvature amplitude 0.008 1/m, lateral acceleration up to 4.6 m/s^2),
    noise-free measurements, prior = truth: the speed tracker finds the acceleration within
    0.1 s, and the Magic Formula filter tracks the truth after 2 s (RMS 1.2e-7 rad of
    beta and 8.5e-6 m/s of e_dot measured, bounds about 4 times that); with no
    centre-of-gravity height in its model (no load transfer) it does not (0.18 mrad and 0.0054
    m/s, its c_f, c_r and c_mu taking up -0.05, +0.08 and -0.12)."""
    params = KalmanParams()
    t, vx, rho, delta, states = data = nonlinear_drive(SEDAN, 1.0, vx=12.0, duration=8.0, acceleration=1.5,
                                                       curvature=0.008)
    errors = {}
    for name, vehicle in (("transfer", SEDAN), ("none", dataclasses.replace(SEDAN, h_cg=1e-9))):
        kf = SideslipKalmanFilter(vehicle, 1.0, params, DT)
        kf.reset(*states[0])
        estimates, _ = run_filter(kf, data)
        errors[name] = np.sqrt(np.mean((estimates - states)[200:] ** 2, axis=0))
    assert errors["transfer"][BETA] < 5e-7 and errors["transfer"][E_DOT] < 3.1e-5, errors
    assert errors["none"][BETA] > 100 * errors["transfer"][BETA], errors


def test_the_sensors_filter_models_the_tyres_of_the_plant():
    """The linear plant's tyres are the design model's: its estimator's law is linear; the
    nonlinear plant's estimator has the Magic Formula (the force at 0.1 rad of slip is below
    the linear law's)."""
    from controllers.base import ControllerModel
    from evaluator.sensing.estimation import axle_acceleration
    from evaluator.sensing.sensors import SensorNoise, make_sensors

    model = ControllerModel(SEDAN, 1.0)
    forces = {}
    for plant in ("linear", "nonlinear"):
        estimator = make_sensors("estimated", SensorNoise(), np.random.default_rng(0), DT, model, plant,
                                 ActuatorParams.ideal(), DT).estimator
        forces[plant] = axle_acceleration(estimator.constants, 0.1, False)[0]
    assert forces["linear"] == pytest.approx(0.1 * SEDAN.Cf / SEDAN.m, rel=1e-12)
    assert forces["nonlinear"] < 0.9 * forces["linear"]
    with pytest.raises(ConfigError, match="unknown plant model 'rigid'; allowed: linear, nonlinear"):
        make_sensors("estimated", SensorNoise(), np.random.default_rng(0), DT, model, "rigid", ActuatorParams.ideal(), DT)


def test_a_wrong_friction_is_the_friction_scale():
    """The nonlinear drive on a road of friction 0.7 (lateral acceleration up to 0.87 of the
    peak) with the Magic Formula filter assuming 1.0, noise-free, prior = truth but the
    friction: a friction error scales an axle's peak and its stiffness alike, so c_f, c_r
    and c_mu converge to -0.3 (-0.3002, -0.3003, -0.3000 measured; beta 0.13 mrad RMS after 2
    s, 0.016 mrad over the last 4 s); with the friction scale held at zero the stiffness scales
    cannot make up for the lower peak (beta 7.2 mrad, e_dot 0.18 m/s RMS after 2 s)."""
    params = KalmanParams()
    t, vx, rho, delta, states = data = nonlinear_drive(SEDAN, 0.7)
    kf = SideslipKalmanFilter(SEDAN, 1.0, params, DT)
    kf.reset(*states[0])
    estimates, _ = run_filter(kf, data)
    np.testing.assert_allclose(kf.scales, (-0.3, -0.3, 0.0, -0.3), atol=2e-3)
    assert np.sqrt(np.mean((estimates[-400:, BETA] - states[-400:, BETA]) ** 2)) < 4e-5
    held = SideslipKalmanFilter(SEDAN, 1.0, dataclasses.replace(params, friction_scale_density=1e-9,
                                                                 initial_friction_scale_std=1e-9), DT)
    held.reset(*states[0])
    held_estimates, _ = run_filter(held, data)
    assert rms(held_estimates - states)[BETA] > 20 * rms(estimates - states)[BETA]
