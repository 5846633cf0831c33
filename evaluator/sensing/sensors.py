"""Sensors: what the controller is given, from the true motion.

Three modes (the same measurements for every controller, Tagne Section VI):

- ``ideal``: the true signals.
- ``noisy``: seeded Gaussian noise and a constant bias on yaw rate, lateral error, heading
  error and speed, and a measurement delay; sideslip and lateral-error rate come from an ideal
  estimator (true values, delayed like the sensors).
- ``estimated``: the noisy sensors, with sideslip and lateral-error rate from the Kalman filter
  of :mod:`evaluator.sensing.estimation` (the paper's set-up).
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
    is full the first sample is repeated. The estimator's inputs (steer, curvature) are delayed
    with the measurements, so that they belong to the same instant. ``estimator`` (used in mode ``estimated``) is a
    :class:`evaluator.sensing.estimation.SideslipKalmanFilter` or anything with its ``reset()``
    and ``step(...)`` returning an object with ``beta`` and ``lateral_error_rate``.
    """

    def __init__(self, mode: str, noise: SensorNoise, rng: np.random.Generator, dt: float,
                 estimator=None) -> None:
        if mode not in SENSING_MODES:
            raise ConfigError(f"unknown sensing mode {mode!r}; allowed: {', '.join(SENSING_MODES)}")
        if mode == "estimated" and estimator is None:
            raise ConfigError("sensing mode 'estimated' needs an estimator")
        self.mode = mode
        self.noise = noise
        self.rng = rng
        self.estimator = estimator
        self._delay_steps = (whole_ratio(noise.delay, dt, "sensor delay / controller step")
                             if mode != "ideal" and noise.delay > 0 else 0)
        self._buffer: deque[tuple[Measurement, float, float]] = deque(maxlen=self._delay_steps + 1)

    def reset(self) -> None:
        self._buffer.clear()
        if self.estimator is not None:
            self.estimator.reset()

    def measure(self, truth: Measurement, steer: float, curvature: float) -> Measurement:
        """The measurement at ``truth.t`` from the true signals ``truth``; ``steer`` [rad] is
        the road-wheel angle and ``curvature`` [1/m] the path curvature (estimator inputs)."""
        if self.mode == "ideal":
            return truth
        sample = (truth, steer, curvature)
        if not self._buffer:
            self._buffer.extend([sample] * (self._delay_steps + 1))
        else:
            self._buffer.append(sample)
        old, old_steer, old_curvature = self._buffer[0]
        n, draw = self.noise, self.rng.standard_normal(4)
        yaw_rate = old.yaw_rate + n.yaw_rate_bias + n.yaw_rate_std * draw[0]
        lateral_error = old.lateral_error + n.lateral_error_bias + n.lateral_error_std * draw[1]
        heading_error = old.heading_error + n.heading_error_bias + n.heading_error_std * draw[2]
        vx = old.vx + n.speed_bias + n.speed_std * draw[3]
        if self.mode == "noisy":
            beta, lateral_error_rate = old.beta, old.lateral_error_rate
        else:
            estimate = self.estimator.step(vx, old_steer, old_curvature, yaw_rate, lateral_error, heading_error)
            beta, lateral_error_rate = estimate.beta, estimate.lateral_error_rate
        return Measurement(truth.t, vx, yaw_rate, beta, lateral_error, lateral_error_rate, heading_error)


def make_sensors(mode: str, noise: SensorNoise, rng: np.random.Generator, dt: float,
                 model: ControllerModel) -> Sensors:
    """Sensors of ``mode``; in mode ``estimated`` with a Kalman filter built on ``model`` (the
    controller's model of the car) at the controller step ``dt`` [s], its measurement noise
    set to the sensors' (a zero standard deviation is floored at 1e-4 of the unit)."""
    estimator = None
    if mode == "estimated":
        estimator = SideslipKalmanFilter(model.vehicle, model.mu, KalmanParams(
            yaw_rate_std=max(noise.yaw_rate_std, 1e-4), lateral_error_std=max(noise.lateral_error_std, 1e-4),
            heading_error_std=max(noise.heading_error_std, 1e-4)), dt)
    return Sensors(mode, noise, rng, dt, estimator)
