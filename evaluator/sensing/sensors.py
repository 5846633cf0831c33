"""Sensors: what the controller is given, from the true motion.

Three modes (the same measurements for every controller, Tagne Section VI):

- ``ideal``: the true signals.
- ``noisy``: seeded Gaussian noise and a constant bias on yaw rate, lateral error, heading
  error and speed, and a measurement delay; sideslip and lateral-error rate come from an ideal
  estimator (true values, delayed like the sensors).
- ``estimated``: the noisy sensors, with sideslip and lateral-error rate from the Kalman filter
  of :mod:`evaluator.sensing.estimation` (the paper estimates these two; the filter is ours).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, fields

import numpy as np

from controllers.base import ControllerModel, Measurement
from evaluator.errors import ConfigError
from evaluator.sensing.modes import SENSING_MODES
from evaluator.validation import require_finite, require_non_negative, whole_ratio
from evaluator.sensing.estimation import KalmanParams, SideslipKalmanFilter
from evaluator.sensing.noise import noisy_value
from evaluator.sensing.steering import wheel_angles_since
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.model_codes import FILTER_TYRES, plant_model_code



@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations and biases of the measured channels, and the delay [s].

    Defaults are those of a production yaw-rate sensor and a camera lane detection of the
    order quoted for lane-keeping studies: yaw rate 0.005 rad/s, lateral error 0.02 m, heading
    0.005 rad, speed 0.05 m/s, no bias, a 20 ms delay.
    """

    yaw_rate_std: float = 0.005
    lateral_error_std: float = 0.02
    heading_error_std: float = 0.005
    speed_std: float = 0.05
    yaw_rate_bias: float = 0.0
    lateral_error_bias: float = 0.0
    heading_error_bias: float = 0.0
    speed_bias: float = 0.0
    delay: float = 0.02

    def __post_init__(self) -> None:
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        require_finite("sensor noise", **values)
        require_non_negative("sensor noise", **{name: value for name, value in values.items()
                                                 if name.endswith("_std") or name == "delay"})


class Sensors:
    """Turns true signals into a :class:`Measurement` at the controller rate.

    The delay is a whole number of controller steps (a ConfigError otherwise); until the buffer
    is full the first sample is repeated. The estimator's inputs (steer, the path's heading rate) are delayed
    with the measurements, so that they belong to the same instant; to predict its estimate over
    the delay the estimator also gets the wheel angles since that instant as the car knows them:
    the delayed angle moved by the commands given since (:meth:`command`) through the steering
    ``actuator`` (:func:`evaluator.sensing.steering.wheel_angles_since`, ``plant_steps`` plant
    steps of ``plant_dt`` [s] per controller step; needed in mode ``estimated``). ``estimator`` (used in mode ``estimated``) is a
    :class:`evaluator.sensing.estimation.SideslipKalmanFilter` or anything with its ``reset()``
    and ``step(...)`` (the arguments of :meth:`~evaluator.sensing.estimation.SideslipKalmanFilter.step`)
    returning an object with ``beta`` and ``lateral_error_rate``.
    """

    def __init__(self, mode: str, noise: SensorNoise, rng: np.random.Generator, dt: float,
                 estimator=None, actuator: ActuatorParams | None = None, plant_steps: int = 1,
                 plant_dt: float | None = None) -> None:
        if mode not in SENSING_MODES:
            raise ConfigError(f"unknown sensing mode {mode!r}; allowed: {', '.join(SENSING_MODES)}")
        if mode == "estimated" and (estimator is None or actuator is None or plant_dt is None):
            raise ConfigError("sensing mode 'estimated' needs an estimator, the steering actuator and the plant step")
        self.actuator, self.plant_steps, self.plant_dt = actuator, plant_steps, plant_dt
        self.mode = mode
        self.mode_code = SENSING_MODES.index(mode)
        self.noise = noise
        self.rng = rng
        self.estimator = estimator
        self.delay_steps = (whole_ratio(noise.delay, dt, "sensor delay / controller step")
                            if mode != "ideal" and noise.delay > 0 else 0)
        self.noise_vector = np.array([noise.yaw_rate_std, noise.lateral_error_std, noise.heading_error_std,
                                      noise.speed_std, noise.yaw_rate_bias, noise.lateral_error_bias,
                                      noise.heading_error_bias, noise.speed_bias])
        """Standard deviations then biases of yaw rate, lateral error, heading error and speed."""
        self._buffer: deque[tuple[Measurement, float, float]] = deque(maxlen=self.delay_steps + 1)
        self._commands: deque[float] = deque(maxlen=self.delay_steps)
        """The commands of the last controller steps, the latest last."""

    def reset(self) -> None:
        self._buffer.clear()
        self._commands.clear()
        if self.estimator is not None:
            self.estimator.reset()

    def draw(self, steps: int) -> np.ndarray:
        """The standard normal draws of the next ``steps`` measurements, shape (steps, 4), from
        the run's generator (drawn ahead: the same numbers as one draw per measurement);
        zeros in mode ``ideal``, which draws nothing."""
        if self.mode == "ideal":
            return np.zeros((steps, 4))
        return self.rng.standard_normal((steps, 4))

    def measure(self, truth: Measurement, steer: float, heading_rate: float) -> Measurement:
        """The measurement at ``truth.t`` from the true signals ``truth``; ``steer`` [rad] is
        the road-wheel angle and ``heading_rate`` [1/m] the path's d(heading)/ds at the foot
        point (estimator inputs; the curvature on an analytic path).
        The same law as the compiled loop's (:func:`evaluator.segment.observe`)."""
        if self.mode == "ideal":
            return truth
        sample = (truth, steer, heading_rate)
        if not self._buffer:
            self._buffer.extend([sample] * (self.delay_steps + 1))
        else:
            self._buffer.append(sample)
        old, old_steer, old_heading_rate = self._buffer[0]
        n, draw = self.noise_vector, self.draw(1)[0]
        yaw_rate = noisy_value(old.yaw_rate, n[4], n[0], draw[0])
        lateral_error = noisy_value(old.lateral_error, n[5], n[1], draw[1])
        heading_error = noisy_value(old.heading_error, n[6], n[2], draw[2])
        vx = noisy_value(old.vx, n[7], n[3], draw[3])
        if self.mode == "noisy":
            beta, lateral_error_rate = old.beta, old.lateral_error_rate
        else:
            steer_since = np.empty(self.delay_steps)
            a = self.actuator
            wheel_angles_since(old_steer, np.array(self._commands), self.plant_steps, self.plant_dt, a.time_constant,
                               a.rate_max, a.angle_max, steer_since)
            estimate = self.estimator.step(vx, old_steer, old_heading_rate, yaw_rate, lateral_error, heading_error,
                                           steer_since)
            beta, lateral_error_rate = estimate.beta, estimate.lateral_error_rate
        return Measurement(truth.t, vx, yaw_rate, beta, lateral_error, lateral_error_rate, heading_error)

    def command(self, steer: float) -> None:
        """The controller's command [rad] from this step on (after this step's :meth:`measure`)."""
        self._commands.append(steer)


def make_sensors(mode: str, noise: SensorNoise, rng: np.random.Generator, dt: float,
                 model: ControllerModel, plant: str, actuator: ActuatorParams, plant_dt: float) -> Sensors:
    """Sensors of ``mode``; in mode ``estimated`` with a Kalman filter built on ``model`` (the
    controller's model of the car) with the tyre law of ``plant``
    (:data:`evaluator.vehicle.model_codes.FILTER_TYRES`) at the
    controller step ``dt`` [s], its measurement noise set to the sensors' (a zero standard
    deviation is floored at 1e-4 of the unit), and the wheel angles over the delay from the
    steering ``actuator`` at the plant step ``plant_dt`` [s]."""
    estimator = None
    if mode == "estimated":
        estimator = SideslipKalmanFilter(model.vehicle, model.mu, KalmanParams(
            yaw_rate_std=max(noise.yaw_rate_std, 1e-4), lateral_error_std=max(noise.lateral_error_std, 1e-4),
            heading_error_std=max(noise.heading_error_std, 1e-4), speed_std=max(noise.speed_std, 1e-4)), dt,
            tyres=FILTER_TYRES[plant_model_code(plant)])
    return Sensors(mode, noise, rng, dt, estimator, actuator, whole_ratio(dt, plant_dt, "controller step / plant step"),
                   plant_dt)
