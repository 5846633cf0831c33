"""The inner loop between two SUMO syncs: sensing, controller, actuator and plant, compiled.

One *tick* is ``min(control_dt, sumo_dt)``. At a control step the loop projects the plant's
pose on the path, looks up the friction, logs the true signals, measures them
(:func:`observe`: delay, pre-drawn noise, Kalman filter), runs the controller and checks the
limits (:func:`check`); every tick it sets the acceleration (speed follower, traffic-aware IDM
cap, friction circle) and integrates the actuator and the plant sub-steps
(:func:`advance_tick`). Each of these is a numba-compiled function of floats and arrays, and
each law inside them (projection, friction, Kalman step, controller, actuator, plant
right-hand side, speed follower) is written once, in its own module.

:func:`run_ticks` runs the ticks up to the next SUMO sync in one compiled call for the
built-in controllers (:mod:`controllers.compiled`); for plug-ins and preview controllers
(the law EXTERNAL) it stops at every control step after sensing, and
:class:`evaluator.ego.EgoVehicle` calls the controller from Python and hands the command back
to the next call. On a path that is not sampled the ego runs the same functions one by one
from Python. The log is a preallocated float array with the columns of
:data:`evaluator.trajectory.BASE_COLUMNS` then the controller's diagnostics; row ``j`` is
control step ``j``.

numba's on-disk cache (``cache=True``) is keyed by each function's own source file only;
:mod:`evaluator.jit_cache` clears all the package's numba caches at import when any source
file changed, so editing a law in another module never leaves this loop with the old law.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controllers.compiled import control_law
from evaluator.longitudinal import friction_limited_acceleration
from evaluator.road.friction import friction_law
from evaluator.road.projection import project_on_samples, start_sample, value_at
from evaluator.sensing.estimation import kalman_step
from evaluator.sensing.noise import noisy_value
from evaluator.sensing.steering import wheel_angles_since
from evaluator.speed import follower_acceleration, follower_target, idm_law
from evaluator.trajectory import BASE_COLUMNS
from evaluator.vehicle.integrators import advance
from evaluator.vehicle.params import GRAVITY
from evaluator.vehicle.plants import PSI, R, VY, X, Y

# Log columns.
(C_T, C_X, C_Y, C_YAW, C_VX, C_VY, C_AX, C_YAW_RATE, C_BETA, C_AY, C_S, C_E, C_E_DOT, C_PSI_E, C_RHO,
 C_YAW_RATE_REF, C_HEADING_RATE, C_STEER_CMD, C_STEER, C_MU, C_MEAS_YAW_RATE, C_MEAS_BETA, C_MEAS_E, C_MEAS_E_DOT,
 C_MEAS_PSI_E, C_CONTROLLER_TIME) = range(len(BASE_COLUMNS))
C_DIAGNOSTICS = len(BASE_COLUMNS)
"""First column of the controller's diagnostics."""

# The ego's scalar state (a float vector shared by both callers); E_MEAS_VX is the speed the
# controller was given at the last control step.
E_VX, E_AX, E_DELTA, E_DELTA_CMD, E_S, E_MU, E_AY, E_MEAS_VX = range(8)
EGO_SIZE = 8

# Sensing modes (the order of evaluator.sensing.modes.SENSING_MODES).
IDEAL, NOISY, ESTIMATED = range(3)
# Noise vector: standard deviations then biases of yaw rate, lateral error, heading error, speed.
N_STD, N_BIAS = 0, 4

# What ends a run of ticks.
(CONTINUE, COLLISION, LEFT_ROAD, LATERAL_LIMIT, HEADING_LIMIT, DESYNC, END_OF_ROUTE, DURATION,
 DIVERGED, BAD_STEER, LOG_FULL, NEED_COMMAND) = range(12)

EXTERNAL = -1
"""Law code of a controller called by the caller (:func:`run_ticks` returns NEED_COMMAND)."""


@njit(cache=True)
def observe(j: int, t: float, plant: np.ndarray, ego: np.ndarray, s: float, e: float, psi_e: float, rho: float,
            heading_rate: float, mu: float, mode: int, delay: int, plant_steps: int, plant_dt: float,
            time_constant: float, rate_max: float, angle_max: float, noise: np.ndarray, draws: np.ndarray,
            kalman: np.ndarray, kalman_x: np.ndarray, kalman_p: np.ndarray, kalman_started: np.ndarray,
            log: np.ndarray) -> None:
    """Log control step ``j`` at time ``t`` [s] with the pose's projection (s [m], e [m],
    psi_e [rad], curvature rho [1/m], the path's d(heading)/ds ``heading_rate`` [1/m]) and
    friction ``mu``, and what the controller is given.

    The measurement of step ``j`` is the truth of step ``max(j - delay, 0)`` (the first sample
    is repeated until the delay is filled) with bias and noise ``draws[j]``; in mode
    ESTIMATED the Kalman filter, fed the delayed wheel angle and heading rate, gives the
    sideslip and the lateral-error rate, predicted over the delay with the wheel angles the
    car knows since: the delayed angle moved by the commands logged since through its
    actuator model (:func:`evaluator.sensing.steering.wheel_angles_since`: the actuator's
    ``time_constant`` [s], ``rate_max`` [rad/s], ``angle_max`` [rad] over ``plant_steps``
    plant steps of ``plant_dt`` [s] per control step). Ideal sensing passes the truth."""
    x, y, yaw, vy, r = plant[X], plant[Y], plant[PSI], plant[VY], plant[R]
    ego[E_S] = s
    ego[E_MU] = mu
    vx = ego[E_VX]
    row = log[j]
    row[C_T], row[C_X], row[C_Y], row[C_YAW], row[C_VX], row[C_VY] = t, x, y, yaw, vx, vy
    row[C_AX], row[C_YAW_RATE], row[C_BETA], row[C_AY] = ego[E_AX], r, math.atan2(vy, vx), ego[E_AY]
    row[C_S], row[C_E], row[C_PSI_E], row[C_RHO] = s, e, psi_e, rho
    row[C_E_DOT] = vx * math.sin(psi_e) + vy * math.cos(psi_e)  # Frenet frame, exact for any curvature
    row[C_YAW_RATE_REF] = vx * rho
    row[C_HEADING_RATE] = heading_rate
    row[C_STEER], row[C_MU] = ego[E_DELTA], mu
    if mode == IDEAL:
        row[C_MEAS_YAW_RATE], row[C_MEAS_BETA], row[C_MEAS_E] = r, row[C_BETA], e
        row[C_MEAS_E_DOT], row[C_MEAS_PSI_E] = row[C_E_DOT], psi_e
        ego[E_MEAS_VX] = vx
        return
    old = log[max(j - delay, 0)]
    d = draws[j]
    yaw_rate = noisy_value(old[C_YAW_RATE], noise[N_BIAS], noise[N_STD], d[0])
    lateral_error = noisy_value(old[C_E], noise[N_BIAS + 1], noise[N_STD + 1], d[1])
    heading_error = noisy_value(old[C_PSI_E], noise[N_BIAS + 2], noise[N_STD + 2], d[2])
    speed = noisy_value(old[C_VX], noise[N_BIAS + 3], noise[N_STD + 3], d[3])
    row[C_MEAS_YAW_RATE], row[C_MEAS_E], row[C_MEAS_PSI_E] = yaw_rate, lateral_error, heading_error
    if mode == NOISY:
        row[C_MEAS_BETA], row[C_MEAS_E_DOT] = old[C_BETA], old[C_E_DOT]
    else:
        # The commands of steps j - delay .. j - 1 (those since step 0 at start-up).
        steer_since = np.empty(delay)
        wheel_angles_since(old[C_STEER], log[max(j - delay, 0):j, C_STEER_CMD], plant_steps, plant_dt, time_constant,
                           rate_max, angle_max, steer_since)
        row[C_MEAS_BETA], row[C_MEAS_E_DOT] = kalman_step(kalman, kalman_x, kalman_p, kalman_started[0], speed,
                                                          old[C_STEER], old[C_HEADING_RATE], yaw_rate, lateral_error,
                                                          heading_error, True, steer_since)
        kalman_started[0] = True
    ego[E_MEAS_VX] = speed


@njit(cache=True)
def command(j: int, steer: float, ego: np.ndarray, log: np.ndarray) -> None:
    """Hold the controller's ``steer`` [rad] from control step ``j`` on."""
    log[j, C_STEER_CMD] = steer
    ego[E_DELTA_CMD] = steer


@njit(cache=True)
def check(j: int, log: np.ndarray, collision: bool, on_lane: bool, sumo_residual: float,
          max_lateral_error: float, max_heading_error: float, desync_threshold: float, end_s: float) -> int:
    """What ends the run at control step ``j`` (CONTINUE: nothing), in this order: a
    collision or the ego on no lane at the last SUMO sync, the lateral or heading error over
    its limit, SUMO's ego farther than ``desync_threshold`` [m] from the plant's at the last
    sync, the end of the route (``s >= end_s`` [m])."""
    row = log[j]
    if collision:
        return COLLISION
    if not on_lane:
        return LEFT_ROAD
    if abs(row[C_E]) > max_lateral_error:
        return LATERAL_LIMIT
    if abs(row[C_PSI_E]) > max_heading_error:
        return HEADING_LIMIT
    if sumo_residual > desync_threshold:
        return DESYNC
    if row[C_S] >= end_s:
        return END_OF_ROUTE
    return CONTINUE


@njit(cache=True)
def advance_tick(t: float, tick: float, substeps: int, plant_dt: float, plant: np.ndarray, ego: np.ndarray,
                 model: int, p: np.ndarray, time_constant: float, rate_max: float, angle_max: float,
                 kind: int, breakpoints: np.ndarray, speeds: np.ndarray, constant: float,
                 max_acceleration: float, max_deceleration: float, traffic_aware: bool, gap_leader: float,
                 leader_speed: float, idm: np.ndarray) -> bool:
    """Move the true motion from ``t`` by one ``tick`` [s] (``substeps`` plant steps of
    ``plant_dt``) with the held command; False once the state is no longer finite.

    The acceleration is the speed follower's, capped by the IDM behind the leader of the last
    SUMO sync (``traffic_aware``, ``idm = (min_gap, time_headway, exponent)``), then by the
    friction circle left by the lateral acceleration; the speed never drops below zero."""
    vx = ego[E_VX]
    max_ax = math.inf
    if traffic_aware and not math.isnan(gap_leader):
        max_ax = idm_law(vx, follower_target(kind, breakpoints, speeds, constant, t, ego[E_S]), gap_leader,
                         leader_speed, max_acceleration, max_deceleration, idm[0], idm[1], idm[2])
    ax = follower_acceleration(kind, breakpoints, speeds, constant, max_acceleration, max_deceleration,
                               t, ego[E_S], vx, tick)
    ax = friction_limited_acceleration(min(ax, max_ax), ego[E_AY], ego[E_MU], GRAVITY)
    ax = max(ax, -vx / tick)
    ego[E_AX] = ax
    delta, ay = advance(model, plant, ego[E_DELTA], ego[E_DELTA_CMD], vx, ax, ego[E_MU], p, time_constant,
                        rate_max, angle_max, plant_dt, substeps)
    ego[E_DELTA], ego[E_AY] = delta, ay
    ego[E_VX] = vx + ax * tick
    return math.isfinite(delta)


# Packed settings of run_ticks (fixed for a run; see EgoVehicle._settings).
(I_CONTROL_EVERY, I_SUBSTEPS, I_MODEL, I_WINDOW, I_MODE, I_DELAY, I_LAW, I_KIND, I_TRAFFIC_AWARE) = range(9)
(F_TICK, F_CONTROL_DT, F_PLANT_DT, F_SPACING, F_PER_METRE, F_FRICTION_DEFAULT, F_CONSTANT, F_MAX_ACCELERATION,
 F_MAX_DECELERATION, F_TIME_CONSTANT, F_RATE_MAX, F_ANGLE_MAX, F_IDM) = range(13)
F_SIZE = F_IDM + 3
# What the last SUMO sync said and the limits (run_ticks' ``sync``).
(S_GAP_LEADER, S_LEADER_SPEED, S_COLLISION, S_ON_LANE, S_SUMO_RESIDUAL, S_MAX_LATERAL_ERROR, S_MAX_HEADING_ERROR,
 S_DESYNC_THRESHOLD, S_END_S) = range(9)
S_SIZE = 9


@njit(cache=True)
def sense(j: int, t: float, ints: np.ndarray, floats: np.ndarray, plant: np.ndarray, ego: np.ndarray,
          path: np.ndarray, friction: np.ndarray, noise: np.ndarray, draws: np.ndarray, kalman: np.ndarray,
          kalman_x: np.ndarray, kalman_p: np.ndarray, kalman_started: np.ndarray, log: np.ndarray) -> float:
    """Control step ``j`` at ``t`` [s] on a sampled path (see :func:`run_ticks` for the packed
    arguments): project the pose, look up the friction and the heading rate (``path[5]``) and
    :func:`observe`; returns the curvature [1/m] at the foot point."""
    xs = path[0]
    s, e, psi_e, _, rho = project_on_samples(xs, path[1], path[2], path[3], path[4], floats[F_SPACING],
                                             ints[I_WINDOW], start_sample(ego[E_S], floats[F_PER_METRE], len(xs) - 1),
                                             plant[X], plant[Y], plant[PSI])
    mu = friction_law(friction[0], friction[1], friction[2], floats[F_FRICTION_DEFAULT], s)
    heading_rate = value_at(path[5], floats[F_PER_METRE], s)
    observe(j, t, plant, ego, s, e, psi_e, rho, heading_rate, mu, ints[I_MODE], ints[I_DELAY],
            ints[I_CONTROL_EVERY] * ints[I_SUBSTEPS], floats[F_PLANT_DT], floats[F_TIME_CONSTANT], floats[F_RATE_MAX],
            floats[F_ANGLE_MAX], noise, draws, kalman, kalman_x, kalman_p, kalman_started, log)
    return rho


@njit(cache=True)
def run_ticks(k0: int, n: int, last_tick: int, sync: np.ndarray, given: bool, steer_in: float, ints: np.ndarray,
              floats: np.ndarray, plant: np.ndarray, ego: np.ndarray, p: np.ndarray, path: np.ndarray,
              friction: np.ndarray, speed: np.ndarray, noise: np.ndarray, draws: np.ndarray, kalman: np.ndarray,
              kalman_x: np.ndarray, kalman_p: np.ndarray, kalman_started: np.ndarray, gains: np.ndarray,
              law_model: np.ndarray, law_state: np.ndarray, diag: np.ndarray, log: np.ndarray) -> tuple[int, int]:
    """Ticks ``k0 .. k0 + n - 1`` with the built-in law ``ints[I_LAW]``
    (:func:`controllers.compiled.control_law`); returns (what ended them, the tick it happened
    at or ``k0 + n``). ``last_tick`` is the tick of the duration (-1: none).

    With the law EXTERNAL the caller runs the controller: at a control step the ticks stop
    after sensing with NEED_COMMAND; the caller logs the diagnostics and calls again from that
    tick with ``given`` and the command ``steer_in`` [rad], which then holds like a built-in
    law's. ``sync`` is what the last SUMO sync said and the limits (S_*), ``ints`` and
    ``floats`` the run's settings (indices I_* and F_*); ``path`` holds the samples ``(x, y, cos, sin, curvature, heading_rate)`` by
    row, ``friction`` the zones ``(starts, ends, mu)``, ``speed`` the follower's breakpoints
    and speeds. LOG_FULL asks the caller for a longer log and the same call again (the
    arguments are packed arrays because each costs time at every call from Python; those
    after ``steer_in`` are the same for a run, and the caller packs them once)."""
    control_every, substeps, model = ints[I_CONTROL_EVERY], ints[I_SUBSTEPS], ints[I_MODEL]
    law, kind, traffic_aware = ints[I_LAW], ints[I_KIND], ints[I_TRAFFIC_AWARE] != 0
    tick, control_dt, plant_dt = floats[F_TICK], floats[F_CONTROL_DT], floats[F_PLANT_DT]
    collision, on_lane = sync[S_COLLISION] != 0.0, sync[S_ON_LANE] != 0.0
    for k in range(k0, k0 + n):
        t = k * tick
        if k % control_every == 0:
            j = k // control_every
            if given and k == k0:
                steer = steer_in
            else:
                if j >= len(log):
                    return LOG_FULL, k
                rho = sense(j, t, ints, floats, plant, ego, path, friction, noise, draws, kalman, kalman_x, kalman_p,
                            kalman_started, log)
                if law == EXTERNAL:
                    return NEED_COMMAND, k
                row = log[j]
                steer = control_law(law, gains, law_model, law_state, ego[E_MEAS_VX], row[C_MEAS_YAW_RATE],
                                    row[C_MEAS_BETA], row[C_MEAS_E], row[C_MEAS_E_DOT], row[C_MEAS_PSI_E], rho,
                                    control_dt, diag)
                row[C_CONTROLLER_TIME] = np.nan
                for i in range(len(diag)):
                    row[C_DIAGNOSTICS + i] = diag[i]
            command(j, steer, ego, log)
            if not math.isfinite(steer):
                return BAD_STEER, k
            code = check(j, log, collision, on_lane, sync[S_SUMO_RESIDUAL], sync[S_MAX_LATERAL_ERROR],
                         sync[S_MAX_HEADING_ERROR], sync[S_DESYNC_THRESHOLD], sync[S_END_S])
            if code != CONTINUE:
                return code, k
        if last_tick >= 0 and k >= last_tick:
            return DURATION, k
        if not advance_tick(t, tick, substeps, plant_dt, plant, ego, model, p, floats[F_TIME_CONSTANT],
                            floats[F_RATE_MAX], floats[F_ANGLE_MAX], kind, speed[0], speed[1], floats[F_CONSTANT],
                            floats[F_MAX_ACCELERATION], floats[F_MAX_DECELERATION], traffic_aware,
                            sync[S_GAP_LEADER], sync[S_LEADER_SPEED], floats[F_IDM:F_IDM + 3]):
            return DIVERGED, k
    return CONTINUE, k0 + n
