"""Sideslip and lateral-error-rate estimation: a discrete Kalman filter on the design model.

The paper's set-up (Tagne Section VI): yaw rate and lateral error are measured, the sideslip
``beta`` and the lateral-error rate ``e_dot`` are estimated on the bicycle model. The filter's
state is the design model's ``x = (beta, r, e_dot, e)`` of Tagne (4), its known inputs the
road-wheel angle ``delta`` and the path curvature ``rho``:

    beta_dot = a11 beta + a12 r + mu Cf/(m Vx) delta + w_a/Vx                          # Tagne (1)
    r_dot    = a21 beta + a22 r + mu Lf Cf/Iz delta + w_r                              # Tagne (1)
    e_ddot   = Vx (beta_dot + r) - Vx^2 rho                                            # Tagne (3)

Process noise: an unmodelled lateral acceleration ``w_a`` [m/s^2] (it enters ``beta_dot`` as
``w_a/Vx`` and ``e_ddot`` as ``w_a``) and an unmodelled yaw acceleration ``w_r`` [rad/s^2];
this is where a wrong cornering stiffness or mass shows up. Each is white noise of the given
density, held over a step, so the per-step variance is ``density^2 / dt``.

Measurements: yaw rate ``r``, lateral error ``e`` and, when given, the heading error ``psi_e``
through the small-angle kinematics ``e_dot = Vx (psi_e + beta)``, i.e. the row
``psi_e = e_dot/Vx - beta``. Without the heading error ``beta`` is observable through the
tyre model only (``e_ddot`` depends on ``beta`` through ``a11``); with it, ``beta`` is also tied
to ``e_dot`` by kinematics. At the default noise levels that adds little, because ``e_dot``
itself comes mostly from the 2 cm lateral-error measurement: on the drive of
``tests/test_estimation.py`` the RMS sideslip error is 0.77 mrad with and 0.75 mrad without the
heading error (exact model), 1.8 and 1.7 mrad with Cf -40 %, 3.1 and 3.6 mrad with Cf +40 %.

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
    lateral_accel_density : density of the unmodelled lateral acceleration ``w_a``
        [m s^-2 Hz^-1/2] (3 m/s^2 per sample at 100 Hz with the default 0.3).
    yaw_accel_density : density of the unmodelled yaw acceleration ``w_r`` [rad s^-2 Hz^-1/2].
    initial_beta_std, initial_yaw_rate_std, initial_lateral_error_rate_std,
    initial_lateral_error_std : standard deviations of the prior [rad, rad/s, m/s, m].
    min_speed : speed at which the model is evaluated below it [m/s].

    Notes
    -----
    The two process densities were chosen for robustness to model error: on a synthetic 30 s
    drive of the linear model (10 -> 30 m/s, curvature up to 0.01 1/m, the noise defaults
    above), over filter models with Cf -40 %, -20 %, +40 %, Cr -40 % and m +20 %, the pair
    (0.3, 0.1) keeps the worst RMS sideslip error near 3 mrad (0.8 mrad with the exact model);
    lower densities trust the model more (0.2 mrad exact, 5 mrad worst), higher ones trust the
    lateral-error measurement more and are worse everywhere.
    """

    yaw_rate_std: float = 0.005
    lateral_error_std: float = 0.02
    heading_error_std: float = 0.005
    lateral_accel_density: float = 0.3
    yaw_accel_density: float = 0.1
    initial_beta_std: float = 0.02
    initial_yaw_rate_std: float = 0.05
    initial_lateral_error_rate_std: float = 0.5
    initial_lateral_error_std: float = 0.5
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
    """
    norm = max(abs(z00) + abs(z10), abs(z01) + abs(z11))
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
(K_SLIP_DAMPING, K_STIFFNESS_MOMENT, K_YAW_DAMPING, K_ACCEL_PER_STEER, K_YAW_ACCEL_PER_STEER, K_ACCEL_VAR,
 K_YAW_ACCEL_VAR, K_M, K_IZ, K_DT, K_MIN_SPEED, K_YAW_RATE_VAR, K_LATERAL_ERROR_VAR, K_HEADING_ERROR_VAR) = range(14)
CONSTANTS_SIZE = 14


@njit(cache=True)
def transition(k: np.ndarray, vx: float):
    """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s] for the
    constants ``k``. ``Phi`` is 4x4; ``Gamma`` is 4x4 with the columns ``delta`` [rad], ``rho``
    [1/m], ``w_a`` [m/s^2] and ``w_r`` [rad/s^2], each held over the step (row-major tuples)."""
    dt = k[K_DT]
    inv_vx = 1.0 / vx
    a11 = -k[K_SLIP_DAMPING] * inv_vx
    a12 = -1.0 - k[K_STIFFNESS_MOMENT] / k[K_M] * inv_vx**2
    a21 = -k[K_STIFFNESS_MOMENT] / k[K_IZ]
    a22 = -k[K_YAW_DAMPING] * inv_vx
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
    ka, kr = k[K_ACCEL_PER_STEER], k[K_YAW_ACCEL_PER_STEER]
    steer = (ka * accel[0] + kr * yaw[0], ka * accel[1] + kr * yaw[1],
             ka * accel[2] + kr * yaw[2], ka * accel[3] + kr * yaw[3])
    curvature = (0.0, 0.0, -vx * vx * dt, -0.5 * vx * vx * dt * dt)
    gamma = ((steer[0], curvature[0], accel[0], yaw[0]), (steer[1], curvature[1], accel[1], yaw[1]),
             (steer[2], curvature[2], accel[2], yaw[2]), (steer[3], curvature[3], accel[3], yaw[3]))
    return phi, gamma


@njit(cache=True)
def predict(k: np.ndarray, x: np.ndarray, P: np.ndarray, vx: float, delta: float, rho: float) -> None:
    """Time update in place: ``x = Phi x + Gamma u``, ``P = Phi P Phi^T + Gamma_w Q Gamma_w^T``
    (``P`` the upper triangle, row by row)."""
    phi, gamma = transition(k, vx)
    (f00, f01, _, _), (f10, f11, _, _), (g00, g01, _, _), (g10, g11, dt, _) = phi
    (s0, c0, a0, y0), (s1, c1, a1, y1), (s2, c2, a2, y2), (s3, c3, a3, y3) = gamma
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    x[0] = f00 * x0 + f01 * x1 + s0 * delta
    x[1] = f10 * x0 + f11 * x1 + s1 * delta
    x[2] = g00 * x0 + g01 * x1 + x2 + s2 * delta + c2 * rho
    x[3] = g10 * x0 + g11 * x1 + dt * x2 + x3 + s3 * delta + c3 * rho
    P00, P01, P02, P03, P11, P12, P13, P22, P23, P33 = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9]
    # T = Phi P, column by column (P symmetric).
    T00, T10 = f00 * P00 + f01 * P01, f10 * P00 + f11 * P01
    T20, T30 = g00 * P00 + g01 * P01 + P02, g10 * P00 + g11 * P01 + dt * P02 + P03
    T01, T11 = f00 * P01 + f01 * P11, f10 * P01 + f11 * P11
    T21, T31 = g00 * P01 + g01 * P11 + P12, g10 * P01 + g11 * P11 + dt * P12 + P13
    T02, T12 = f00 * P02 + f01 * P12, f10 * P02 + f11 * P12
    T22, T32 = g00 * P02 + g01 * P12 + P22, g10 * P02 + g11 * P12 + dt * P22 + P23
    T03, T13 = f00 * P03 + f01 * P13, f10 * P03 + f11 * P13
    T23, T33 = g00 * P03 + g01 * P13 + P23, g10 * P03 + g11 * P13 + dt * P23 + P33
    # Phi P Phi^T = T Phi^T (upper triangle), plus the process noise.
    qa, qr = k[K_ACCEL_VAR], k[K_YAW_ACCEL_VAR]
    P[0] = f00 * T00 + f01 * T01 + qa * a0 * a0 + qr * y0 * y0
    P[1] = f10 * T00 + f11 * T01 + qa * a0 * a1 + qr * y0 * y1
    P[2] = g00 * T00 + g01 * T01 + T02 + qa * a0 * a2 + qr * y0 * y2
    P[3] = g10 * T00 + g11 * T01 + dt * T02 + T03 + qa * a0 * a3 + qr * y0 * y3
    P[4] = f10 * T10 + f11 * T11 + qa * a1 * a1 + qr * y1 * y1
    P[5] = g00 * T10 + g01 * T11 + T12 + qa * a1 * a2 + qr * y1 * y2
    P[6] = g10 * T10 + g11 * T11 + dt * T12 + T13 + qa * a1 * a3 + qr * y1 * y3
    P[7] = g00 * T20 + g01 * T21 + T22 + qa * a2 * a2 + qr * y2 * y2
    P[8] = g10 * T20 + g11 * T21 + dt * T22 + T23 + qa * a2 * a3 + qr * y2 * y3
    P[9] = g10 * T30 + g11 * T31 + dt * T32 + T33 + qa * a3 * a3 + qr * y3 * y3


@njit(cache=True)
def correct(x: np.ndarray, P: np.ndarray, ph0: float, ph1: float, ph2: float, ph3: float, hph: float,
            innovation: float, variance: float) -> None:
    """Scalar measurement update in place, given ``P h`` [4], ``h^T P h`` and the innovation."""
    s = hph + variance
    k0, k1, k2, k3 = ph0 / s, ph1 / s, ph2 / s, ph3 / s
    x[0] += k0 * innovation
    x[1] += k1 * innovation
    x[2] += k2 * innovation
    x[3] += k3 * innovation
    P[0] -= k0 * ph0
    P[1] -= k0 * ph1
    P[2] -= k0 * ph2
    P[3] -= k0 * ph3
    P[4] -= k1 * ph1
    P[5] -= k1 * ph2
    P[6] -= k1 * ph3
    P[7] -= k2 * ph2
    P[8] -= k2 * ph3
    P[9] -= k3 * ph3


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
    correct(x, P, P[1], P[4], P[5], P[6], P[4], yaw_rate_meas - x[R], k[K_YAW_RATE_VAR])
    correct(x, P, P[3], P[6], P[8], P[9], P[9], lateral_error_meas - x[E], k[K_LATERAL_ERROR_VAR])
    if use_heading:
        # Row h = (-1, 0, 1/vx, 0): psi_e = e_dot/vx - beta.
        w = 1.0 / vx
        ph0, ph1, ph2, ph3 = w * P[2] - P[0], w * P[5] - P[1], w * P[7] - P[2], w * P[8] - P[3]
        correct(x, P, ph0, ph1, ph2, ph3, w * ph2 - ph0, heading_error_meas - (w * x[E_DOT] - x[BETA]),
                k[K_HEADING_ERROR_VAR])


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
    is the estimate at that first sample. The state ``x`` [4], the covariance ``P`` (upper
    triangle, 10) and ``started`` [1] are float vectors that :func:`kalman_step` updates.
    """

    def __init__(self, vehicle: VehicleParams, mu: float, params: KalmanParams, dt: float) -> None:
        require_friction("Kalman filter", mu=mu)
        require_positive("Kalman filter", dt=dt)
        self.vehicle, self.mu, self.params, self.dt = vehicle, mu, params, dt
        v = vehicle
        k = np.empty(CONSTANTS_SIZE)
        k[K_SLIP_DAMPING] = mu * (v.Cf + v.Cr) / v.m  # -a11 Vx
        k[K_STIFFNESS_MOMENT] = mu * (v.Lf * v.Cf - v.Lr * v.Cr)  # -a21 Iz
        k[K_YAW_DAMPING] = mu * (v.Lf**2 * v.Cf + v.Lr**2 * v.Cr) / v.Iz  # -a22 Vx
        k[K_ACCEL_PER_STEER] = mu * v.Cf / v.m  # lateral acceleration per rad of delta
        k[K_YAW_ACCEL_PER_STEER] = mu * v.Lf * v.Cf / v.Iz  # yaw acceleration per rad of delta
        k[K_ACCEL_VAR] = params.lateral_accel_density**2 / dt
        k[K_YAW_ACCEL_VAR] = params.yaw_accel_density**2 / dt
        k[K_M], k[K_IZ], k[K_DT], k[K_MIN_SPEED] = v.m, v.Iz, dt, params.min_speed
        k[K_YAW_RATE_VAR] = params.yaw_rate_std**2
        k[K_LATERAL_ERROR_VAR] = params.lateral_error_std**2
        k[K_HEADING_ERROR_VAR] = params.heading_error_std**2
        self.constants = k
        self.x = np.zeros(4)
        self.P = np.zeros(10)
        self.started = np.zeros(1, dtype=np.bool_)
        self.reset()

    def reset(self, beta: float = 0.0, yaw_rate: float = 0.0, lateral_error_rate: float = 0.0,
              lateral_error: float = 0.0) -> None:
        """Set the prior to the given state [rad, rad/s, m/s, m] with the params' spread."""
        p = self.params
        self.x[:] = (beta, yaw_rate, lateral_error_rate, lateral_error)
        self.P[:] = (p.initial_beta_std**2, 0.0, 0.0, 0.0,
                     p.initial_yaw_rate_std**2, 0.0, 0.0,
                     p.initial_lateral_error_rate_std**2, 0.0,
                     p.initial_lateral_error_std**2)
        self.started[0] = False

    @property
    def state(self) -> tuple[float, float, float, float]:
        """Current estimate ``(beta, r, e_dot, e)``."""
        return tuple(self.x.tolist())

    @property
    def covariance(self) -> tuple[tuple[float, ...], ...]:
        """Current error covariance, 4x4 in the state order ``BETA, R, E_DOT, E``."""
        P00, P01, P02, P03, P11, P12, P13, P22, P23, P33 = self.P.tolist()
        return ((P00, P01, P02, P03), (P01, P11, P12, P13), (P02, P12, P22, P23), (P03, P13, P23, P33))

    def step(self, vx: float, delta: float, rho: float, yaw_rate_meas: float,
             lateral_error_meas: float, heading_error_meas: float | None = None) -> StateEstimate:
        """Predict over the last interval and correct with this sample's measurements.

        Parameters
        ----------
        vx : longitudinal speed [m/s] over the interval.
        delta : road-wheel angle [rad] over the interval.
        rho : path curvature [1/m] over the interval.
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
        return StateEstimate(float(x[BETA]), float(x[R]), float(x[E_DOT]), float(x[E]), math.sqrt(P[0]),
                             math.sqrt(P[7]))

    def transition(self, vx: float) -> tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]]:
        """Exact zero-order-hold ``(Phi, Gamma)`` over ``dt`` at speed ``vx`` [m/s]
        (:func:`transition`)."""
        return transition(self.constants, float(vx))
