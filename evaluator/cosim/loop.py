"""The co-simulation loop: the ego's dynamics stepped in sync with SUMO.

Each tick of ``min(control_dt, sumo_dt)``: (at a control step) sense -> control -> log, then
actuate and integrate the plant sub-steps; the ticks between two SUMO steps run in one call
of :meth:`evaluator.ego.EgoVehicle.run_ticks` (compiled for the built-in controllers). Then
(at a SUMO step) the loop places the ego in SUMO, steps SUMO and reads back the ego and its
neighbours. The plant integrates in the global frame; the reference path only produces what
the controller sees. A log row at time ``t`` holds the plant at ``t`` and what SUMO reported
after its last step, which placed the ego at the plant's pose of that step (with the default
0.1 s SUMO step, the SUMO columns are sampled at 10 Hz).

A run always ends with a status (:class:`evaluator.status.Status`: ok, diverged, left_road,
collision, desync, timeout, error) and the time series so far.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numba import njit

from controllers.base import BadCommand
from evaluator import defaults
from evaluator import segment as seg
from evaluator.cosim.frames import cg_to_front_bumper
from evaluator.cosim.session import SumoSession
from evaluator.ego import EgoVehicle, InitialCondition, Limits, sync_vector
from evaluator.errors import EvaluatorError
from evaluator.road.lane_departure import LaneDeparture, departure_of_pose
from evaluator.run_setup import ControlSetup
from evaluator.scenario.scenario import FrictionProfile
from evaluator.speed import SpeedProfile
from evaluator.status import STATUSES, Status  # noqa: F401 (STATUSES re-exported for callers of the loop)
from evaluator.validation import require_finite, require_friction, require_positive, whole_ratio
from evaluator.vehicle.plants import PSI, X, Y

COSIM_COLUMNS = ("gap_leader", "gap_follower", "ttc", "sumo_residual", "sumo_speed_residual",
                 "lane_departure", "collision")
(GAP_LEADER, GAP_FOLLOWER, TTC, SUMO_RESIDUAL, SUMO_SPEED_RESIDUAL, LANE_DEPARTURE,
 COLLISION) = range(len(COSIM_COLUMNS))
"""Units: gap_leader, gap_follower [m] bumper to bumper (nan: none found; the follower is searched 250 m
behind, the leader at least 250 m ahead: SUMO may report one farther, up to 322 m on icy_patch); ttc [s] time
to collision with the leader (inf when not closing); sumo_residual [m] distance between SUMO's
ego front bumper and the plant's; sumo_speed_residual [m/s] SUMO's ego speed minus the plant's;
lane_departure 1 while no lane of the route's edge holds the whole ego body
(:mod:`evaluator.road.lane_departure`, from the plant's pose at the SUMO step); collision 1
in the step the ego's body overlapped another vehicle's or SUMO registered a collision of the
ego (:class:`evaluator.cosim.session.EgoObservation`)."""


@dataclass(frozen=True)
class RunLimits:
    """max_lateral_error [m], max_heading_error [rad]: beyond them the run has ``diverged``;
    desync_threshold [m]: SUMO/plant position residual that ends it with ``desync``;
    wall_time [s]: the ``timeout`` limit."""

    max_lateral_error: float = defaults.MAX_LATERAL_ERROR
    max_heading_error: float = defaults.MAX_HEADING_ERROR
    desync_threshold: float = defaults.DESYNC_THRESHOLD
    wall_time: float = defaults.WALL_TIME


@dataclass(frozen=True, kw_only=True)
class RunConfig(ControlSetup):
    """Everything one co-simulation run needs (a campaign's resolved run spec): the ego's
    :class:`~evaluator.run_setup.ControlSetup` and the road: the ``scenario``, a uniform
    friction ``mu`` [-] overriding its zones (None: the scenario's), a ``speed`` profile (None:
    the scenario's), ``traffic_aware`` (also keep a safe gap to the SUMO leader), the SUMO step
    ``sumo_dt`` [s], the ``duration`` [s] (None: the scenario's), the start offset from the path
    (``initial_lateral_offset`` [m], ``initial_heading_error`` [rad]), the ``limits`` and an
    ``fcd_file`` for SUMO's FCD output (None: none)."""

    scenario: Any  # evaluator.scenario.Scenario
    mu: float | None = None
    speed: SpeedProfile | None = None
    traffic_aware: bool = False
    sumo_dt: float = defaults.SUMO_DT
    duration: float | None = None
    initial_lateral_offset: float = 0.0
    initial_heading_error: float = 0.0
    limits: RunLimits = RunLimits()
    fcd_file: Path | None = None

    def __post_init__(self) -> None:
        if self.duration is not None:
            require_positive("run", duration=self.duration)
        if self.mu is not None:
            require_friction("run", mu=self.mu)
        require_finite("run", initial_lateral_offset=self.initial_lateral_offset,
                       initial_heading_error=self.initial_heading_error)


@dataclass
class RunResult:
    """status (a :class:`~evaluator.status.Status`), message, the time series, wall time [s], simulated time [s]
    and, for a run that ended in ``error`` with an exception, its formatted traceback."""

    status: str
    message: str
    timeseries: pd.DataFrame
    wall_time: float
    sim_time: float
    traceback: str | None = None


def run_cosim(config: RunConfig, raise_user_errors: bool = False) -> RunResult:
    """Run one co-simulation. A run that fails ends with status ``error`` and its message;
    with ``raise_user_errors`` an :class:`EvaluatorError` (bad input, SUMO not starting, a
    route the ego cannot be placed on) propagates instead, for the command line."""
    started = time.perf_counter()
    ego: EgoVehicle | None = None
    session: SumoSession | None = None
    status, message, t, trace = Status.OK, "", 0.0, None
    cosim_log = np.empty((0, len(COSIM_COLUMNS)))
    try:
        scenario = config.scenario
        tick = min(config.control_dt, config.sumo_dt)
        control_every = whole_ratio(config.control_dt, tick, "controller step / SUMO step")
        sumo_every = whole_ratio(config.sumo_dt, tick, "SUMO step / controller step")
        whole_ratio(tick, config.plant_dt, "SUMO or controller step / plant step")
        path = scenario.reference_path()
        start_s = scenario.start_s()
        friction = FrictionProfile(default=config.mu) if config.mu is not None else scenario.friction_profile()
        speed = config.speed or scenario.speed()
        follower = speed.follower(path)
        duration = config.duration if config.duration is not None else scenario.end.duration
        end_s = path.length - config.vehicle.cg_to_front_bumper - 1.0 if scenario.end.route_end or duration is None else math.inf
        n_ticks = whole_ratio(duration, tick, "duration / step") if duration is not None else None
        ego = config.ego(path=path, friction=friction, speed=follower,
                         initial=InitialCondition(s=start_s, lateral_offset=config.initial_lateral_offset,
                                                  heading_error=config.initial_heading_error),
                         mu=defaults.ROAD_MU if config.mu is None else config.mu,
                         log_rows=n_ticks // control_every + 1 if n_ticks is not None else None,
                         traffic_aware=config.traffic_aware)
        limits = Limits(config.limits.max_lateral_error, config.limits.max_heading_error,
                        config.limits.desync_threshold, end_s)
        cosim_log = np.full((len(ego.log), len(COSIM_COLUMNS)), np.nan)

        session = SumoSession(scenario.net_file, scenario.route_files, seed=config.seed,
                              step_length=config.sumo_dt, extra_options=scenario.sumo_options,
                              fcd_file=config.fcd_file)
        session.start()
        session.add_ego(scenario.route, scenario.start_lane, scenario.start_position + config.vehicle.cg_to_front_bumper,
                        config.vehicle, ego.vx)
        departure = LaneDeparture(scenario.route_geometry(), scenario.lane_path(), config.vehicle)
        session.place_ego(ego.x[X], ego.x[Y], ego.x[PSI])
        observation = session.step(ego.vx)
        k = 0
        columns, sync = np.empty(len(COSIM_COLUMNS)), sync_vector(limits)
        cg_to_front, departure_arguments = config.vehicle.cg_to_front_bumper, departure.pose_arguments(path)
        while True:
            sync_columns(ego.x, ego.state, cg_to_front, observation.x, observation.y, observation.speed,
                         observation.gap_leader, observation.leader_speed, observation.gap_follower,
                         observation.collision, bool(observation.lane_id), columns, sync, *departure_arguments)
            first_row = ego.rows
            result = ego.run_synced(k, sumo_every, tick, n_ticks, sync)
            if len(cosim_log) < len(ego.log):
                cosim_log = np.concatenate((cosim_log, np.full((len(ego.log) - len(cosim_log), len(COSIM_COLUMNS)),
                                                                np.nan)))
            cosim_log[first_row:ego.rows] = columns
            k = result.k
            t = k * tick
            if result.code != seg.CONTINUE:
                status, message = _ending(result, ego, observation, sync[seg.S_SUMO_RESIDUAL], config)
                break
            session.place_ego(ego.x[X], ego.x[Y], ego.x[PSI])
            observation = session.step(ego.vx)
            if time.perf_counter() - started > config.limits.wall_time:
                status, message = Status.TIMEOUT, f"wall-clock limit {config.limits.wall_time} s reached at t = {t:.2f} s"
                break
    except BadCommand as error:  # the controller's output, not the user's input: the run's status
        status, message = error.status, str(error)
    except EvaluatorError as error:
        if raise_user_errors:
            raise
        status, message, trace = Status.ERROR, str(error), traceback.format_exc()
    except Exception as error:  # a bug: the run fails, the campaign goes on
        status, message, trace = Status.ERROR, f"{type(error).__name__}: {error}", traceback.format_exc()
    finally:
        if session is not None:
            session.close()
    if ego is not None:
        # One copy into column-major values that the frame keeps (pandas copies an array it is
        # given unless told not to: a concatenation and that copy cost twice as much).
        rows, width = ego.rows, ego.log.shape[1]
        values = np.empty((width + len(COSIM_COLUMNS), rows))
        values[:width], values[width:] = ego.log[:rows].T, cosim_log[:rows].T
        frame = pd.DataFrame(values.T, columns=list(ego.columns + COSIM_COLUMNS), copy=False)
    else:
        frame = pd.DataFrame()
    return RunResult(status, message, frame, time.perf_counter() - started, t, trace)


def _ending(result, ego: EgoVehicle, observation, sumo_residual: float, config: RunConfig) -> tuple[str, str]:
    """Status and message of a run that :meth:`EgoVehicle.run_ticks` stopped (``observation``
    and ``sumo_residual`` [m] of the last SUMO step)."""
    code, tick = result.code, min(config.control_dt, config.sumo_dt)
    t = result.k * tick
    row = ego.row(ego.rows - 1)
    limits = config.limits
    if code == seg.DURATION:
        return Status.OK, "duration reached"
    if code == seg.END_OF_ROUTE:
        return Status.OK, "end of route"
    if code == seg.DIVERGED:
        return Status.DIVERGED, f"non-finite state at t = {t + tick:.2f} s"
    if code == seg.BAD_STEER:
        return Status.DIVERGED, f"controller {config.controller!r} returned steer {result.steer!r} at t = {t:.2f} s"
    if code == seg.COLLISION:
        return Status.COLLISION, f"collision with {observation.collision_with} at t = {t:.2f} s"
    if code == seg.LEFT_ROAD:
        return Status.LEFT_ROAD, f"the ego is on no lane at t = {t:.2f} s (s = {row['s']:.1f} m)"
    if code == seg.LATERAL_LIMIT:
        return Status.DIVERGED, f"|lateral error| {abs(row['lateral_error']):.2f} m > {limits.max_lateral_error} m at t = {t:.2f} s"
    if code == seg.HEADING_LIMIT:
        return Status.DIVERGED, f"|heading error| {abs(row['heading_error']):.2f} rad > {limits.max_heading_error:.2f} rad at t = {t:.2f} s"
    return Status.DESYNC, f"SUMO's ego is {sumo_residual:.3f} m from the plant's at t = {t:.2f} s"


@njit(cache=True)
def sync_columns(plant: np.ndarray, ego: np.ndarray, cg_to_front: float, sumo_x: float, sumo_y: float,
                 sumo_speed: float, gap_leader: float, leader_speed: float, gap_follower: float, collision: bool,
                 on_lane: bool, columns: np.ndarray, sync: np.ndarray, samples: np.ndarray, spacing: float,
                 window: int, lanes: np.ndarray, body: np.ndarray, path_s: np.ndarray,
                 path_route_s: np.ndarray) -> None:
    """Residuals, gaps and flags of the last SUMO step into ``columns`` (the COSIM_COLUMNS of
    the next log rows) and what the next ticks need of them into ``sync`` (indices
    ``evaluator.segment.S_*``), from the plant state ``plant``, the ego's scalar state ``ego``
    (``evaluator.segment.E_*``), the front bumper ``cg_to_front`` [m] ahead of the centre of
    gravity, SUMO's ego (front bumper ``sumo_x``, ``sumo_y`` [m], ``sumo_speed`` [m/s], on a
    lane or not) and its leader and follower (:class:`evaluator.cosim.session.EgoObservation`);
    the lane-departure flag of the pose placed in SUMO from the last arguments
    (:meth:`evaluator.road.lane_departure.LaneDeparture.pose_arguments`)."""
    departure = departure_of_pose(samples, spacing, window, lanes, body, plant, path_s, path_route_s, ego[seg.E_S])
    vx = ego[seg.E_VX]
    xf, yf = cg_to_front_bumper(plant[X], plant[Y], plant[PSI], cg_to_front)
    closing = vx - leader_speed
    columns[GAP_LEADER], columns[GAP_FOLLOWER] = gap_leader, gap_follower
    columns[TTC] = gap_leader / closing if closing > 0 else math.inf
    columns[SUMO_RESIDUAL] = math.hypot(sumo_x - xf, sumo_y - yf)
    columns[SUMO_SPEED_RESIDUAL] = sumo_speed - vx
    columns[LANE_DEPARTURE] = 1.0 if departure else 0.0
    columns[COLLISION] = 1.0 if collision else 0.0
    sync[seg.S_GAP_LEADER], sync[seg.S_LEADER_SPEED] = gap_leader, leader_speed
    sync[seg.S_COLLISION], sync[seg.S_ON_LANE] = columns[COLLISION], 1.0 if on_lane else 0.0
    sync[seg.S_SUMO_RESIDUAL] = columns[SUMO_RESIDUAL]
