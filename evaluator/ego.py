"""The ego vehicle: plant, steering actuator, sensors and controller, stepped by a loop.

Both the SUMO-free runner (:mod:`evaluator.standalone`) and the co-simulation
(:mod:`evaluator.cosim`) drive the same object: each controller step calls
:meth:`EgoVehicle.sense_and_control` (project the pose on the path, measure, compute the
command, return the log row), then :meth:`EgoVehicle.advance` (speed follower and plant
sub-steps).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from controllers.base import Controller, ControllerModel, Measurement, PathReference
from controllers.feedforward import steady_state_sideslip, steady_state_steer
from evaluator.longitudinal import friction_limited_acceleration
from evaluator.road.path import ReferencePath, lateral_error_rate
from evaluator.sensing.sensors import Sensors
from evaluator.speed import SpeedFollower
from evaluator.trajectory import BASE_COLUMNS
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.integrators import advance
from evaluator.vehicle.params import GRAVITY, VehicleParams
from evaluator.validation import whole_ratio
from evaluator.vehicle.plants import PSI, R, VY, X, Y, lateral_acceleration, pack_params, plant_model_code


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


class EgoVehicle:
    """The ego's true motion and its control loop at ``control_dt`` [s] (plant sub-steps of
    ``plant_dt`` [s]). ``friction(s)`` gives the road friction at arc length ``s``."""

    def __init__(self, *, vehicle: VehicleParams, plant_model: str, actuator: ActuatorParams,
                 controller: Controller, sensors: Sensors, path: ReferencePath,
                 friction: Callable[[float], float], speed: SpeedFollower, plant_dt: float,
                 control_dt: float, initial: InitialCondition = InitialCondition()) -> None:
        self.vehicle = vehicle
        self.model = plant_model_code(plant_model)
        self.actuator = actuator
        self.controller = controller
        self.sensors = sensors
        self.path = path
        self.friction = friction
        self.speed = speed
        self.plant_dt = plant_dt
        self.control_dt = control_dt
        self._substeps = {control_dt: whole_ratio(control_dt, plant_dt, "controller step / plant step")}
        self._p = pack_params(vehicle)
        self._diagnostic_columns = tuple(f"ctrl_{name}" for name in controller.diagnostic_names)
        self.columns = BASE_COLUMNS + self._diagnostic_columns

        x0, y0, heading = path.pose_at(initial.s, initial.lateral_offset)
        self.vx = speed.initial_speed(initial.s)
        self.ax = 0.0
        self.x = np.zeros(5)
        self.x[X], self.x[Y], self.x[PSI] = x0, y0, heading + initial.heading_error
        self.delta = 0.0
        self.s = initial.s
        if initial.steady_state:
            truth_model = ControllerModel(vehicle, friction(initial.s))
            rho = path.curvature_at(initial.s)
            beta = steady_state_sideslip(truth_model, self.vx, rho)
            self.x[VY] = self.vx * math.tan(beta)
            self.x[PSI] -= beta  # the velocity, not the body, is tangent to the path
            self.x[R] = self.vx * rho
            self.delta = steady_state_steer(truth_model, self.vx, rho)
        self.delta_cmd = self.delta
        self.mu = friction(initial.s)
        self.ay = lateral_acceleration(self.model, self.x, self.delta, self.vx, 0.0, self.mu, self._p)
        controller.reset()
        sensors.reset()

    def sense_and_control(self, t: float) -> dict[str, float]:
        """Measure at time ``t`` [s], compute the next command and return the log row."""
        x, y, yaw, vy, r = self.x.tolist()
        point = self.path.project(x, y, yaw, self.s)
        self.s = point.s
        self.mu = self.friction(point.s)
        vx = self.vx
        beta = math.atan2(vy, vx)
        e_dot = lateral_error_rate(vx, vy, point.heading_error)
        truth = Measurement(t, vx, r, beta, point.lateral_error, e_dot, point.heading_error)
        meas = self.sensors.measure(truth, self.delta, point.curvature)
        started = time.perf_counter()
        command = self.controller.step(meas, PathReference(point.s, point.curvature), self.control_dt)
        controller_time = time.perf_counter() - started
        row = {
            "t": t, "x": x, "y": y, "yaw": yaw, "vx": vx, "vy": vy, "ax": self.ax,
            "yaw_rate": r, "beta": beta,
            "ay": self.ay,
            "s": point.s, "lateral_error": point.lateral_error, "lateral_error_rate": e_dot,
            "heading_error": point.heading_error, "curvature_ref": point.curvature,
            "yaw_rate_ref": vx * point.curvature, "steer_cmd": command.steer, "steer": self.delta,
            "mu": self.mu, "meas_yaw_rate": meas.yaw_rate, "meas_beta": meas.beta,
            "meas_lateral_error": meas.lateral_error, "meas_lateral_error_rate": meas.lateral_error_rate,
            "meas_heading_error": meas.heading_error, "controller_time": controller_time,
        }
        for column, name in zip(self._diagnostic_columns, self.controller.diagnostic_names):
            row[column] = command.diagnostics[name]
        self.delta_cmd = command.steer
        return row

    def advance(self, t: float, duration: float, max_ax: float = math.inf) -> None:
        """Move the true motion from ``t`` by ``duration`` [s] (a whole number of plant steps)
        with the held command, the speed follower setting the acceleration, capped at
        ``max_ax`` [m/s^2] (a traffic-aware limit) and then to the friction circle left by
        the lateral acceleration (:func:`friction_limited_acceleration`); the speed never
        drops below zero."""
        n = self._substeps.get(duration)
        if n is None:
            n = self._substeps[duration] = whole_ratio(duration, self.plant_dt, "integration interval / plant step")
        ax = self.speed.acceleration(t, self.s, self.vx, duration)
        ax = friction_limited_acceleration(min(ax, max_ax), self.ay, self.mu, GRAVITY)
        self.ax = max(ax, -self.vx / duration)
        vx_next = self.vx + self.ax * duration
        a = self.actuator
        self.delta, self.ay = advance(self.model, self.x, self.delta, self.delta_cmd, self.vx, self.ax, self.mu,
                                      self._p, a.time_constant, a.rate_max, a.angle_max, self.plant_dt, n)
        self.vx = vx_next

    @property
    def diverged(self) -> bool:
        """True when the state is no longer finite (the integrator then returns a nan angle)."""
        return not math.isfinite(self.delta)
