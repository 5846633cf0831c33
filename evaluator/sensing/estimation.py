"""Sideslip and lateral-error-rate estimation: a discrete Kalman filter on the design model.

The paper's set-up (Tagne Section VI): yaw rate and lateral error are measured, the sideslip
``beta`` and the lateral-error rate ``e_dot`` are estimated on the bicycle model. The filter's
state is the design model's ``x = (beta, r, e_dot, e)`` of Tagne (4), its known inputs the
road-wheel angle ``delta`` and the path's heading rate per metre ``rho`` (its curvature on an
exact path):

    beta_dot = a11 beta + a12 r + mu Cf/(m Vx) delta + w_a/Vx                          # Tagne (1)
    r_dot    = a21 beta + a22 r + mu Lf Cf/Iz delta + w_r                              # Tagne (1)
    e_ddot   = Vx (beta_dot + r) - Vx^2 rho                                            # Tagne (3)

Process noise: an unmodelled lateral acceleration ``w_a`` [m/s^2] (it enters ``beta_dot`` as
``w_a/Vx`` and ``e_ddot`` as ``w_a``) and an unmodelled yaw acceleration ``w_r`` [rad/s^2];
this is where a wrong cornering stiffness or mass shows up. Each is white noise of the given
density, held over a step, so the per-step variance is ``density^2 / dt``.

Axle stiffnesses that the design model gets wrong: two more states, the relative errors
``c_f``, ``c_r`` of the front and rear axle stiffnesses (the filter's are ``(1 + c_f) mu Cf``
and ``(1 + c_r) mu Cr``), each a random walk, so the filter is an extended Kalman filter (the
forces are products of a stiffness and a slip). On the nonlinear plant the design model's
linear tyres over-estimate the axle forces in a turn (Magic Formula: by 0.13 m/s^2 at 3.6
m/s^2 in paper_circuit's long turn, 2-4 %, and the residual is 0.091 m/s^2 RMS of the 0.094
m/s^2 the design model misses there); a model error of the controller (Cf wrong by 40 %)
looks the same. A residual proportional to the force follows every change of the lateral
force at once, which an additive bias (the former fifth state ``a_b``, a random walk) can
only follow at its random walk's pace: with ``a_b`` the filter needed white densities 10 times
higher, and its e_dot error was 48 % of e_dot's RMS nominally and 71-92 % with Cf wrong by
40 % (36-37 % with ``c_f``, ``c_r``; see :class:`KalmanParams`). Two scales, not one: with a
common scale a wrong front stiffness alone drives it off (e_dot error 4.3 times e_dot's RMS
at Cf -40 %). The path's heading rate is ``Vx rho``, so ``rho`` must be the derivative of the
path's heading along s: the reference path's curvature is not (the Savitzky-Golay derivative
against its value, up to 4.7e-4 1/m apart where the curvature changes on paper_circuit, 0.2
m/s^2 of e_ddot at 20 m/s), so the loop feeds the filter the path's ``heading_rate``
(:class:`evaluator.road.reference_path.PolylinePath`). On paper_circuit (smc, estimated
sensing, seed 0) the heading rate took the RMS e_dot error from 62 % to 48 % of e_dot's RMS
and the stiffness states to 38 % (ii: 64 %, 50 %, 42 %); README, "Estimation".

Measurements: yaw rate ``r``, lateral error ``e`` and, when given, the heading error ``psi_e``
through the small-angle kinematics ``e_dot = Vx (psi_e + beta)``, i.e. the row
``psi_e = e_dot/Vx - beta``. Without the heading error ``beta`` is observable through the
tyre model only (``e_ddot`` depends on ``beta`` through ``a11``); with it, ``beta`` is also tied
to ``e_dot`` by kinematics. At the default noise levels that adds little, because ``e_dot``
itself comes mostly from the 2 cm lateral-error measurement: on the drive of
``tests/test_estimation.py`` the RMS sideslip error is 0.22 mrad with and 0.19 mrad without the
heading error (exact model, seed 1); with the heading error 0.23 mrad with Cf -40 % and 0.28
mrad with Cf +40 % (2.7 and 2.3 mrad with the former additive bias).

Discretisation: exact zero-order hold at the current speed, every step. The dynamics of
``(beta, r)`` are the 2x2 matrix ``M``; ``e_dot`` and ``e`` are its first and second integrals,
so the transition and input matrices need only ``phi_k(M dt)``, k = 0..3
(``phi_0 = exp``, ``phi_k(Z) = sum_j Z^j/(j+k)!``). ``phi_3`` is summed by Horner's rule to
double precision and the others follow from ``phi_k = Z phi_(k+1) + I/k!``. Plain-float code:
about 12 us per step, 15 us at 1 m/s (``scipy.linalg.expm`` alone takes 17 us on the 8x8 augmented matrix,
and numpy calls on 4x4 arrays cost about 1 us each). The filter's step is a numba-compiled
law over float vectors (:func:`kalman_step`), called by :class:`SideslipKalmanFilter` and by
the compiled inner loop alike: about 0.3 us per step there.
Below ``min_speed`` the model is evaluated at ``min_speed`` (it is singular at ``Vx = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from evaluator.analysis.transfer import BETA, E, E_DOT, R
from evaluator.validation import require_friction, require_positive
from evaluator.vehicle.params import VehicleParams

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
    lateral_accel_density : density of the white lateral acceleration ``w_a``
        [m s^-2 Hz^-1/2] (0.3 m/s^2 per sample at 100 Hz with the default 0.03).
    yaw_accel_density : density of the white yaw acceleration ``w_r`` [rad s^-2 Hz^-1/2].
    stiffness_scale_density : density of the random walk of each relative axle-stiffness error
        ``c_f``, ``c_r`` [s^-1/2] (0.1 % per sample at 100 Hz with the default 0.01).
    initial_beta_std, initial_yaw_rate_std, initial_lateral_error_rate_std,
    initial_lateral_error_std, initial_stiffness_scale_std : standard deviations of the prior
        [rad, rad/s, m/s, m, -].
    min_speed : speed at which the model is evaluated below it [m/s].

    Notes
    -----
    The densities were chosen on paper_circuit (smc, the nonlinear plant, the sensors' default
    noise and 20 ms delay, the filter replayed on the logged truth with the path's heading
    rate; RMS e_dot error as a share of e_dot's RMS, nominal / Cf -40 % / Cf +40 % / m +40 % in
    the filter's model): 0.36 / 0.36 / 0.37 / 0.66 with the defaults (sideslip error 0.28 /
    0.27 / 0.27 / 1.1 mrad), 0.41 / 0.42 / 0.42 / 0.57 with 0.01 for ``w_a`` and ``w_r``; the
    former filter with an additive lateral-acceleration bias (densities 0.03, 0.1, bias 0.1)
    gave 0.48 / 0.92 / 0.71 / 1.06 (0.45 / 0.84 / 0.94 / 0.89 mrad), and a single stiffness
    scale for both axles diverges when only Cf is wrong (4.3 at Cf -40 %).
    """

    yaw_rate_std: float = 0.005
    lateral_error_std: float = 0.02
    heading_error_std: float = 0.005
    lateral_accel_density: float = 0.003
    yaw_accel_density: float = 0.003
    stiffness_scale_density: float = 0.01
    initial_beta_std: float = 0.02
    initial_yaw_rate_std: float = 0.05
    initial_lateral_error_rate_std: float = 0.5
    initial_lateral_error_std: float = 0.5
    initial_stiffness_scale_std: float = 0.3
    min_speed: float = 1.0

    def __post_init__(self) -> None:
        require_positive("Kalman filter", **{field.name: getattr(self, field.name) for field in fields(self)})


@dataclass(frozen=True)
class StateEstimate:
    """Filtered design-model state: beta [rad], yaw_rate [rad/s], lateral_error_rate [m/s],
    lateral_error [m], and the standard deviations of beta [rad] and e_dot [m/s]."""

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
 K_LATERAL_ERROR_VAR, K_HEADING_ERROR_VAR, K_SCALE_VAR) = range(14)
CONSTANTS_SIZE = 14
FRONT_SCALE, REAR_SCALE = 4, 5
"""Indices of the relative errors ``c_f``, ``c_r`` of the axle stiffnesses in the filter state."""
STATE_SIZE = 6
"""Filter states: the design model's BETA, R, E_DOT, E, then FRONT_SCALE and REAR_SCALE."""
COVARIANCE_SIZE = STATE_SIZE * STATE_SIZE
"""The covariance is a flat row-major STATE_SIZE x STATE_SIZE vector."""


@njit(cache=True)
def transition(k: np.ndarray, vx: float, front_scale: float = 0.0, rear_scale: float = 0.0):
    """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s] for the
    constants ``k``, with the axle stiffnesses ``(1 + front_scale) mu Cf`` and ``(1 +
    rear_scale) mu Cr``. ``Phi`` is 4x4; ``Gamma`` is 4x4 with the columns ``delta`` [rad],
    ``rho`` [1/m], ``w_a`` [m/s^2] and ``w_r`` [rad/s^2], each held over the step (row-major
    tuples)."""
    dt = k[K_DT]
    inv_vx = 1.0 / vx
    lf, lr = k[K_LF], k[K_LR]
    cf_m, cr_m = (1.0 + front_scale) * k[K_CF_M], (1.0 + rear_scale) * k[K_CR_M]
    cf_iz, cr_iz = (1.0 + front_scale) * k[K_CF_IZ], (1.0 + rear_scale) * k[K_CR_IZ]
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
def predict(k: np.ndarray, x: np.ndarray, P: np.ndarray, vx: float, delta: float, rho: float) -> None:
    """Time update in place (an extended Kalman filter): ``x = Phi x + Gamma u`` at the
    stiffnesses of the current ``c_f``, ``c_r``, which are held; ``P = F P F^T + Gamma_w Q
    Gamma_w^T`` plus the random-walk steps ``K_SCALE_VAR`` of ``c_f`` and ``c_r``. ``F`` is
    ``Phi`` with the columns of ``c_f`` and ``c_r``: the axle forces of the design model at the
    estimate [per unit of c], held over the step, through the ``w_a`` and ``w_r`` columns."""
    phi, gamma = transition(k, vx, x[FRONT_SCALE], x[REAR_SCALE])
    n = STATE_SIZE
    lf, lr = k[K_LF], k[K_LR]
    front_slip = delta - x[BETA] - lf * x[R] / vx  # Tagne (1): alpha_f, alpha_r
    rear_slip = -x[BETA] + lr * x[R] / vx
    accel_f, accel_r = k[K_CF_M] * front_slip, k[K_CR_M] * rear_slip  # d(lateral acceleration)/dc
    yaw_f, yaw_r = lf * k[K_CF_IZ] * front_slip, -lr * k[K_CR_IZ] * rear_slip  # d(yaw acceleration)/dc
    F = np.zeros((n, n))
    for i in range(4):
        for j in range(4):
            F[i, j] = phi[i][j]
        F[i, FRONT_SCALE] = gamma[i][2] * accel_f + gamma[i][3] * yaw_f
        F[i, REAR_SCALE] = gamma[i][2] * accel_r + gamma[i][3] * yaw_r
    F[FRONT_SCALE, FRONT_SCALE] = 1.0
    F[REAR_SCALE, REAR_SCALE] = 1.0
    old = x[:4].copy()
    for i in range(4):
        value = gamma[i][0] * delta + gamma[i][1] * rho
        for j in range(4):
            value += phi[i][j] * old[j]
        x[i] = value
    T = np.zeros((n, n))  # F P
    for i in range(n):
        for j in range(n):
            value = 0.0
            for m in range(n):
                value += F[i, m] * P[m * n + j]
            T[i, j] = value
    qa, qr = k[K_ACCEL_VAR], k[K_YAW_ACCEL_VAR]
    for i in range(n):
        for j in range(i, n):
            value = 0.0
            for m in range(n):
                value += T[i, m] * F[j, m]
            if i < 4 and j < 4:
                value += qa * gamma[i][2] * gamma[j][2] + qr * gamma[i][3] * gamma[j][3]
            P[i * n + j] = value
            P[j * n + i] = value
    P[FRONT_SCALE * n + FRONT_SCALE] += k[K_SCALE_VAR]
    P[REAR_SCALE * n + REAR_SCALE] += k[K_SCALE_VAR]


@njit(cache=True)
def correct(x: np.ndarray, P: np.ndarray, h: tuple[float, float, float, float, float, float], measured: float,
            variance: float) -> None:
    """Scalar measurement update in place with the row ``h`` [STATE_SIZE]."""
    n = STATE_SIZE
    ph = np.zeros(n)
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
                use_heading: bool) -> None:
    """One step in place (see :meth:`SideslipKalmanFilter.step`): predict over the last
    interval when ``started``, then correct with the yaw rate, the lateral error and, with
    ``use_heading``, the heading error."""
    vx = max(vx, k[K_MIN_SPEED])
    if started:
        predict(k, x, P, vx, delta, rho)
    correct(x, P, (0.0, 1.0, 0.0, 0.0, 0.0, 0.0), yaw_rate_meas, k[K_YAW_RATE_VAR])
    correct(x, P, (0.0, 0.0, 0.0, 1.0, 0.0, 0.0), lateral_error_meas, k[K_LATERAL_ERROR_VAR])
    if use_heading:
        # psi_e = e_dot/vx - beta (small angles).
        correct(x, P, (-1.0, 0.0, 1.0 / vx, 0.0, 0.0, 0.0), heading_error_meas, k[K_HEADING_ERROR_VAR])


class SideslipKalmanFilter:
    """Kalman filter of ``(beta, r, e_dot, e)`` on the design model, Tagne (1)-(4).

    Parameters
    ----------
    vehicle, mu : the filter's model of the car and the friction it assumes.
    params : noise model.
    dt : time between calls [s].

    Each :meth:`step` first predicts over the interval since the previous call with the speed,
    wheel angle and curvature it is given (held over that interval), then corrects with the
    measurements taken at its end. The first call after :meth:`reset` only corrects: the prior
    is the estimate at that first sample. The state ``x`` [STATE_SIZE], the covariance ``P``
    [COVARIANCE_SIZE, row-major] and ``started`` [1] are vectors that :func:`kalman_step` updates.
    """

    def __init__(self, vehicle: VehicleParams, mu: float, params: KalmanParams, dt: float) -> None:
        require_friction("Kalman filter", mu=mu)
        require_positive("Kalman filter", dt=dt)
        self.vehicle, self.mu, self.params, self.dt = vehicle, mu, params, dt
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
        self.constants = k
        self.x = np.zeros(STATE_SIZE)
        self.P = np.zeros(COVARIANCE_SIZE)
        self.started = np.zeros(1, dtype=np.bool_)
        self.reset()

    def reset(self, beta: float = 0.0, yaw_rate: float = 0.0, lateral_error_rate: float = 0.0,
              lateral_error: float = 0.0, front_scale: float = 0.0, rear_scale: float = 0.0) -> None:
        """Set the prior to the given state [rad, rad/s, m/s, m, -, -] with the params' spread."""
        p = self.params
        self.x[:] = (beta, yaw_rate, lateral_error_rate, lateral_error, front_scale, rear_scale)
        spread = np.array([p.initial_beta_std, p.initial_yaw_rate_std, p.initial_lateral_error_rate_std,
                           p.initial_lateral_error_std, p.initial_stiffness_scale_std, p.initial_stiffness_scale_std])
        self.P[:] = np.diag(spread**2).ravel()
        self.started[0] = False

    @property
    def state(self) -> tuple[float, float, float, float]:
        """Current estimate ``(beta, r, e_dot, e)``."""
        return tuple(self.x[:FRONT_SCALE].tolist())

    @property
    def stiffness_scales(self) -> tuple[float, float]:
        """Current estimates of the relative axle-stiffness errors ``(c_f, c_r)`` [-]: the
        filter's axle stiffnesses are ``(1 + c_f) mu Cf`` and ``(1 + c_r) mu Cr``."""
        return float(self.x[FRONT_SCALE]), float(self.x[REAR_SCALE])

    @property
    def covariance(self) -> tuple[tuple[float, ...], ...]:
        """Current error covariance, STATE_SIZE x STATE_SIZE in the state order
        ``BETA, R, E_DOT, E, FRONT_SCALE, REAR_SCALE``."""
        return tuple(tuple(row) for row in self.P.reshape(STATE_SIZE, STATE_SIZE).tolist())

    def step(self, vx: float, delta: float, rho: float, yaw_rate_meas: float,
             lateral_error_meas: float, heading_error_meas: float | None = None) -> StateEstimate:
        """Predict over the last interval and correct with this sample's measurements.

        Parameters
        ----------
        vx : longitudinal speed [m/s] over the interval.
        delta : road-wheel angle [rad] over the interval.
        rho : the path's heading rate d(heading)/ds [1/m] over the interval (its curvature on an
            exact path).
        yaw_rate_meas : measured yaw rate [rad/s].
        lateral_error_meas : measured lateral error at the centre of gravity [m].
        heading_error_meas : measured heading error [rad], or None when not measured.
        """
        use_heading = heading_error_meas is not None
        kalman_step(self.constants, self.x, self.P, bool(self.started[0]), float(vx), float(delta), float(rho),
                    float(yaw_rate_meas), float(lateral_error_meas),
                    float(heading_error_meas) if use_heading else 0.0, use_heading)
        self.started[0] = True
        x, P = self.x, self.P
        n = STATE_SIZE
        return StateEstimate(float(x[BETA]), float(x[R]), float(x[E_DOT]), float(x[E]),
                             math.sqrt(P[BETA * n + BETA]), math.sqrt(P[E_DOT * n + E_DOT]))

    def transition(self, vx: float, front_scale: float = 0.0,
                   rear_scale: float = 0.0) -> tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]]:
        """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s] with the
        relative stiffness errors ``front_scale``, ``rear_scale`` (:func:`transition`)."""
        return transition(self.constants, float(vx), float(front_scale), float(rear_scale))
