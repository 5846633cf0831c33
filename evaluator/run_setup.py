"""What drives the ego in every run, declared once.

:class:`ControlSetup` holds the fields a SUMO-free run
(:class:`evaluator.standalone.StandaloneRun`) and a co-simulated one
(:class:`evaluator.cosim.loop.RunConfig`) share: the controller and its gains, the true
vehicle and the controller's model of it, the plant, the actuator, the sensing, the seed and
the controller and plant steps; both extend it with what their road needs. Defaults come from
:mod:`evaluator.defaults`. :meth:`ControlSetup.ego` builds the :class:`~evaluator.ego.EgoVehicle`
for both, so a new field reaches both runs from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from controllers.base import Controller, ControllerModel
from controllers.registry import create_controller
from evaluator import defaults
from evaluator.ego import EgoVehicle, InitialCondition
from evaluator.road.path import ReferencePath
from evaluator.sensing.sensors import SensorNoise, make_sensors
from evaluator.speed import SpeedFollower
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import VehicleParams


@dataclass(frozen=True, kw_only=True)
class ControlSetup:
    """The ego's controller, car and sensing.

    Attributes
    ----------
    controller : a registered controller name.   gains : its gain overrides (None: none).
    vehicle : the true vehicle (the plant's parameters).
    controller_model : the controller's model of the car; None: the true vehicle at the
        road's friction (see :meth:`model`).
    plant : the plant model (:data:`evaluator.vehicle.plants.PLANT_MODELS`).
    actuator : the steering actuator; None: the vehicle's own limits with the default lag.
    sensing, noise : the sensing mode and its noise.   seed : the run's random seed.
    control_dt, plant_dt : the controller and plant steps [s].
    compiled : False runs a built-in controller from Python too, once per control step (the
        compiled inner loop's reference; the same numbers, slower).
    controller_object : a ready controller to drive instead of building ``controller`` from
        the registry (the Gymnasium agent of :mod:`evaluator.gym`); ``controller`` then only names it.
    """

    controller: str
    vehicle: VehicleParams
    controller_model: ControllerModel | None = None
    gains: Mapping[str, float] | None = None
    plant: str = defaults.PLANT
    actuator: ActuatorParams | None = None
    sensing: str = defaults.SENSING
    noise: SensorNoise = SensorNoise()
    seed: int = defaults.SEED
    control_dt: float = defaults.CONTROL_DT
    plant_dt: float = defaults.PLANT_DT
    compiled: bool = True
    controller_object: Controller | None = None

    def model(self, mu: float) -> ControllerModel:
        """The controller's model: :attr:`controller_model`, or the true vehicle at friction ``mu`` [-]."""
        return self.controller_model or ControllerModel(self.vehicle, mu)

    def ego(self, *, path: ReferencePath, friction, speed: SpeedFollower, initial: InitialCondition, mu: float,
            log_rows: int | None = None, traffic_aware: bool = False) -> EgoVehicle:
        """The ego on ``path`` with the road ``friction`` (a
        :class:`~evaluator.scenario.scenario.FrictionProfile`) and the ``speed`` follower,
        starting at ``initial``; ``mu`` [-] is the friction of the controller's model when it
        has none; ``log_rows`` and ``traffic_aware`` as in :class:`~evaluator.ego.EgoVehicle`.
        Its sensors draw from a generator seeded with :attr:`seed`."""
        model = self.model(mu)
        actuator = self.actuator or ActuatorParams.for_vehicle(self.vehicle)
        return EgoVehicle(
            vehicle=self.vehicle, plant_model=self.plant, actuator=actuator,
            controller=self.controller_object or create_controller(self.controller, model, dict(self.gains or {})),
            sensors=make_sensors(self.sensing, self.noise, np.random.default_rng(self.seed), self.control_dt, model,
                                 self.plant, actuator, self.plant_dt),
            path=path, friction=friction, speed=speed, plant_dt=self.plant_dt, control_dt=self.control_dt,
            initial=initial, log_rows=log_rows, traffic_aware=traffic_aware, compiled=self.compiled,
            controller_name=self.controller,
        )
