"""Sideslip and lateral-error-rate estimation: an extended Kalman filter on the design model.

The paper's set-up (Tagne Section VI): yaw rate and lateral error are measured, the sideslip
``beta`` and the lateral-error rate ``e_dot`` are estimated on the bicycle model. The filter's
state is the design model's ``x = (beta, r, e_dot, e)`` of Tagne (4), its known inputs the
road-wheel angle ``delta`` and the path's heading rate per metre ``rho`` (its curvature on an
exact path), with axle forces ``F_f``, ``F_r`` at the slips ``alpha_f = delta - beta - Lf r/Vx``,
``alpha_r = -beta + Lr r/Vx``:

    beta_dot = (F_f + F_r)/(m Vx) - r + w_a/Vx                                         # Tagne (1)
    r_dot    = (1 + c_z) (Lf F_f - Lr F_r)/Iz + w_r                                    # Tagne (1)
    e_ddot   = Vx (beta_dot + r) - Vx^2 rho                                            # Tagne (3)

Tyres: the design model's ``F = mu C alpha`` (``tyres="linear"``), or, by default, the Magic
Formula of :func:`evaluator.vehicle.tyres.magic_formula_force` with the filter's own model
of the car (the controller's parameters: its ``Cf``, ``Cr``, its mass through the static
loads, the tyre shapes of its preset), its front force along the wheel: a car's estimator may
model the tyres it has, and a model error of the controller is still what the filter believes
(``Cf`` -40 % makes its law 40 % softer); the sensors give the linear plant a linear-tyre filter
(:data:`evaluator.vehicle.model_codes.FILTER_TYRES`: on paper_circuit, smc and ii seeds 0-1, the
Magic Formula filter on the linear plant had 49-60 % of e_dot's RMS, the linear one 19-23 %).
The axle force at the slip ``alpha`` is the law's at
``(1 + c_f) alpha`` (``(1 + c_r) alpha`` at the rear); ``c_f``, ``c_r`` and ``c_z``, the
relative error of the yaw-acceleration gain ``1/Iz``, are random-walk states, so the filter
is an extended Kalman filter, linearised in the slips at its estimate every step: the
transition of the design model at the tangent stiffnesses, plus the held accelerations by
which the forces differ from their tangents. A wrong cornering stiffness, whose peak force is
unchanged, is then exactly a constant ``c``; a wrong mass ``k m`` is ``c_f = c_r = k - 1`` (the
stiffness per unit of the filter's mass is the law's; its peak per unit mass is unchanged) and
``c_z = 1/k - 1``. A wrong friction ``k mu`` scales an axle's peak and stiffness alike: the
fourth scale ``c_mu`` multiplies the force and divides the slip, ``(1 + c_mu) F((1 + c) alpha /
(1 + c_mu))``, so that it changes the peak but not the stiffness and is told from ``c`` only by
the force's curvature (``c = c_mu = k - 1``; its prior spread is small, 0.1, because it is
poorly observable: with 0.3 the nominal e_dot error of one seed in six grew from 29 % to 32 %).
Without it, the friction unknown to the controller (road 1.0, model 0.6) gave 41-71 % of
e_dot's RMS (19-31 % with the former linear filter, 18-33 % with it). With
``tyres="linear"`` ``c_f``, ``c_r`` scale the stiffnesses and ``c_mu`` is held at zero (its
spread and random walk zero: a friction error is a stiffness error there).

Load transfer (Magic Formula only, as in the nonlinear plant): each axle's law is scaled by
its load, ``Fz0 -/+ m ax h / L``, at the longitudinal acceleration ``ax`` of a speed tracker
on the measured speed (:func:`track_speed`; no other signal). At paper_circuit's turn entry
after 2.5 m/s^2 of acceleration the front axle is 9 % lighter: without it the filter's e_dot
error from the model alone (the logged truth replayed without noise) was 19 % of e_dot's RMS,
with the true acceleration 7 %. The tracker's acceleration is noisy (0.05 m/s speed noise)
and lags the speed profile's steps, and each m/s^2 of it moves the steady-state sideslip by
about 0.7 mrad in a 3.6 m/s^2 turn: its jerk density trades that against the lag.

Process noise: white lateral and yaw accelerations ``w_a`` [m/s^2] (entering ``beta_dot`` as
``w_a/Vx`` and ``e_ddot`` as ``w_a``) and ``w_r`` [rad/s^2], held over a step (per-step variance
``density^2 / dt``), and the random walks of the scales.

Inputs over a step: the callers give the speed, wheel angle and heading rate at the
measurements' instant; the filter holds over the interval since the previous call the means
of those samples and the previous ones (the wheel angle lags the command continuously, the
speed ramps, the heading rate changes along the path), a second-order rule where holding the
latest sample is first-order and 5 ms early: on paper_circuit (smc, seed 0, the logged truth
replayed without noise, the filter's state at the measurements' instant) the e_dot error from
the model alone was 24 % of e_dot's RMS with the latest samples held and 3 % with the means.

Sensing delay: the measurements of a step are the truth ``delay`` steps earlier, so the filtered
state is of that instant; :func:`kalman_step` also predicts ``beta`` and ``e_dot`` over the
delay with the wheel angles since, reusing the step's linearisation (speed and heading rate
held). That is what the controller is given. The callers give those angles as the car knows
them: the measured, delayed angle moved by the commands issued since through the car's model
of its steering actuator (:func:`evaluator.sensing.steering.wheel_angles_since`, the plant
actuator's law and parameters), so the filter is given nothing the car could not know (from
``2cea4ff`` to ``63964ba`` it got the plant's true, undelayed angles since; with the actuator known the
estimates are the same to rounding).

Findings on paper_circuit (estimated sensing, the nonlinear plant; RMS e_dot error as a share
of e_dot's RMS, smc seed 0; README, "Estimation"): the design model's curvature as ``rho``
gave 62 %; the path's heading rate (the derivative of its heading along s: the reference
path's smoothed curvature is up to 4.7e-4 1/m off it where the curvature changes, 0.2 m/s^2
of e_ddot at 20 m/s; :class:`evaluator.road.reference_path.PolylinePath`) 48 %; relative
errors of the linear axle stiffnesses instead of an additive acceleration bias 38 % (the
linear tyres' Magic-Formula shortfall, 0.091 m/s^2 RMS, then had to be absorbed by process
noise); the Magic Formula, the interval means, the prediction over the delay and the yaw-gain
state 27 % (ii 30 %); the load transfer and lower densities 22 % (ii 26 %), with the
sideslip error 0.27 -> 0.17 mrad; the friction scale 23 % (ii 26 %). One-step residual of the model against the logged truth,
in e_ddot: 0.090 m/s^2 RMS (linear tyres, latest samples), 0.010 (Magic Formula, means),
0.006 with the load transfer at the true acceleration, the rest mostly above 20 Hz (the
wheel angle's curve within a step).

Measurements: yaw rate ``r``, lateral error ``e`` and, when given, the heading error ``psi_e``
through the small-angle kinematics ``e_dot = Vx (psi_e + beta)``, i.e. the row
``psi_e = e_dot/Vx - beta``. Without the heading error ``beta`` is observable through the
tyre model only; with it, ``beta`` is also tied to ``e_dot`` by kinematics (on paper_circuit
the e_dot error with the former filter was 63 % without the heading error, 38 % with it).

Discretisation: exact zero-order hold at the step's speed. The dynamics of ``(beta, r)`` are
the 2x2 matrix ``M``; ``e_dot`` and ``e`` are its first and second integrals, so the transition
and input matrices need only ``phi_k(M dt)``, k = 0..3 (``phi_0 = exp``,
``phi_k(Z) = sum_j Z^j/(j+k)!``). ``phi_3`` is summed by Horner's rule to double precision and
the others follow from ``phi_k = Z phi_(k+1) + I/k!`` (``scipy.linalg.expm`` alone takes 17 us
on the 8x8 augmented matrix). The filter's step is a numba-compiled law over float vectors
(:func:`kalman_step`), called by :class:`SideslipKalmanFilter` and by the compiled inner loop
alike: about 0.64 us per step there with two delay steps (at ``63964ba``, a compiled loop of
its calls alone, load 1.7), against 0.58 us for the former 6-state filter with linear tyres
(side by side in one process at load 2.6, with the friction scale's filter at 0.66 us; 1.0 us
with the dense ``F P F^T`` and a scratch array per call instead of the block update and one
scratch, with seven states).
Below ``min_speed`` the model is evaluated at ``min_speed`` (it is singular at ``Vx = 0``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from evaluator.analysis.transfer import BETA, E, E_DOT, R
from evaluator.errors import ConfigError
from evaluator.validation import require_friction, require_positive
from evaluator.vehicle.params import VehicleParams
from evaluator.vehicle.plants import load_transfer, static_axle_loads
from evaluator.vehicle.tyres import magic_formula_factor, magic_formula_force, magic_formula_slope

_ROUNDING = 2.0**-56
"""Truncation target of the phi_3 Taylor series, relative to its leading term 1/6."""


@dataclass(frozen=True)
class KalmanParams:
    """Noise model of :class:`SideslipKalmanFilter`.

    Attributes
    ----------
    yaw_rate_std : yaw-rate measurement noise [rad/s] (a MEMS gyro, about 0.3 deg/s).
    lateral_error_std : lateral-error measurement noise [m] (lane camera or RTK GNSS and map).
    heading_error_std : heading-error measurement noise [rad] (about 0.3 deg).
    speed_std : speed measurement noise [m/s].
    jerk_density : density of the white jerk of the speed tracker [m s^-3 Hz^-1/2], whose
        acceleration gives the load transfer.
    lateral_accel_density : density of the white lateral acceleration ``w_a``
        [m s^-2 Hz^-1/2] (0.005 m/s^2 per sample at 100 Hz with the default 0.0005).
    yaw_accel_density : density of the white yaw acceleration ``w_r`` [rad s^-2 Hz^-1/2].
    stiffness_scale_density : density of the random walk of each relative axle-stiffness error
        ``c_f``, ``c_r`` [s^-1/2] (0.003 % per sample at 100 Hz with the default 0.0003).
    yaw_gain_scale_density : density of the random walk of the relative error ``c_z`` of the
        yaw-acceleration gain ``1/Iz`` [s^-1/2].
    friction_scale_density : density of the random walk of the relative friction error
        ``c_mu`` [s^-1/2] (Magic Formula tyres only).
    initial_beta_std, initial_yaw_rate_std, initial_lateral_error_rate_std,
    initial_lateral_error_std, initial_stiffness_scale_std, initial_yaw_gain_scale_std,
    initial_friction_scale_std : standard deviations of the prior [rad, rad/s, m/s, m, -, -, -].
    min_speed : speed at which the model is evaluated below it [m/s].

    Notes
    -----
    The densities were chosen on paper_circuit in closed loop (smc and ii, seeds 0-2, the
    nonlinear plant, the sensors' default noise and 20 ms delay, the Magic Formula filter with
    the load transfer; range of the RMS e_dot error as a share of e_dot's RMS, nominal / Cf
    -40 % / Cf +40 % / m -40 % / m +40 % in the controller's and filter's model / road 0.6 and
    model 1.0 / road 1.0 and model 0.6): 23-29 / 22-27 / 17-20 / 13-19 / 22-27 / 10-16 / 18-33
    % with the defaults (sideslip error 0.13-0.15 / 0.11-0.16 / 0.13-0.17 / 0.24-0.37 /
    0.13-0.16 / 0.20-0.24 / 0.16-0.21 mrad); with ``initial_friction_scale_std`` 0.2: 23-31 /
    22-27 / 18-22 / 13-19 / 22-28 / 9-14 / 15-28 %; without ``c_mu`` 22-28 / 21-26 / 17-20 /
    13-18 / 21-26 % and 22-38 / 41-71 % with the friction unknown. Without ``c_mu``, with ``w_r`` 0.0007: 22-28 / 21-28 / 17-20 / 13-19
    / 21-27 %; with 0.0005 for the scales 23-29 / 22-27 / 18-20 / 13-19 / 22-26 %; with the
    jerk density 3 (less noise in the load transfer, more lag) 23-28 / 21-28 / 17-20 / 13-19 /
    22-27 % and sideslip 0.11-0.15 mrad nominally, 10: 23-28 % and 0.18-0.22 mrad, 30: 0.33-0.36
    mrad; with 0.001 / 0.002 / 0.001 / 0.001 (the defaults before the load transfer) 26-32 %.
    Before the load transfer, with 0.001 / 0.002 / 0.001 / 0.001: 27-31 / 26-33 / 20-22 /
    14-21 / 27-34 %; 31-38 % nominally with 0.003 for every density. The yaw-gain state takes
    up a wrong mass: without it (and with the Magic Formula scaling the force instead of the
    slip) m +40 % gave 38-57 %. The former linear-tyre filter (densities 0.003, 0.003, 0.01, no
    ``c_z``) gave 35-42 / 33-38 / 28-32 / 36-42 / 57-68 % (sideslip 0.26-0.33 / 0.24-0.78 /
    0.21-0.38 / 1.1-1.6 / 1.2-3.7 mrad).
    """

    yaw_rate_std: float = 0.005
    lateral_error_std: float = 0.02
    heading_error_std: float = 0.005
    speed_std: float = 0.05
    jerk_density: float = 5.0
    lateral_accel_density: float = 0.0005
    yaw_accel_density: float = 0.001
    stiffness_scale_density: float = 0.0003
    yaw_gain_scale_density: float = 0.0003
    initial_beta_std: float = 0.02
    initial_yaw_rate_std: float = 0.05
    initial_lateral_error_rate_std: float = 0.5
    initial_lateral_error_std: float = 0.5
    initial_stiffness_scale_std: float = 0.3
    initial_yaw_gain_scale_std: float = 0.3
    friction_scale_density: float = 0.0003
    initial_friction_scale_std: float = 0.1
    min_speed: float = 1.0

    def __post_init__(self) -> None:
        require_positive("Kalman filter", **{field.name: getattr(self, field.name) for field in fields(self)})


@dataclass(frozen=True)
class StateEstimate:
    """Design-model state: beta [rad] and lateral_error_rate [m/s] predicted to now (over the
    sensing delay; filtered when there is none), the filtered yaw_rate [rad/s] and
    lateral_error [m] at the measurements' instant, and the standard deviations of the filtered
    beta [rad] and e_dot [m/s]."""

    beta: float
    yaw_rate: float
    lateral_error_rate: float
    lateral_error: float
    beta_std: float
    lateral_error_rate_std: float


@njit(cache=True)
def phi_functions(z00: float, z01: float, z10: float, z11: float) -> tuple[tuple[float, ...], ...]:
    """``(phi_0(Z), phi_1(Z), phi_2(Z), phi_3(Z))`` of the 2x2 matrix ``Z``, row-major.

    ``phi_3(Z) = sum_j Z^j/(j+3)!`` by Horner's rule with the fewest terms whose remainder
    is below double precision (from the 1-norm of ``Z``); then ``phi_k = Z phi_(k+1) + I/k!``.
    A non-finite ``Z`` (a diverged state) gives NaN blocks, which the run's checks then report,
    instead of a series that never reaches its remainder bound.
    """
    norm = max(abs(z00) + abs(z10), abs(z01) + abs(z11))
    if not math.isfinite(norm):
        undefined = (math.nan, math.nan, math.nan, math.nan)
        return undefined, undefined, undefined, undefined
    terms = 0
    remainder = norm / 4.0  # bound of the first omitted term, times 3!
    while remainder > _ROUNDING:
        terms += 1
        remainder *= norm / (terms + 4)
    t00 = t11 = 1.0
    t01 = t10 = 0.0
    for j in range(terms + 3, 3, -1):
        t00, t01, t10, t11 = (1.0 + (z00 * t00 + z01 * t10) / j, (z00 * t01 + z01 * t11) / j,
                              (z10 * t00 + z11 * t10) / j, 1.0 + (z10 * t01 + z11 * t11) / j)
    phi3 = (t00 / 6.0, t01 / 6.0, t10 / 6.0, t11 / 6.0)
    phi2 = _phi_down(z00, z01, z10, z11, phi3, 0.5)
    phi1 = _phi_down(z00, z01, z10, z11, phi2, 1.0)
    phi0 = _phi_down(z00, z01, z10, z11, phi1, 1.0)
    return phi0, phi1, phi2, phi3


@njit(cache=True)
def _phi_down(z00: float, z01: float, z10: float, z11: float, phi: tuple[float, float, float, float],
              inverse_factorial: float) -> tuple[float, float, float, float]:
    """``phi_k = Z phi_(k+1) + I/k!`` for 2x2 row-major ``phi``."""
    s00, s01, s10, s11 = phi
    return (z00 * s00 + z01 * s10 + inverse_factorial, z00 * s01 + z01 * s11,
            z10 * s00 + z11 * s10, z10 * s01 + z11 * s11 + inverse_factorial)


# Indices of the filter's constant vector (:meth:`SideslipKalmanFilter.constants`).
(K_CF_M, K_CR_M, K_CF_IZ, K_CR_IZ, K_LF, K_LR, K_ACCEL_VAR, K_YAW_ACCEL_VAR, K_DT, K_MIN_SPEED, K_YAW_RATE_VAR,
 K_LATERAL_ERROR_VAR, K_HEADING_ERROR_VAR, K_SCALE_VAR, K_YAW_GAIN_VAR, K_M_IZ, K_MAGIC, K_PEAK_F, K_B_F, K_C_F,
 K_E_F, K_PEAK_R, K_B_R, K_C_R, K_E_R, K_TRANSFER_F, K_TRANSFER_R, K_SPEED_VAR, K_JERK_VAR, K_FRICTION_VAR) = range(30)
CONSTANTS_SIZE = 30
FRONT_SCALE, REAR_SCALE, YAW_GAIN_SCALE, FRICTION_SCALE = 4, 5, 6, 7
"""Indices of the relative errors ``c_f``, ``c_r`` of the axle stiffnesses, ``c_z`` of the
yaw-acceleration gain ``1/Iz`` and ``c_mu`` of the friction in the filter state."""
STATE_SIZE = 8
"""Filter states: the design model's BETA, R, E_DOT, E, then the scales FRONT_SCALE,
REAR_SCALE, YAW_GAIN_SCALE, FRICTION_SCALE."""
SCALES = STATE_SIZE - FRONT_SCALE
"""Number of scale states."""
HELD_SPEED, HELD_STEER, HELD_HEADING_RATE = 8, 9, 10
"""Indices of the inputs of the previous call in the state vector (not filter states)."""
(SPEED, ACCELERATION, SPEED_VAR, SPEED_ACCELERATION_COV, ACCELERATION_VAR) = range(11, 16)
"""Indices of the speed tracker (:func:`track_speed`) in the state vector: its speed [m/s] and
acceleration [m/s^2] and their covariance."""
X_SIZE = 16
"""Length of the state vector: the STATE_SIZE filter states, the previous call's inputs, the
speed tracker."""
COVARIANCE_SIZE = STATE_SIZE * STATE_SIZE
"""The covariance is a flat row-major STATE_SIZE x STATE_SIZE vector."""
WORK_SIZE = 48
"""Scratch of one :func:`kalman_step` (:func:`predict`'s blocks, :func:`correct`'s ``P h``)."""
TYRE_MODELS = ("linear", "magic_formula")
"""The filter's axle force laws: the design model's, Tagne (1), or the Magic Formula."""


@njit(cache=True)
def transition(k: np.ndarray, vx: float, front_scale: float = 0.0, rear_scale: float = 0.0,
               yaw_gain_scale: float = 0.0):
    """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s] for the
    constants ``k``, with the axle stiffnesses ``(1 + front_scale) mu Cf`` and ``(1 +
    rear_scale) mu Cr`` and the yaw-acceleration gain ``(1 + yaw_gain_scale)/Iz``. ``Phi`` is
    4x4; ``Gamma`` is 4x4 with the columns ``delta`` [rad], ``rho`` [1/m], ``w_a`` [m/s^2] and
    ``w_r`` [rad/s^2], each held over the step (row-major tuples)."""
    dt = k[K_DT]
    inv_vx = 1.0 / vx
    lf, lr = k[K_LF], k[K_LR]
    cf_m, cr_m = (1.0 + front_scale) * k[K_CF_M], (1.0 + rear_scale) * k[K_CR_M]
    cf_iz = (1.0 + front_scale) * (1.0 + yaw_gain_scale) * k[K_CF_IZ]
    cr_iz = (1.0 + rear_scale) * (1.0 + yaw_gain_scale) * k[K_CR_IZ]
    a11 = -(cf_m + cr_m) * inv_vx  # Tagne (1)
    a12 = -1.0 - (lf * cf_m - lr * cr_m) * inv_vx**2
    a21 = -(lf * cf_iz - lr * cr_iz)
    a22 = -(lf * lf * cf_iz + lr * lr * cr_iz) * inv_vx
    c0, c1 = vx * a11, vx * (a12 + 1.0)  # e_ddot = c0 beta + c1 r + ..., Tagne (3)
    f0, f1, f2, f3 = phi_functions(a11 * dt, a12 * dt, a21 * dt, a22 * dt)
    # Psi_k = dt^k phi_k(M dt), the k-fold integrals of exp(M t) over the step; e_dot and
    # e integrate c^T (beta, r) once and twice.
    p1 = (dt * f1[0], dt * f1[1], dt * f1[2], dt * f1[3])
    cp1 = (c0 * p1[0] + c1 * p1[2], c0 * p1[1] + c1 * p1[3])
    cp2 = (dt * dt * (c0 * f2[0] + c1 * f2[2]), dt * dt * (c0 * f2[1] + c1 * f2[3]))
    cp3 = (dt**3 * (c0 * f3[0] + c1 * f3[2]), dt**3 * (c0 * f3[1] + c1 * f3[3]))
    phi = ((f0[0], f0[1], 0.0, 0.0),
           (f0[2], f0[3], 0.0, 0.0),
           (cp1[0], cp1[1], 1.0, 0.0),
           (cp2[0], cp2[1], dt, 1.0))
    # Disturbance columns: w_a enters (1/vx, 0, 1, 0), w_r enters (0, 1, 0, 0); the steer
    # acts as both, with mu Cf/m and mu Lf Cf/Iz per rad.
    accel = (p1[0] * inv_vx, p1[2] * inv_vx, cp2[0] * inv_vx + dt, cp3[0] * inv_vx + 0.5 * dt * dt)
    yaw = (p1[1], p1[3], cp2[1], cp3[1])
    ka, kr = cf_m, lf * cf_iz
    steer = (ka * accel[0] + kr * yaw[0], ka * accel[1] + kr * yaw[1],
             ka * accel[2] + kr * yaw[2], ka * accel[3] + kr * yaw[3])
    curvature = (0.0, 0.0, -vx * vx * dt, -0.5 * vx * vx * dt * dt)
    gamma = ((steer[0], curvature[0], accel[0], yaw[0]), (steer[1], curvature[1], accel[1], yaw[1]),
             (steer[2], curvature[2], accel[2], yaw[2]), (steer[3], curvature[3], accel[3], yaw[3]))
    return phi, gamma


@njit(cache=True)
def axle_acceleration(k: np.ndarray, alpha: float, rear: bool) -> tuple[float, float]:
    """The filter's axle lateral force per unit of its mass [m/s^2] at the slip ``alpha``
    [rad] and its slope [m/s^2 per rad]: ``mu C alpha / m`` (Tagne (1)) or the Magic Formula
    with the same slope at zero slip and the peak ``mu Fz0 / m``."""
    if k[K_MAGIC] == 0.0:
        slope = k[K_CR_M] if rear else k[K_CF_M]
        return slope * alpha, slope
    if rear:
        peak, B, C, E = k[K_PEAK_R], k[K_B_R], k[K_C_R], k[K_E_R]
    else:
        peak, B, C, E = k[K_PEAK_F], k[K_B_F], k[K_C_F], k[K_E_F]
    return magic_formula_force(alpha, 1.0, peak, B, C, E), magic_formula_slope(alpha, peak, B, C, E)


@njit(cache=True)
def track_speed(k: np.ndarray, x: np.ndarray, speed: float, started: bool) -> None:
    """Kalman filter of the speed and longitudinal acceleration from the measured ``speed``
    [m/s] (a constant acceleration over a step driven by white jerk of density
    ``sqrt(K_JERK_VAR)``), in place in ``x``; the first call sets the speed and a zero
    acceleration with the prior spread of the measurement and 2 m/s^2."""
    if not started:
        x[SPEED], x[ACCELERATION] = speed, 0.0
        x[SPEED_VAR], x[SPEED_ACCELERATION_COV], x[ACCELERATION_VAR] = k[K_SPEED_VAR], 0.0, 4.0
        return
    dt, q = k[K_DT], k[K_JERK_VAR]
    p00 = x[SPEED_VAR] + 2.0 * dt * x[SPEED_ACCELERATION_COV] + dt * dt * x[ACCELERATION_VAR] + q * dt**3 / 3.0
    p01 = x[SPEED_ACCELERATION_COV] + dt * x[ACCELERATION_VAR] + q * dt * dt / 2.0
    p11 = x[ACCELERATION_VAR] + q * dt
    v = x[SPEED] + dt * x[ACCELERATION]
    s = p00 + k[K_SPEED_VAR]
    innovation = speed - v
    x[SPEED], x[ACCELERATION] = v + p00 / s * innovation, x[ACCELERATION] + p01 / s * innovation
    x[SPEED_VAR], x[SPEED_ACCELERATION_COV], x[ACCELERATION_VAR] = p00 - p00 * p00 / s, p01 - p00 * p01 / s, p11 - p01 * p01 / s


@njit(cache=True)
def linearised(k: np.ndarray, x: np.ndarray, vx: float, delta: float):
    """The model over one step at the estimate ``x``, speed ``vx`` [m/s] and wheel angle
    ``delta`` [rad], linearised in the slips (an extended Kalman filter): ``(Phi, Gamma)`` of
    :func:`transition` at the tangent stiffnesses, the held lateral and yaw accelerations
    ``(u_a, u_r)`` [m/s^2, rad/s^2] by which the axle forces differ from their tangents through
    the origin, and the tangents ``(front, front slope, rear, rear slope)``: each axle's force
    per unit mass [m/s^2] and its slope per unit of its slip [m/s^2/rad] (:func:`scale_columns`).

    The axle force at the slip ``alpha`` is the tyre law's at ``(1 + c) alpha``: a wrong
    cornering stiffness, whose peak force is unchanged, is ``c``."""
    lf, lr = k[K_LF], k[K_LR]
    front_slip = delta - x[BETA] - lf * x[R] / vx  # Tagne (1): alpha_f, alpha_r
    rear_slip = -x[BETA] + lr * x[R] / vx
    gf, gr, gz, gm = 1.0 + x[FRONT_SCALE], 1.0 + x[REAR_SCALE], 1.0 + x[YAW_GAIN_SCALE], 1.0 + x[FRICTION_SCALE]
    # The law's force at the slip (1 + c) alpha / (1 + c_mu), times 1 + c_mu: the stiffness
    # is (1 + c) times the law's whatever c_mu, the peak 1 + c_mu times.
    front, front_slope = axle_acceleration(k, gf * front_slip / gm, False)
    rear, rear_slope = axle_acceleration(k, gr * rear_slip / gm, True)
    front, rear = gm * front, gm * rear
    if k[K_MAGIC] != 0.0:
        # The load transfer m ax h / L at the tracked acceleration scales the peak and the
        # slope of each axle's law (the stiffness is proportional to the load); the front
        # force acts along the wheel.
        front_share = (1.0 - k[K_TRANSFER_F] * x[ACCELERATION]) * math.cos(delta)
        rear_share = 1.0 + k[K_TRANSFER_R] * x[ACCELERATION]
        front, front_slope = front * front_share, front_slope * front_share
        rear, rear_slope = rear * rear_share, rear_slope * rear_share
    phi, gamma = transition(k, vx, gf * front_slope / k[K_CF_M] - 1.0, gr * rear_slope / k[K_CR_M] - 1.0,
                            x[YAW_GAIN_SCALE])
    front_offset = front - gf * front_slope * front_slip
    rear_offset = rear - gr * rear_slope * rear_slip
    m_iz = k[K_M_IZ]
    held = (front_offset + rear_offset, gz * m_iz * (lf * front_offset - lr * rear_offset))
    return phi, gamma, held, (front, gf * front_slope, rear, gr * rear_slope)


@njit(cache=True)
def scale_columns(k: np.ndarray, x: np.ndarray, beta: float, yaw_rate: float, vx: float, delta: float,
                  tangents: tuple[float, float, float, float]):
    """The columns of ``c_f``, ``c_r``, ``c_z`` in the Jacobian of a step from the sideslip
    ``beta`` [rad] and yaw rate ``yaw_rate`` [rad/s] to the state ``x`` (its scales still
    those of the step), as ``(lateral, yaw)`` accelerations per unit (mapped through the
    ``w_a``, ``w_r`` columns of ``Gamma``): the tangent forces' derivatives at the step's
    midpoint (second order; at the start of the step the columns were 2-11 % off a finite
    difference of the step)."""
    lf, lr = k[K_LF], k[K_LR]
    mid_beta, mid_r = 0.5 * (beta + x[BETA]), 0.5 * (yaw_rate + x[R])
    front_slip = delta - mid_beta - lf * mid_r / vx
    rear_slip = -mid_beta + lr * mid_r / vx
    front, front_slope, rear, rear_slope = tangents
    front_mid = front + front_slope * (front_slip - (delta - beta - lf * yaw_rate / vx))
    rear_mid = rear + rear_slope * (rear_slip - (-beta + lr * yaw_rate / vx))
    gf, gr, gz = 1.0 + x[FRONT_SCALE], 1.0 + x[REAR_SCALE], 1.0 + x[YAW_GAIN_SCALE]
    front_column, rear_column = front_slope / gf * front_slip, rear_slope / gr * rear_slip  # d/dc of a((1 + c) alpha)
    m_iz = k[K_M_IZ]
    # d/dc_mu of (1 + c_mu) a((1 + c) alpha / (1 + c_mu)): the force less its tangent through
    # the origin, over 1 + c_mu (the same at the midpoint, the tangent being linear).
    gm = 1.0 + x[FRICTION_SCALE]
    front_curve = (front - front_slope * (delta - beta - lf * yaw_rate / vx)) / gm
    rear_curve = (rear - rear_slope * (-beta + lr * yaw_rate / vx)) / gm
    return ((front_column, gz * m_iz * lf * front_column), (rear_column, -gz * m_iz * lr * rear_column),
            (0.0, m_iz * (lf * front_mid - lr * rear_mid)),
            (front_curve + rear_curve, gz * m_iz * (lf * front_curve - lr * rear_curve)))


@njit(cache=True)
def propagate(x: np.ndarray, phi, gamma, held: tuple[float, float], delta: float, rho: float) -> None:
    """``x[:4] = Phi x[:4] + Gamma (delta, rho, u_a, u_r)`` in place (:func:`linearised`)."""
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    for i in range(4):
        x[i] = (gamma[i][0] * delta + gamma[i][1] * rho + gamma[i][2] * held[0] + gamma[i][3] * held[1]
                + phi[i][0] * x0 + phi[i][1] * x1 + phi[i][2] * x2 + phi[i][3] * x3)


@njit(cache=True)
def predict(k: np.ndarray, x: np.ndarray, P: np.ndarray, vx: float, delta: float, rho: float, work: np.ndarray):
    """Time update in place over one step with the held speed ``vx`` [m/s], wheel angle
    ``delta`` [rad] and heading rate ``rho`` [1/m]: ``x`` through :func:`linearised` at the
    prior estimate, the scales held; ``P = F P F^T + Gamma_w Q Gamma_w^T`` plus the random-walk
    steps of ``c_f``, ``c_r`` (``K_SCALE_VAR``) and ``c_z`` (``K_YAW_GAIN_VAR``). ``F`` is
    ``[[Phi, C], [0, I]]`` with ``C`` the columns of the scales, so with ``P = [[A, B], [B^T,
    D]]`` the update is ``A = (Phi A + C B^T) Phi^T + G C^T``, ``B = G = Phi B + C D``, ``D``
    unchanged (``work``: scratch of WORK_SIZE). Returns the linearisation ``(Phi, Gamma, held)``."""
    phi, gamma, held, tangents = linearised(k, x, vx, delta)
    beta, yaw_rate = x[BETA], x[R]
    propagate(x, phi, gamma, held, delta, rho)
    columns = scale_columns(k, x, beta, yaw_rate, vx, delta, tangents)
    n, d, ns = STATE_SIZE, FRONT_SCALE, SCALES  # d design-model states, then the ns scales
    g, a = 4 * ns, 8 * ns  # work: C (4 x ns), G (4 x ns), Phi A + C B^T (4x4), row-major
    for i in range(4):
        for c in range(ns):
            work[ns * i + c] = gamma[i][2] * columns[c][0] + gamma[i][3] * columns[c][1]
    for i in range(4):
        for c in range(ns):
            value = 0.0
            for m in range(4):
                value += phi[i][m] * P[m * n + d + c]
            for m in range(ns):
                value += work[ns * i + m] * P[(d + m) * n + d + c]
            work[g + ns * i + c] = value
        for j in range(4):
            value = 0.0
            for m in range(4):
                value += phi[i][m] * P[m * n + j]
            for m in range(ns):
                value += work[ns * i + m] * P[(d + m) * n + j]
            work[a + 4 * i + j] = value
    qa, qr = k[K_ACCEL_VAR], k[K_YAW_ACCEL_VAR]
    for i in range(4):
        for j in range(i, 4):
            value = qa * gamma[i][2] * gamma[j][2] + qr * gamma[i][3] * gamma[j][3]
            for m in range(4):
                value += work[a + 4 * i + m] * phi[j][m]
            for m in range(ns):
                value += work[g + ns * i + m] * work[ns * j + m]
            P[i * n + j] = value
            P[j * n + i] = value
        for c in range(ns):
            P[i * n + d + c] = work[g + ns * i + c]
            P[(d + c) * n + i] = work[g + ns * i + c]
    P[FRONT_SCALE * n + FRONT_SCALE] += k[K_SCALE_VAR]
    P[REAR_SCALE * n + REAR_SCALE] += k[K_SCALE_VAR]
    P[YAW_GAIN_SCALE * n + YAW_GAIN_SCALE] += k[K_YAW_GAIN_VAR]
    P[FRICTION_SCALE * n + FRICTION_SCALE] += k[K_FRICTION_VAR]
    return phi, gamma, held


@njit(cache=True)
def correct(x: np.ndarray, P: np.ndarray, h: tuple[float, float, float, float, float, float, float, float],
            measured: float, variance: float, ph: np.ndarray) -> None:
    """Scalar measurement update in place with the row ``h`` [STATE_SIZE] (``ph``: scratch of
    STATE_SIZE)."""
    n = STATE_SIZE
    for i in range(n):
        value = 0.0
        for j in range(n):
            value += P[i * n + j] * h[j]
        ph[i] = value
    s = variance
    predicted = 0.0
    for i in range(n):
        s += h[i] * ph[i]
        predicted += h[i] * x[i]
    innovation = measured - predicted
    for i in range(n):
        x[i] += ph[i] / s * innovation
    for i in range(n):
        for j in range(i, n):
            value = P[i * n + j] - ph[i] * ph[j] / s
            P[i * n + j] = value
            P[j * n + i] = value


@njit(cache=True)
def kalman_step(k: np.ndarray, x: np.ndarray, P: np.ndarray, started: bool, vx: float, delta: float, rho: float,
                yaw_rate_meas: float, lateral_error_meas: float, heading_error_meas: float,
                use_heading: bool, steer_since: np.ndarray) -> tuple[float, float]:
    """One step in place (see :meth:`SideslipKalmanFilter.step`): predict over the last
    interval when ``started`` with the means of the previous call's inputs and these, then
    correct with the yaw rate, the lateral error and, with ``use_heading``, the heading error;
    remember the inputs. Returns ``(beta, e_dot)`` predicted from the filtered state over the
    samples ``steer_since`` [rad] of the wheel angle taken after the measurements' instant
    (the sensing delay), the speed and heading rate held; the filtered ones when there are none."""
    track_speed(k, x, vx, started)
    work = np.empty(WORK_SIZE)
    if started:
        phi, gamma, held = predict(k, x, P, max(0.5 * (x[HELD_SPEED] + vx), k[K_MIN_SPEED]),
                                   0.5 * (x[HELD_STEER] + delta), 0.5 * (x[HELD_HEADING_RATE] + rho), work)
    x[HELD_SPEED], x[HELD_STEER], x[HELD_HEADING_RATE] = vx, delta, rho
    vx = max(vx, k[K_MIN_SPEED])
    correct(x, P, (0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), yaw_rate_meas, k[K_YAW_RATE_VAR], work)
    correct(x, P, (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0), lateral_error_meas, k[K_LATERAL_ERROR_VAR], work)
    if use_heading:
        # psi_e = e_dot/vx - beta (small angles).
        correct(x, P, (-1.0, 0.0, 1.0 / vx, 0.0, 0.0, 0.0, 0.0, 0.0), heading_error_meas, k[K_HEADING_ERROR_VAR], work)
    if not started or len(steer_since) == 0:
        return x[BETA], x[E_DOT]
    # The linearisation of the step just predicted, reused over the delay (a few steps).
    ahead = work  # its first four entries
    ahead[:4] = x[:4]
    previous = delta
    for sample in steer_since:
        propagate(ahead, phi, gamma, held, 0.5 * (previous + sample), rho)
        previous = sample
    return ahead[BETA], ahead[E_DOT]


class SideslipKalmanFilter:
    """Kalman filter of ``(beta, r, e_dot, e)`` on the design model, Tagne (1)-(4), with the
    axle forces of ``tyres`` (one of TYRE_MODELS).

    Parameters
    ----------
    vehicle, mu : the filter's model of the car and the friction it assumes.
    params : noise model.
    dt : time between calls [s].
    tyres : ``magic_formula`` (the vehicle's tyre shapes; the default) or ``linear``.

    Each :meth:`step` first predicts over the interval since the previous call with the means
    of the speed, wheel angle and heading rate given at the previous call and at this one (the
    samples at the interval's ends), then corrects with the measurements taken at its end. The
    first call after :meth:`reset` only corrects: the prior is the estimate at that first
    sample. The state vector ``x`` [X_SIZE], the covariance ``P`` [COVARIANCE_SIZE, row-major]
    and ``started`` [1] are vectors that :func:`kalman_step` updates.
    """

    def __init__(self, vehicle: VehicleParams, mu: float, params: KalmanParams, dt: float,
                 tyres: str = "magic_formula") -> None:
        require_friction("Kalman filter", mu=mu)
        require_positive("Kalman filter", dt=dt)
        if tyres not in TYRE_MODELS:
            raise ConfigError(f"Kalman filter: tyres {tyres!r} is not allowed; allowed: {', '.join(TYRE_MODELS)}")
        self.vehicle, self.mu, self.params, self.dt, self.tyres = vehicle, mu, params, dt, tyres
        v = vehicle
        k = np.empty(CONSTANTS_SIZE)
        k[K_CF_M], k[K_CR_M] = mu * v.Cf / v.m, mu * v.Cr / v.m  # lateral acceleration per rad of slip
        k[K_CF_IZ], k[K_CR_IZ] = mu * v.Cf / v.Iz, mu * v.Cr / v.Iz  # per metre of lever arm: yaw acceleration
        k[K_LF], k[K_LR] = v.Lf, v.Lr
        k[K_ACCEL_VAR] = params.lateral_accel_density**2 / dt
        k[K_YAW_ACCEL_VAR] = params.yaw_accel_density**2 / dt
        k[K_DT], k[K_MIN_SPEED] = dt, params.min_speed
        k[K_YAW_RATE_VAR] = params.yaw_rate_std**2
        k[K_LATERAL_ERROR_VAR] = params.lateral_error_std**2
        k[K_HEADING_ERROR_VAR] = params.heading_error_std**2
        k[K_SCALE_VAR] = params.stiffness_scale_density**2 * dt
        k[K_YAW_GAIN_VAR] = params.yaw_gain_scale_density**2 * dt
        # With linear tyres a friction error is a stiffness error: no friction scale.
        k[K_FRICTION_VAR] = params.friction_scale_density**2 * dt if tyres == "magic_formula" else 0.0
        k[K_M_IZ] = v.m / v.Iz
        # The Magic Formula of evaluator.vehicle.tyres at the static loads of the filter's mass,
        # per unit of that mass: the peak mu Fz0 / m [m/s^2], the slope at zero slip mu C / m.
        k[K_MAGIC] = 1.0 if tyres == "magic_formula" else 0.0
        k[K_SPEED_VAR], k[K_JERK_VAR] = params.speed_std**2, params.jerk_density**2
        loads = static_axle_loads(v.m, v.Lf, v.Lr)
        # The plant's load transfer per m/s^2, relative to each axle's static load.
        transfer = load_transfer(v.m, 1.0, v.h_cg, v.Lf + v.Lr)
        k[K_TRANSFER_F], k[K_TRANSFER_R] = transfer / loads[0], transfer / loads[1]
        for (peak, b, c, e), load, stiffness, shape in ((K_PEAK_F, K_B_F, K_C_F, K_E_F), loads[0], v.Cf, v.tyre_front), (
                (K_PEAK_R, K_B_R, K_C_R, K_E_R), loads[1], v.Cr, v.tyre_rear):
            k[peak], k[b], k[c], k[e] = mu * load / v.m, magic_formula_factor(stiffness, load, shape.C), shape.C, shape.E
        self.constants = k
        self.x = np.zeros(X_SIZE)
        self.P = np.zeros(COVARIANCE_SIZE)
        self.started = np.zeros(1, dtype=np.bool_)
        self.reset()

    def reset(self, beta: float = 0.0, yaw_rate: float = 0.0, lateral_error_rate: float = 0.0,
              lateral_error: float = 0.0, front_scale: float = 0.0, rear_scale: float = 0.0,
              yaw_gain_scale: float = 0.0, friction_scale: float = 0.0) -> None:
        """Set the prior to the given state [rad, rad/s, m/s, m, -, -, -, -] with the params'
        spread (none for the friction scale with linear tyres)."""
        p = self.params
        self.x[:] = 0.0
        self.x[:STATE_SIZE] = (beta, yaw_rate, lateral_error_rate, lateral_error, front_scale, rear_scale,
                               yaw_gain_scale, friction_scale)
        spread = np.array([p.initial_beta_std, p.initial_yaw_rate_std, p.initial_lateral_error_rate_std,
                           p.initial_lateral_error_std, p.initial_stiffness_scale_std, p.initial_stiffness_scale_std,
                           p.initial_yaw_gain_scale_std,
                           p.initial_friction_scale_std if self.tyres == "magic_formula" else 0.0])
        self.P[:] = np.diag(spread**2).ravel()
        self.started[0] = False

    @property
    def state(self) -> tuple[float, float, float, float]:
        """Current filtered estimate ``(beta, r, e_dot, e)`` (at the measurements' instant)."""
        return tuple(self.x[:FRONT_SCALE].tolist())

    @property
    def scales(self) -> tuple[float, float, float, float]:
        """Current estimates of the relative errors ``(c_f, c_r, c_z, c_mu)`` [-]: the filter's
        axle forces at the slip ``alpha`` are ``1 + c_mu`` times its tyre law's at ``(1 + c_f)
        alpha`` and ``(1 + c_r) alpha``, its yaw-acceleration gain ``(1 + c_z)/Iz``."""
        return (float(self.x[FRONT_SCALE]), float(self.x[REAR_SCALE]), float(self.x[YAW_GAIN_SCALE]),
                float(self.x[FRICTION_SCALE]))

    @property
    def covariance(self) -> tuple[tuple[float, ...], ...]:
        """Current error covariance, STATE_SIZE x STATE_SIZE in the state order
        ``BETA, R, E_DOT, E, FRONT_SCALE, REAR_SCALE, YAW_GAIN_SCALE, FRICTION_SCALE``."""
        return tuple(tuple(row) for row in self.P.reshape(STATE_SIZE, STATE_SIZE).tolist())

    def step(self, vx: float, delta: float, rho: float, yaw_rate_meas: float,
             lateral_error_meas: float, heading_error_meas: float | None = None,
             steer_since: Sequence[float] = ()) -> StateEstimate:
        """Predict over the last interval and correct with this sample's measurements.

        Parameters
        ----------
        vx : longitudinal speed [m/s] at the measurements' instant.
        delta : road-wheel angle [rad] at that instant.
        rho : the path's heading rate d(heading)/ds [1/m] there (its curvature on an exact path).
        yaw_rate_meas : measured yaw rate [rad/s].
        lateral_error_meas : measured lateral error at the centre of gravity [m].
        heading_error_meas : measured heading error [rad], or None when not measured.
        steer_since : the road-wheel angles [rad] at the samples after that instant, up to now
            (one per step of the sensing delay): ``beta`` and ``lateral_error_rate`` of the
            result are then predicted to now.
        """
        use_heading = heading_error_meas is not None
        beta, lateral_error_rate = kalman_step(
            self.constants, self.x, self.P, bool(self.started[0]), float(vx), float(delta), float(rho),
            float(yaw_rate_meas), float(lateral_error_meas), float(heading_error_meas) if use_heading else 0.0,
            use_heading, np.asarray(steer_since, dtype=np.float64))
        self.started[0] = True
        x, P = self.x, self.P
        n = STATE_SIZE
        return StateEstimate(float(beta), float(x[R]), float(lateral_error_rate), float(x[E]),
                             math.sqrt(P[BETA * n + BETA]), math.sqrt(P[E_DOT * n + E_DOT]))

    def transition(self, vx: float, front_scale: float = 0.0, rear_scale: float = 0.0,
                   yaw_gain_scale: float = 0.0) -> tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]]:
        """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s] of the
        design model with the relative stiffness errors ``front_scale``, ``rear_scale`` and
        yaw-gain error ``yaw_gain_scale`` (:func:`transition`)."""
        return transition(self.constants, float(vx), float(front_scale), float(rear_scale), float(yaw_gain_scale))
