"""What the car knows of its road-wheel angle over the sensing delay (numba-compiled, shared
by :class:`evaluator.sensing.sensors.Sensors` and the compiled inner loop).

The wheel angle is measured with the other signals, ``delay`` control steps ago; since then
the car has issued its own commands. Its estimator takes the wheel angles over the delay from
the measured angle and those commands, run through the car's own model of its steering
actuator: the law of the plant's actuator (:func:`evaluator.vehicle.actuator.actuator_step`,
its lag, rate and angle limits) over the plant steps of each control step. The run's actuator
parameters are that model (the car knows its actuator; no actuator model error is modelled),
so the angles equal the plant's up to rounding.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from evaluator.vehicle.actuator import actuator_step


@njit(cache=True)
def wheel_angles_since(delta: float, commands: np.ndarray, plant_steps: int, plant_dt: float,
                       time_constant: float, rate_max: float, angle_max: float, out: np.ndarray) -> None:
    """Fill ``out`` with the wheel angles [rad] at the ends of the ``len(out)`` control steps
    after the measurements' instant, from the measured angle ``delta`` [rad] there and the
    ``commands`` [rad] issued since (in order, at most ``len(out)``; each holds over one
    control step of ``plant_steps`` plant steps of ``plant_dt`` [s]). At start-up fewer
    commands exist than steps of the delay: the first measurement is repeated, and the angle
    is held over the steps before the first command."""
    held = len(out) - len(commands)
    for i in range(held):
        out[i] = delta
    for i in range(len(commands)):
        for _ in range(plant_steps):
            delta = actuator_step(delta, commands[i], plant_dt, time_constant, rate_max, angle_max)
        out[held + i] = delta
