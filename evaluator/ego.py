"""The ego vehicle: plant, steering actuator, sensors and controller, stepped by a loop.

Both the SUMO-free runner (:mod:`evaluator.standalone`) and the co-simulation
(:mod:`evaluator.cosim`) drive the same object: :meth:`EgoVehicle.run_ticks` runs the ticks
up to the next SUMO sync (or to the end) and logs one row per control step into a
preallocated array (:mod:`evaluator.segment`). A built-in controller on a sampled path
(:class:`evaluator.road.reference_path.PolylinePath`) runs in one compiled call; any other
controller (plug-ins, controllers with preview) runs in one compiled call per control step,
with one call of the controller's ``step`` from Python in between; on a path that is not
sampled the same compiled functions are called one by one from Python.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from controllers.base import BadCommand, Controller, ControllerModel, Measurement, PathReference, command_problem
from controllers.compiled import compiled_law
from controllers.feedforward import steady_state_sideslip, steady_state_steer
from evaluator import segment as seg
from evaluator.road.path import ReferencePath
from evaluator.road.preview import preview, resolve_distances
from evaluator.road.reference_path import PolylinePath
from evaluator.sensing.estimation import CONSTANTS_SIZE, COVARIANCE_SIZE, X_SIZE
from evaluator.sensing.sensors import Sensors
from evaluator.speed import IDMParams, SpeedFollower
from evaluator.trajectory import BASE_COLUMNS
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import VehicleParams
from evaluator.validation import whole_ratio
from evaluator.vehicle.plants import PSI, R, VY, X, Y, lateral_acceleration, pack_params, plant_model_code

INITIAL_LOG_ROWS = 4096
"""Rows of a log whose length is not known in advance; it doubles when full."""


@dataclass(frozen=True)
class InitialCondition:
    """Start of a run: arc length ``s`` [m], ``lateral_offset`` [m] (left positive) and
    ``heading_error`` [rad] of the centre of gravity; ``steady_state`` starts the lateral
    motion at the design model's equilibrium (6)-(7) for the local curvature instead of at
    rest: sideslip beta*, yaw rate vx rho, wheel angle delta*, and the body turned by -beta*
    so that the velocity is tangent to the path (``heading_error`` is added to that)."""

    s: float = 0.0
    lateral_offset: float = 0.0
    heading_error: float = 0.0
    steady_state: bool = False


@dataclass
class SyncState:
    """What the last SUMO sync said, held until the next: ``collision``, ``on_lane``,
    ``sumo_residual`` [m], ``gap_leader`` [m] (nan: none) and ``leader_speed`` [m/s]. The
    default is a run without SUMO."""

    collision: bool = False
    on_lane: bool = True
    sumo_residual: float = 0.0
    gap_leader: float = math.nan
    leader_speed: float = math.nan


@dataclass(frozen=True)
class Limits:
    """What ends a run: ``max_lateral_error`` [m], ``max_heading_error`` [rad],
    ``desync_threshold`` [m], ``end_s`` [m] (the end of the route); inf: no limit."""

    max_lateral_error: float = math.inf
    max_heading_error: float = math.inf
    desync_threshold: float = math.inf
    end_s: float = math.inf


def sync_vector(limits: Limits) -> np.ndarray:
    """The packed sync of :meth:`EgoVehicle.run_synced` (indices ``evaluator.segment.S_*``)
    with the ``limits`` and a sync without SUMO (no collision, on a lane, no leader)."""
    values = np.empty(seg.S_SIZE)
    values[seg.S_GAP_LEADER:seg.S_SUMO_RESIDUAL + 1] = (math.nan, math.nan, 0.0, 1.0, 0.0)
    values[seg.S_MAX_LATERAL_ERROR:] = (limits.max_lateral_error, limits.max_heading_error,
                                        limits.desync_threshold, limits.end_s)
    return values


@dataclass
class TickResult:
    """How :meth:`EgoVehicle.run_ticks` ended: ``code`` (one of the ``evaluator.segment``
    end codes), the tick ``k`` it happened at (or the next tick), and for BAD_STEER the
    ``steer`` value."""

    code: int
    k: int
    steer: float = field(default=math.nan)


class EgoVehicle:
    """The ego's true motion and its control loop at ``control_dt`` [s] (plant sub-steps of
    ``plant_dt`` [s]). ``friction`` gives the road friction (a
    :class:`evaluator.scenario.scenario.FrictionProfile` or anything with its ``arrays`` and
    ``default``); ``log_rows`` the number of control steps to preallocate (None: grow);
    ``traffic_aware``: the IDM behind the SUMO leader also caps the acceleration;
    ``compiled`` False runs a built-in controller from Python too (the two paths give the
    same numbers); ``controller_name`` names the controller in the message of a bad command.
    A controller that declares ``preview_distances`` gets ``reference.preview``
    (:mod:`evaluator.road.preview`); a command that is not a real number ends the run
    (:class:`controllers.base.BadCommand`)."""

    def __init__(self, *, vehicle: VehicleParams, plant_model: str, actuator: ActuatorParams,
                 controller: Controller, sensors: Sensors, path: ReferencePath, friction,
                 speed: SpeedFollower, plant_dt: float, control_dt: float,
                 initial: InitialCondition = InitialCondition(), log_rows: int | None = None,
                 traffic_aware: bool = False, compiled: bool = True, controller_name: str | None = None) -> None:
        self.vehicle = vehicle
        self.model = plant_model_code(plant_model)
        self.actuator = actuator
        self.controller = controller
        self.controller_name = controller_name or type(controller).__name__
        self._preview_distances = getattr(controller, "preview_distances", None)
        if self._preview_distances is not None and not callable(self._preview_distances):
            self._preview_distances = resolve_distances(self.controller_name, self._preview_distances, 0.0)
        self.sensors = sensors
        self.path = path
        self.friction = friction
        self.speed = speed
        self.plant_dt = plant_dt
        self.control_dt = control_dt
        self.traffic_aware = traffic_aware
        self._p = pack_params(vehicle)
        self._actuator = np.array([actuator.time_constant, actuator.rate_max, actuator.angle_max])
        self._idm = np.array([IDMParams().min_gap, IDMParams().time_headway, IDMParams().exponent])
        self._friction_zones = np.array(friction.arrays).reshape(3, -1)
        self._friction_default = float(friction.default)
        self._diagnostic_names = tuple(controller.diagnostic_names)
        self.columns = BASE_COLUMNS + tuple(f"ctrl_{name}" for name in self._diagnostic_names)
        law = compiled_law(controller) if compiled else None
        self._law = law if isinstance(path, PolylinePath) else None
        self._no_law = np.zeros(0)
        self._steps: dict[float, tuple[int, int]] = {}
        self._arguments: dict[float, tuple] = {}
        self._path = np.array(path.samples + (path.heading_rate,)) if isinstance(path, PolylinePath) else None
        self._speed_table = np.array([speed.breakpoints, speed.speeds])

        self.x = np.zeros(5)
        self.state = np.zeros(seg.EGO_SIZE)
        x0, y0, heading = path.pose_at(initial.s, initial.lateral_offset)
        vx = speed.initial_speed(initial.s)
        self.x[X], self.x[Y], self.x[PSI] = x0, y0, heading + initial.heading_error
        delta = 0.0
        mu = friction.friction_at(initial.s)
        if initial.steady_state:
            truth_model = ControllerModel(vehicle, mu)
            rho = path.curvature_at(initial.s)
            beta = steady_state_sideslip(truth_model, vx, rho)
            self.x[VY] = vx * math.tan(beta)
            self.x[PSI] -= beta  # the velocity, not the body, is tangent to the path
            self.x[R] = vx * rho
            delta = steady_state_steer(truth_model, vx, rho)
        s = self.state
        s[seg.E_VX], s[seg.E_S], s[seg.E_MU], s[seg.E_DELTA], s[seg.E_DELTA_CMD] = vx, initial.s, mu, delta, delta
        s[seg.E_AY] = lateral_acceleration(self.model, self.x, delta, vx, 0.0, mu, self._p)
        controller.reset()
        sensors.reset()
        estimator = sensors.estimator
        if estimator is not None:
            self._kalman = (estimator.constants, estimator.x, estimator.P, estimator.started)
        else:
            self._kalman = (np.zeros(CONSTANTS_SIZE), np.zeros(X_SIZE), np.zeros(COVARIANCE_SIZE),
                            np.zeros(1, dtype=np.bool_))
        self._diag = np.zeros(len(self._diagnostic_names))
        rows = log_rows if log_rows is not None else INITIAL_LOG_ROWS
        self.log = np.full((rows, len(self.columns)), np.nan)
        self._draws = sensors.draw(rows)
        self.rows = 0
        """Control steps logged so far."""

    # The scalar state, named.
    vx = property(lambda self: float(self.state[seg.E_VX]), doc="Longitudinal speed [m/s].")
    s = property(lambda self: float(self.state[seg.E_S]), doc="Arc length at the last control step [m].")

    @property
    def compiled(self) -> bool:
        """Whether the ticks run in one compiled call (a built-in controller on a sampled path)."""
        return self._law is not None

    def _steps_of(self, tick: float) -> tuple[int, int]:
        """Ticks per control step and plant steps per tick."""
        steps = self._steps.get(tick)
        if steps is None:
            steps = self._steps[tick] = (whole_ratio(self.control_dt, tick, "controller step / SUMO step"),
                                         whole_ratio(tick, self.plant_dt, "integration interval / plant step"))
        return steps

    def _settings(self, tick: float) -> tuple[np.ndarray, np.ndarray]:
        """The packed settings of :func:`evaluator.segment.run_ticks` for ``tick`` [s]."""
        control_every, substeps = self._steps_of(tick)
        path, speed, profile, sensors = self.path, self.speed, self.speed.profile, self.sensors
        ints = np.zeros(seg.I_TRAFFIC_AWARE + 1, dtype=np.int64)
        ints[[seg.I_CONTROL_EVERY, seg.I_SUBSTEPS, seg.I_MODEL, seg.I_WINDOW, seg.I_MODE, seg.I_DELAY, seg.I_LAW,
              seg.I_KIND, seg.I_TRAFFIC_AWARE]] = (control_every, substeps, self.model, path.walk_window,
                                                   sensors.mode_code, sensors.delay_steps,
                                                   -1 if self._law is None else self._law, speed.kind,
                                                   self.traffic_aware)
        floats = np.zeros(seg.F_SIZE)
        floats[:seg.F_IDM] = (tick, self.control_dt, self.plant_dt, path.spacing, 1.0 / path.spacing,
                              self._friction_default, speed.constant, profile.max_acceleration,
                              profile.max_deceleration, *self._actuator)
        floats[seg.F_IDM:] = self._idm
        return ints, floats

    def _grow_log(self) -> None:
        rows = len(self.log)
        self.log = np.concatenate((self.log, np.full((rows, self.log.shape[1]), np.nan)))
        self._draws = np.concatenate((self._draws, self.sensors.draw(rows)))
        self._arguments.clear()

    def run_ticks(self, k0: int, n: int, tick: float, last_tick: int | None = None,
                  limits: Limits = Limits(), sync: SyncState = SyncState()) -> TickResult:
        """Run ticks ``k0 .. k0 + n - 1`` of ``tick`` [s] (a control step every
        ``control_dt``); ``last_tick`` is the tick at which the duration is reached."""
        values = sync_vector(limits)
        values[seg.S_GAP_LEADER:seg.S_SUMO_RESIDUAL + 1] = (sync.gap_leader, sync.leader_speed, sync.collision,
                                                            sync.on_lane, sync.sumo_residual)
        return self.run_synced(k0, n, tick, last_tick, values)

    def run_synced(self, k0: int, n: int, tick: float, last_tick: int | None, values: np.ndarray) -> TickResult:
        """:meth:`run_ticks` with the last SUMO sync and the limits packed in ``values``
        (:func:`sync_vector`, indices ``evaluator.segment.S_*``), as the co-simulation loop
        keeps them between syncs."""
        control_every, substeps = self._steps_of(tick)
        while True:
            if self._path is not None:
                result = self._run_sampled(k0, n, -1 if last_tick is None else last_tick, tick, values)
            else:
                result = self._run_python(k0, n, control_every, last_tick, tick, substeps, values)
            if result.code != seg.LOG_FULL:
                break
            self._grow_log()
            n -= result.k - k0
            k0 = result.k
        if result.code == seg.BAD_STEER:
            result.steer = float(self.log[result.k // control_every, seg.C_STEER_CMD])
        last_control = (min(result.k, k0 + n - 1)) // control_every
        self.rows = max(self.rows, last_control + 1)
        return result

    def _run_sampled(self, k0: int, n: int, last_tick: int, tick: float, values: np.ndarray) -> TickResult:
        """The ticks in :func:`evaluator.segment.run_ticks`: in one call for a built-in law,
        else one call per control step with the controller called from Python in between."""
        arguments = self._arguments.get(tick) or self._pack_arguments(tick)
        control_every = self._steps[tick][0]
        end, given, steer = k0 + n, False, math.nan
        while True:
            code, k = seg.run_ticks(k0, end - k0, last_tick, values, given, steer, *arguments)
            if code != seg.NEED_COMMAND:
                return TickResult(code, k)
            j = k // control_every
            row = self.log[j]
            steer = self._control(j, k * tick, row, float(row[seg.C_RHO]))
            k0, given = k, True

    def _pack_arguments(self, tick: float) -> tuple:
        """The arguments of :func:`evaluator.segment.run_ticks` after the command for ``tick``
        [s]: the same arrays for the whole run until the log grows (:meth:`_grow_log`), packed
        once because each attribute read costs time at every SUMO sync."""
        ints, floats = self._settings(tick)
        controller = self.controller
        law = (controller.law_gains, controller.law_model, controller.law_state) if self._law is not None else \
            (self._no_law, self._no_law, self._no_law)
        arguments = self._arguments[tick] = (ints, floats, self.x, self.state, self._p, self._path,
                                             self._friction_zones, self._speed_table, self.sensors.noise_vector,
                                             self._draws, *self._kalman, *law, self._diag, self.log)
        return arguments

    def _control(self, j: int, t: float, row: np.ndarray, rho: float) -> float:
        """Call the controller from Python at control step ``j`` (time ``t`` [s]) on what the
        log ``row`` holds, with the curvature ``rho`` [1/m] at the foot point; log its call
        time and diagnostics and return its steer [rad]. Raises BadCommand."""
        yaw_rate, beta, lateral_error, rate, heading_error = row[seg.C_MEAS_YAW_RATE:seg.C_MEAS_PSI_E + 1].tolist()
        measurement = Measurement(t, float(self.state[seg.E_MEAS_VX]), yaw_rate, beta, lateral_error, rate,
                                  heading_error)
        s = float(row[seg.C_S])
        if self._preview_distances is not None:
            reference = PathReference(s, rho, self._preview(t, s, measurement))
        else:
            reference = PathReference(s, rho)
        started = time.perf_counter()
        result = self.controller.step(measurement, reference, self.control_dt)
        row[seg.C_CONTROLLER_TIME] = time.perf_counter() - started
        steer = getattr(result, "steer", None)
        if not (isinstance(steer, float) and math.isfinite(steer)):
            problem = command_problem(self.controller_name, result, t)
            if problem is not None:
                self.rows = max(self.rows, j)  # the steps before this one are complete
                raise BadCommand(*problem)
        diagnostics = result.diagnostics
        for i, name in enumerate(self._diagnostic_names):
            row[seg.C_DIAGNOSTICS + i] = diagnostics[name]
        return float(steer)

    def _run_python(self, k0, n, control_every, last_tick, tick, substeps, values) -> TickResult:
        """The loop of :func:`evaluator.segment.run_ticks` from Python, for a path that is not
        sampled (:meth:`evaluator.road.path.ReferencePath.project`)."""
        speed, profile, log, state = self.speed, self.speed.profile, self.log, self.state
        sensors, kalman = self.sensors, self._kalman
        gap_leader, leader_speed, collision, on_lane, sumo_residual, *limit_values = values.tolist()
        for k in range(k0, k0 + n):
            t = k * tick
            if k % control_every == 0:
                j = k // control_every
                if j >= len(log):
                    return TickResult(seg.LOG_FULL, k)
                point = self.path.project(self.x[X], self.x[Y], self.x[PSI], state[seg.E_S])
                # An analytic path: its curvature is its heading rate.
                seg.observe(j, t, self.x, state, point.s, point.lateral_error, point.heading_error, point.curvature,
                            point.curvature, self.friction.friction_at(point.s), sensors.mode_code, sensors.delay_steps,
                            control_every * substeps, self.plant_dt, *self._actuator, sensors.noise_vector,
                            self._draws, *kalman, log)
                steer = self._control(j, t, log[j], point.curvature)
                seg.command(j, steer, state, log)
                if not math.isfinite(steer):
                    return TickResult(seg.BAD_STEER, k)
                code = seg.check(j, log, collision != 0.0, on_lane != 0.0, sumo_residual, *limit_values)
                if code != seg.CONTINUE:
                    return TickResult(code, k)
            if last_tick is not None and k >= last_tick:
                return TickResult(seg.DURATION, k)
            if not seg.advance_tick(t, tick, substeps, self.plant_dt, self.x, state, self.model, self._p,
                                    *self._actuator, speed.kind, speed.breakpoints, speed.speeds, speed.constant,
                                    profile.max_acceleration, profile.max_deceleration, self.traffic_aware,
                                    gap_leader, leader_speed, self._idm):
                return TickResult(seg.DIVERGED, k)
        return TickResult(seg.CONTINUE, k0 + n)

    def _preview(self, t: float, s: float, measurement: Measurement):
        """The preview at foot point ``s`` [m] from the sensed lateral and heading errors."""
        distances = self._preview_distances
        if callable(distances):
            distances = resolve_distances(self.controller_name, distances, measurement.vx)
        return preview(self.path, s, measurement.lateral_error, measurement.heading_error, distances,
                       lambda s_ahead: self.speed.target(t, s_ahead))

    def row(self, j: int) -> dict[str, float]:
        """Logged control step ``j`` as a mapping from column name to value."""
        return dict(zip(self.columns, self.log[j].tolist()))
