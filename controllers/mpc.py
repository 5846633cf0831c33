"""Linear time-varying model predictive control on the lateral error model, solved with OSQP
(Stellato et al., "OSQP: an operator splitting solver for quadratic programs", Math. Prog.
Comp. 2020) in the sparse form (states and moves both variables; Borrelli, Bemporad, Morari,
"Predictive Control for Linear and Hybrid Systems", Cambridge 2017, Section 8.2).

At each control step the model of :mod:`controllers.error_model` is discretised with a
zero-order hold of ``step`` [s] at the measured speed (so the model varies from step to
step) and driven over ``horizon`` steps by the preview's curvature ``rho_k`` at the distances
``vx step k``. The cost is the LQR's (:class:`controllers.lqr.LQRGains`) on the deviations
from the equilibrium of each step's curvature (:mod:`controllers.error_model`), times
``step`` so that it approximates the LQR's integral (a constant factor, left out when solving):

    min  sum_k [(x_k+1 - x*_k+1)' Q (x_k+1 - x*_k+1) + R (delta_k - delta*_k)^2] step
    s.t. x_k+1 = Ad x_k + Bd delta_k + Ed vx rho_k,  |delta_k| <= steer_max,
         |delta_0 - delta_prev| <= rate_max dt,  |delta_k - delta_k-1| <= rate_max step

with the steering limits of the controller's model of the car and ``dt`` the control step.
The first move is applied; the solver is warm started from the previous solution shifted by
one step. Without active constraints and with a long horizon the first move tends to the
LQR's as ``step`` tends to zero (the sampled cost differs from the integral by O(step)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from controllers.base import ControllerModel, Measurement, PathReference, SteeringCommand, gain, validate_gains
from controllers.error_model import PSI_E, STATE_SIZE, error_model
from controllers.feedforward import pack_model, sideslip_law, steady_steer_law
from controllers.lqr import LQRGains, validate_weights
from evaluator.errors import ConfigError

if TYPE_CHECKING:
    import scipy.sparse

_USABLE = (1, 2, 7)
"""OSQP status values whose solution is applied: solved, solved inaccurate, iteration limit."""


@njit(cache=True)
def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = a.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            for j in range(n):
                out[i, j] += a[i, k] * b[k, j]
    return out


@njit(cache=True)
def expm_small(a: np.ndarray) -> np.ndarray:
    """exp(a) of a small square matrix by scaling and squaring of a degree-12 Taylor series
    (Moler and Van Loan, "Nineteen dubious ways...", SIAM Review 2003, method 3), in plain
    loops: for a 6 x 6 matrix about 100 times cheaper than a BLAS-backed ``scipy.linalg.expm``
    call, whose threads stall on a loaded machine."""
    n = a.shape[0]
    norm = 0.0
    for i in range(n):
        norm = max(norm, np.abs(a[i]).sum())
    squarings = 0
    while norm > 0.5:
        norm *= 0.5
        squarings += 1
    scaled = a / 2.0**squarings
    result = np.eye(n)
    term = np.eye(n)
    for k in range(1, 13):
        term = _matmul(term, scaled) / k
        result += term
    for _ in range(squarings):
        result = _matmul(result, result)
    return result


@dataclass(frozen=True)
class MPCGains(LQRGains):
    """The LQR's weights (see :class:`controllers.lqr.LQRGains`), the prediction ``horizon``
    (a number of steps) and its ``step`` [s]: 20 x 0.05 s = 1 s ahead."""

    horizon: float = gain(20.0, "steps", "number of prediction steps (a whole number)")
    step: float = gain(0.05, "s", "prediction step")

    def __post_init__(self) -> None:
        validate_weights("mpc", self)
        validate_gains("mpc", horizon=self.horizon, step=self.step)
        if self.horizon != int(self.horizon) or self.horizon < 1 or self.step == 0:
            raise ConfigError(f"controller 'mpc': horizon must be a whole number >= 1 and step > 0 s, "
                              f"got horizon {self.horizon!r}, step {self.step!r}")


class MPC:
    """LTV MPC on the lateral error model with steering angle and rate constraints (OSQP).

    Variables ``(x_1 ... x_N, delta_0 ... delta_N-1)``; constraint rows: the N model
    equations (4 rows each), the N angle bounds, the N rate bounds."""

    diagnostic_names = ("delta_ss", "solve_iterations")

    def __init__(self, model: ControllerModel, gains: MPCGains) -> None:
        # Only when an MPC is built: together 0.05-0.1 s of every process's start-up otherwise.
        import osqp
        import scipy.sparse

        self._sparse = scipy.sparse
        self.model = model
        self.gains = gains
        self._packed = pack_model(model)
        n = self.n = int(gains.horizon)
        nx = n * STATE_SIZE
        q, r = gains.weights()
        self._q, self._r = q, r  # the cost times ``step`` has the same minimum
        hessian = scipy.sparse.block_diag([scipy.sparse.kron(scipy.sparse.eye(n), self._q),
                                           self._r * scipy.sparse.eye(n)], format="csc")
        # Model rows k: x_k+1 - Ad x_k - Bd u_k = Ed vx rho_k (+ Ad x_0 for k = 0). The values are
        # listed in a fixed order; _order maps that list onto the CSC data of the matrix.
        rows, cols = [], []
        for k in range(n):
            for i in range(STATE_SIZE):
                rows.append(k * STATE_SIZE + i)
                cols.append(k * STATE_SIZE + i)  # identity
            if k > 0:
                for i in range(STATE_SIZE):
                    for j in range(STATE_SIZE):
                        rows.append(k * STATE_SIZE + i)
                        cols.append((k - 1) * STATE_SIZE + j)  # -Ad
            for i in range(STATE_SIZE):
                rows.append(k * STATE_SIZE + i)
                cols.append(nx + k)  # -Bd
        for k in range(n):
            rows.append(nx + k)
            cols.append(nx + k)  # angle bound on u_k
            rows.append(nx + n + k)
            cols.append(nx + k)  # rate: u_k - u_k-1
            if k > 0:
                rows.append(nx + n + k)
                cols.append(nx + k - 1)
        self._rows, self._cols = np.array(rows), np.array(cols)
        shape = (nx + 2 * n, nx + n)
        tags = scipy.sparse.coo_matrix((np.arange(1.0, len(rows) + 1.0), (self._rows, self._cols)), shape).tocsc()
        self._order = tags.data.astype(int) - 1
        self._shape = shape
        self._steer_max = model.vehicle.steer_max
        self._rate_max = model.vehicle.steer_rate_max
        self._lower = np.concatenate([np.zeros(nx), np.full(n, -self._steer_max),
                                      np.full(n, -self._rate_max * gains.step)])
        self._upper = -self._lower
        self._upper[:nx] = 0.0
        self._setup = dict(P=hessian, q=np.zeros(nx + n), A=self._constraints(*self._discrete(10.0)[:2]),
                           l=self._lower, u=self._upper, warm_starting=True, polishing=False, eps_abs=1e-6,
                           eps_rel=1e-6, max_iter=20000, verbose=False)
        self._osqp = osqp.OSQP
        self._solver = None
        self._previous: np.ndarray | None = None
        self.last_solve_time = 0.0
        """Wall time of the last OSQP solve [s] (its ``info.solve_time``)."""

    def preview_distances(self, speed: float) -> tuple[float, ...]:
        """The horizon's points, ``max(speed, 0) step k`` [m] for k = 0 ... horizon."""
        return tuple(max(speed, 0.0) * self.gains.step * k for k in range(self.n + 1))

    def reset(self) -> None:
        """A new solver (OSQP keeps its iterates and step size between solves) and no previous move."""
        self._solver = self._osqp()
        self._solver.setup(**self._setup)
        self._previous = None

    def _discrete(self, vx: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Zero-order-hold (Ad, Bd, Ed) over ``step`` at speed ``vx``."""
        a, b, e = error_model(self.model, vx)
        augmented = np.zeros((STATE_SIZE + 2, STATE_SIZE + 2))
        augmented[:STATE_SIZE, :STATE_SIZE] = a
        augmented[:STATE_SIZE, STATE_SIZE] = b
        augmented[:STATE_SIZE, STATE_SIZE + 1] = e
        phi = expm_small(augmented * self.gains.step)
        return phi[:STATE_SIZE, :STATE_SIZE], phi[:STATE_SIZE, STATE_SIZE], phi[:STATE_SIZE, STATE_SIZE + 1]

    def _values(self, ad: np.ndarray, bd: np.ndarray) -> np.ndarray:
        """The constraint matrix's values in the order of its construction in ``__init__``."""
        identity = np.ones(STATE_SIZE)
        first = np.concatenate([identity, -bd])
        later = np.concatenate([identity, -ad.reshape(-1), -bd])
        bounds = np.concatenate([[1.0, 1.0], np.tile([1.0, 1.0, -1.0], self.n - 1)])
        return np.concatenate([first, np.tile(later, self.n - 1), bounds])

    def _constraints(self, ad: np.ndarray, bd: np.ndarray) -> scipy.sparse.csc_matrix:
        return self._sparse.coo_matrix((self._values(ad, bd), (self._rows, self._cols)), self._shape).tocsc()

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        if self._solver is None:
            self.reset()
        n, vx = self.n, measurement.vx
        nx = n * STATE_SIZE
        rho = reference.preview.curvature
        ad, bd, ed = self._discrete(vx)
        x0 = np.array([measurement.lateral_error, measurement.lateral_error_rate, measurement.heading_error,
                       measurement.yaw_rate - vx * rho[0]])
        target = np.zeros((n, STATE_SIZE))
        # Both equilibria are linear in the curvature: psi_e* = -beta* (Tagne (6)), delta* (Tagne (7)).
        target[:, PSI_E] = -sideslip_law(self._packed, vx, 1.0) * rho[1:]
        u_ss = steady_steer_law(self._packed, vx, 1.0) * rho[:n]
        linear = np.concatenate([-(target @ self._q).reshape(-1), -self._r * u_ss])
        equality = np.outer(vx * rho[:n], ed)
        equality[0] += ad @ x0
        lower, upper = self._lower.copy(), self._upper.copy()
        lower[:nx] = upper[:nx] = equality.reshape(-1)
        if self._previous is None:  # the first move: no previous command to limit the rate against
            lower[nx + n], upper[nx + n] = -np.inf, np.inf
        else:
            previous = self._previous[nx]
            lower[nx + n], upper[nx + n] = previous - self._rate_max * dt, previous + self._rate_max * dt
        self._solver.update(Ax=self._values(ad, bd)[self._order], q=linear, l=lower, u=upper)
        if self._previous is not None:
            shifted = np.concatenate([self._previous[STATE_SIZE:nx], self._previous[nx - STATE_SIZE:nx],
                                      self._previous[nx + 1:], self._previous[-1:]])
            self._solver.warm_start(x=shifted)
        result = self._solver.solve(raise_error=False)
        if result.info.status_val not in _USABLE:
            raise RuntimeError(f"controller 'mpc': OSQP {result.info.status} at t = {measurement.t:.2f} s")
        self._previous = result.x.copy()
        self.last_solve_time = result.info.solve_time
        # OSQP meets the constraints to its tolerance (1e-6); the applied move meets them exactly.
        first = min(max(result.x[nx], lower[nx], lower[nx + n]), upper[nx], upper[nx + n])
        self._previous[nx] = first
        return SteeringCommand(float(first), {"delta_ss": float(u_ss[0]),
                                                     "solve_iterations": float(result.info.iter)})


NAME, CONTROLLER, GAINS = "mpc", MPC, MPCGains
