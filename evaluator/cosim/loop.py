"""The co-simulation loop: the ego's dynamics stepped in sync with SUMO.

Each tick of ``min(control_dt, sumo_dt)``: (at a control step) sense -> control -> log, then
actuate and integrate the plant sub-steps, then (at a SUMO step) place the ego in SUMO, step
SUMO and read back the ego and its neighbours. The plant integrates in the global frame; the
reference path only produces what the controller sees. A log row at time ``t`` holds the
plant at ``t`` and what SUMO reported after its last step, which placed the ego at ``t``.

A run always ends with a status and the time series so far:
``ok`` (end of route or duration), ``diverged`` (|lateral error| or |heading error| over the
limits, or a non-finite state), ``left_road`` (SUMO maps the ego onto no lane), ``collision``,
``desync`` (SUMO's ego position differs from the plant's by more than the threshold),
``timeout`` (wall-clock limit), ``error`` (an exception: a bug or broken input).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from evaluator import defaults
from evaluator.cosim.frames import cg_to_front_bumper
from evaluator.cosim.session import SumoSession
from evaluator.ego import EgoVehicle, InitialCondition
from evaluator.errors import EvaluatorError
from evaluator.road.lane_departure import LaneDeparture
from evaluator.run_setup import ControlSetup
from evaluator.speed import SpeedProfile, idm_acceleration
from evaluator.trajectory import TrajectoryRecorder
from evaluator.validation import require_finite, require_friction, require_positive, whole_ratio
from evaluator.vehicle.params import VehicleParams
from evaluator.vehicle.plants import PSI, X, Y

STATUSES = ("ok", "diverged", "left_road", "collision", "desync", "timeout", "error")
COSIM_COLUMNS = ("gap_leader", "gap_follower", "ttc", "sumo_residual", "sumo_speed_residual",
                 "lane_departure", "collision")
"""Units: gap_leader, gap_follower [m] bumper to bumper (nan: none within 250 m); ttc [s] time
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
    """status (one of STATUSES), message, the time series, wall time [s], simulated time [s]."""

    status: str
    message: str
    timeseries: pd.DataFrame
    wall_time: float
    sim_time: float


def run_cosim(config: RunConfig, raise_user_errors: bool = False) -> RunResult:
    """Run one co-simulation. A run that fails ends with status ``error`` and its message;
    with ``raise_user_errors`` an :class:`EvaluatorError` (bad input, SUMO not starting, a
    route the ego cannot be placed on) propagates instead, for the command line."""
    started = time.perf_counter()
    recorder: TrajectoryRecorder | None = None
    session: SumoSession | None = None
    status, message, t = "ok", "", 0.0
    try:
        scenario = config.scenario
        tick = min(config.control_dt, config.sumo_dt)
        control_every = whole_ratio(config.control_dt, tick, "controller step / SUMO step")
        sumo_every = whole_ratio(config.sumo_dt, tick, "SUMO step / controller step")
        whole_ratio(tick, config.plant_dt, "SUMO or controller step / plant step")
        path = scenario.reference_path()
        start_s = scenario.start_s()
        mu_override = config.mu
        friction = (lambda s: mu_override) if mu_override is not None else scenario.friction_profile().friction_at
        speed = config.speed or scenario.speed()
        follower = speed.follower(path)
        ego = config.ego(path=path, friction=friction, speed=follower,
                         initial=InitialCondition(s=start_s, lateral_offset=config.initial_lateral_offset,
                                                  heading_error=config.initial_heading_error),
                         mu=defaults.ROAD_MU if mu_override is None else mu_override)
        recorder = TrajectoryRecorder(ego.columns + COSIM_COLUMNS)
        duration = config.duration if config.duration is not None else scenario.end.duration
        end_s = path.length - config.vehicle.cg_to_front_bumper - 1.0 if scenario.end.route_end or duration is None else math.inf
        n_ticks = whole_ratio(duration, tick, "duration / step") if duration is not None else None

        session = SumoSession(scenario.net_file, scenario.route_files, seed=config.seed,
                              step_length=config.sumo_dt, extra_options=scenario.sumo_options,
                              fcd_file=config.fcd_file)
        session.start()
        session.add_ego(scenario.route, scenario.start_lane, scenario.start_position + config.vehicle.cg_to_front_bumper,
                        config.vehicle, ego.vx)
        departure = LaneDeparture(scenario.route_geometry(), scenario.lane_path(), config.vehicle)
        session.place_ego(ego.x[X], ego.x[Y], ego.x[PSI])
        observation = session.step(ego.vx)
        sync = _sync_columns(observation, ego, config.vehicle, departure.of(ego, path))
        k = 0
        while True:
            t = k * tick
            if k % control_every == 0:
                row = ego.sense_and_control(t)
                row.update(sync)
                recorder.append(row)
                status, message = _check(row, observation, config.limits)
                if status != "ok":
                    break
                if row["s"] >= end_s:
                    message = "end of route"
                    break
            if n_ticks is not None and k >= n_ticks:
                message = "duration reached"
                break
            max_ax = math.inf
            if config.traffic_aware and not math.isnan(observation.gap_leader):
                max_ax = idm_acceleration(ego.vx, follower.target(t, ego.s), observation.gap_leader,
                                          observation.leader_speed, speed.max_acceleration, speed.max_deceleration)
            ego.advance(t, tick, max_ax)
            if ego.diverged:
                status, message = "diverged", f"non-finite state at t = {t + tick:.2f} s"
                break
            k += 1
            if k % sumo_every == 0:
                session.place_ego(ego.x[X], ego.x[Y], ego.x[PSI])
                observation = session.step(ego.vx)
                sync = _sync_columns(observation, ego, config.vehicle, departure.of(ego, path))
            if k % 1000 == 0 and time.perf_counter() - started > config.limits.wall_time:
                status, message = "timeout", f"wall-clock limit {config.limits.wall_time} s reached at t = {k * tick:.2f} s"
                break
    except EvaluatorError as error:
        if raise_user_errors:
            raise
        status, message = "error", str(error)
    except Exception as error:  # a bug: the run fails, the campaign goes on
        status, message = "error", f"{type(error).__name__}: {error}"
    finally:
        if session is not None:
            session.close()
    frame = recorder.to_frame() if recorder is not None else pd.DataFrame()
    return RunResult(status, message, frame, time.perf_counter() - started, t)


def _sync_columns(observation, ego: EgoVehicle, vehicle: VehicleParams, departure: bool) -> dict[str, float]:
    """Residuals, gaps and flags of the last SUMO step for the next log row (``departure``:
    the lane-departure flag of the pose placed in SUMO)."""
    xf, yf = cg_to_front_bumper(ego.x[X], ego.x[Y], ego.x[PSI], vehicle.cg_to_front_bumper)
    closing = ego.vx - observation.leader_speed
    ttc = observation.gap_leader / closing if closing > 0 else math.inf
    return {
        "gap_leader": observation.gap_leader, "gap_follower": observation.gap_follower, "ttc": ttc,
        "sumo_residual": math.hypot(observation.x - xf, observation.y - yf),
        "sumo_speed_residual": observation.speed - ego.vx,
        "lane_departure": float(departure), "collision": float(observation.collision),
    }


def _check(row: dict[str, float], observation, limits: RunLimits) -> tuple[str, str]:
    t = row["t"]
    if row["collision"]:
        return "collision", f"collision with {observation.collision_with} at t = {t:.2f} s"
    if not observation.lane_id:
        return "left_road", f"the ego is on no lane at t = {t:.2f} s (s = {row['s']:.1f} m)"
    if abs(row["lateral_error"]) > limits.max_lateral_error:
        return "diverged", f"|lateral error| {abs(row['lateral_error']):.2f} m > {limits.max_lateral_error} m at t = {t:.2f} s"
    if abs(row["heading_error"]) > limits.max_heading_error:
        return "diverged", f"|heading error| {abs(row['heading_error']):.2f} rad > {limits.max_heading_error:.2f} rad at t = {t:.2f} s"
    if row["sumo_residual"] > limits.desync_threshold:
        return "desync", f"SUMO's ego is {row['sumo_residual']:.3f} m from the plant's at t = {t:.2f} s"
    return "ok", ""
