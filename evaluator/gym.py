"""Gymnasium environment ``lateval/LateralControl-v0``: steer the ego of a co-simulated run.

Importing this module registers the environment (the ``[gym]`` extra installs Gymnasium)::

    import gymnasium
    import evaluator.gym  # registers lateval/LateralControl-v0
    env = gymnasium.make("lateval/LateralControl-v0", scenario="paper_circuit", sensing="noisy")

An episode is one run of :func:`evaluator.cosim.loop.run_cosim` (SUMO, the plant, the
actuator, the sensors: everything a campaign run has) whose controller is the agent. The run
goes on in a worker thread; at every control step (``control_dt``, default 0.01 s) its
controller hands the measurement to :meth:`LateralControlEnv.step` and waits for the action.

- **Action**: the road-wheel steering command [rad], a ``Box(-steer_max, steer_max, (1,))``
  with the vehicle's angle limit (values outside are clipped); the actuator's lag and rate
  limit act on it as on any controller's command.
- **Observation** (float32, each field within ``±OBSERVATION_BOUND``): what a controller is given (:class:`controllers.base.Measurement`),
  ``[vx, yaw_rate, beta, lateral_error, lateral_error_rate, heading_error]`` [m/s, rad/s, rad,
  m, m/s, rad], then the path curvature at the foot point [1/m], then, for each ``preview``
  distance d [m], the preview point's ``y`` [m] (left of the car), ``heading`` [rad] (path
  minus yaw) and ``curvature`` [1/m] (:class:`controllers.base.Preview`).
- **Reward** of a step: ``-(e**2) - STEER_RATE_WEIGHT * ((delta - delta_prev) / control_dt)**2``
  with ``e`` [m] the lateral error of the next measurement (the true one with ``ideal``
  sensing) and ``delta`` the action [rad]; ``-FAILURE_PENALTY`` more when the run ends in a
  failure.
- **Termination** on the run's status: ``diverged``, ``left_road``, ``collision``, ``desync``,
  ``timeout`` (failures) or ``ok`` at the end of the route; **truncation** when the
  ``duration`` is reached. ``info`` holds ``t`` [s], ``s`` [m] and, at the end, ``status``
  and ``message``. A run that ends in ``error`` raises :class:`evaluator.errors.SimulationError`.
- **Options** (constructor keywords; ``reset(options=...)`` overrides them for one episode):
  ``scenario`` (a catalogue name or folder), ``speed`` (a constant [m/s] or a profile mapping;
  None: the scenario's), ``mu`` (uniform friction; None: the scenario's zones), ``sensing``
  (``ideal``, ``noisy``, ``estimated``), ``duration`` [s] (None: the scenario's);
  constructor only: ``vehicle``, ``preview`` (distances [m]), ``control_dt``.
- **Seeding**: ``reset(seed=n)`` seeds the run (sensor noise and SUMO) with ``n``; without a
  seed the run's seed is drawn from the environment's generator. The same seed and actions
  give the same episode, number for number.
"""

from __future__ import annotations

import math
import queue
import threading
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from controllers.base import ControllerModel, SteeringCommand
from evaluator.errors import ConfigError, SimulationError
from evaluator.extras import require

gymnasium = require("gymnasium", "gym", "the Gymnasium environment (evaluator.gym)")
spaces = gymnasium.spaces

ENV_ID = "lateval/LateralControl-v0"
STEER_RATE_WEIGHT = 0.01
"""Weight of the squared steering rate in the reward [m^2 s^2 / rad^2]."""
FAILURE_PENALTY = 100.0
"""Subtracted from the reward of the step at which a run fails."""
FAILURES = ("diverged", "left_road", "collision", "desync", "timeout")
"""Run statuses that terminate an episode as a failure."""
OPTIONS = ("scenario", "speed", "mu", "sensing", "duration")
"""The keys of ``reset(options=...)``."""
AGENT_NAME = "gym_agent"
"""The controller name runs of the environment carry."""
MEASUREMENT_FIELDS = ("vx", "yaw_rate", "beta", "lateral_error", "lateral_error_rate", "heading_error")
PREVIEW_FIELDS = ("y", "heading", "curvature")
OBSERVATION_BOUND = 1e4
"""Every observation field lies in [-bound, bound] (far beyond what a run reaches before its
limits end it)."""
MAX_SEED = 2**31 - 1
JOIN_TIMEOUT = 30.0
"""Seconds to wait for an abandoned episode's run to close SUMO [s]."""


class EpisodeStopped(Exception):
    """Raised inside an episode's run when the environment abandons it (reset or close)."""


_STOP = object()


@dataclass
class _Episode:
    """The hand-off between the environment and the run in its thread: the controller puts
    ``("step", measurement, reference)`` into ``to_agent`` and takes the action from
    ``to_loop``; the thread puts ``("end", result)`` or ``("crash", exception)`` when the run is over."""

    preview: tuple[float, ...]
    to_agent: queue.Queue
    to_loop: queue.Queue


class AgentController:
    """The controller of an episode's run: each step, the measurement out to the agent and its
    action back."""

    diagnostic_names = ()
    uses_model = False

    def __init__(self, episode: _Episode) -> None:
        self._episode = episode
        if episode.preview:
            self.preview_distances = episode.preview

    def reset(self) -> None:
        """No state of its own."""

    def step(self, measurement, reference, dt: float) -> SteeringCommand:
        self._episode.to_agent.put(("step", measurement, reference))
        action = self._episode.to_loop.get()
        if action is _STOP:
            raise EpisodeStopped("the environment abandoned the episode")
        return SteeringCommand(action, {})


class LateralControlEnv(gymnasium.Env):
    """See the module docstring."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "paper_circuit", speed: float | Mapping[str, Any] | None = None,
                 mu: float | None = None, sensing: str = "ideal", duration: float | None = 30.0,
                 vehicle: str = "rajamani_sedan", preview: tuple[float, ...] = (), control_dt: float = 0.01) -> None:
        from evaluator.vehicle.params import vehicle_preset

        self.vehicle = vehicle_preset(vehicle)
        self.control_dt = float(control_dt)
        self.preview = tuple(float(d) for d in preview)
        if any(not math.isfinite(d) or d < 0 for d in self.preview):
            raise ConfigError(f"{ENV_ID}: preview: {preview!r} is not allowed; distances >= 0 m are")
        self.defaults = {"scenario": scenario, "speed": speed, "mu": mu, "sensing": sensing, "duration": duration}
        limit = np.float32(self.vehicle.steer_max)
        self.action_space = spaces.Box(-limit, limit, shape=(1,), dtype=np.float32)
        size = len(MEASUREMENT_FIELDS) + 1 + len(PREVIEW_FIELDS) * len(self.preview)
        self.observation_space = spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, shape=(size,), dtype=np.float32)
        self._scenarios: dict[Any, Any] = {}
        self._episode: _Episode | None = None
        self._thread: threading.Thread | None = None
        self._observation = np.zeros(size, dtype=np.float32)
        self._last_action = 0.0
        self._duration: float | None = None

    # --- the run in its thread -----------------------------------------------------------

    def _config(self, choice: Mapping[str, Any], seed: int, episode: _Episode):
        from evaluator.cosim.loop import RunConfig
        from evaluator.scenario import load_scenario
        from evaluator.speed import parse_speed_profile

        speed = choice["speed"]
        if isinstance(speed, (int, float)) and not isinstance(speed, bool):
            speed = {"type": "constant", "speed": float(speed)}
        key = str(choice["scenario"])
        if key not in self._scenarios:  # loading builds the reference path: once per scenario
            self._scenarios[key] = load_scenario(choice["scenario"])
        return RunConfig(
            scenario=self._scenarios[key], controller=AGENT_NAME,
            controller_object=AgentController(episode), vehicle=self.vehicle,
            controller_model=ControllerModel(self.vehicle, 1.0 if choice["mu"] is None else float(choice["mu"])),
            sensing=choice["sensing"], seed=seed, control_dt=self.control_dt, mu=choice["mu"],
            speed=None if speed is None else parse_speed_profile(speed, f"{ENV_ID}: speed"),
            duration=choice["duration"])

    @staticmethod
    def _drive(config, episode: _Episode) -> None:
        from evaluator.cosim.loop import run_cosim

        try:
            episode.to_agent.put(("end", run_cosim(config)))
        except BaseException as error:  # a bug outside the run's own handling: hand it to the agent
            episode.to_agent.put(("crash", error))

    def _stop_episode(self) -> None:
        if self._thread is not None and self._thread.is_alive():
            self._episode.to_loop.put(_STOP)
            self._thread.join(JOIN_TIMEOUT)
        self._thread = self._episode = None

    def _next(self) -> tuple[Any, ...]:
        message = self._episode.to_agent.get()
        if message[0] == "crash":
            raise message[1]
        return message

    def _observe(self, measurement, reference) -> np.ndarray:
        values = [getattr(measurement, name) for name in MEASUREMENT_FIELDS] + [reference.curvature]
        if self.preview:
            points = reference.preview
            values += [float(getattr(points, name)[i]) for i in range(len(self.preview)) for name in PREVIEW_FIELDS]
        return np.asarray(values, dtype=np.float32)

    # --- the Gymnasium API ---------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        unknown = sorted(set(options or {}) - set(OPTIONS))
        if unknown:
            raise ConfigError(f"{ENV_ID}: reset option {unknown[0]!r} is not known; options: {', '.join(OPTIONS)}")
        choice = {**self.defaults, **(options or {})}
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, MAX_SEED))
        self._stop_episode()
        episode = _Episode(self.preview, queue.Queue(maxsize=1), queue.Queue(maxsize=1))
        config = self._config(choice, run_seed, episode)
        self._duration = config.duration if config.duration is not None else config.scenario.end.duration
        self._episode = episode
        self._thread = threading.Thread(target=self._drive, args=(config, episode), daemon=True,
                                        name="lateval-gym-episode")
        self._thread.start()
        message = self._next()
        if message[0] == "end":
            result = message[1]
            self._thread.join()
            raise SimulationError(f"{ENV_ID}: the run ended before its first control step: {result.status} "
                                  f"({result.message})")
        _, measurement, reference = message
        self._observation = self._observe(measurement, reference)
        self._last_action = 0.0
        return self._observation.copy(), {"t": measurement.t, "s": reference.s, "seed": run_seed}

    def step(self, action):
        if self._episode is None:
            raise SimulationError(f"{ENV_ID}: step() before reset() or after the episode ended")
        steer = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -self.vehicle.steer_max,
                              self.vehicle.steer_max))
        self._episode.to_loop.put(steer)
        message = self._next()
        rate = (steer - self._last_action) / self.control_dt
        self._last_action = steer
        if message[0] == "step":
            _, measurement, reference = message
            self._observation = self._observe(measurement, reference)
            reward = -float(measurement.lateral_error) ** 2 - STEER_RATE_WEIGHT * rate**2
            return self._observation.copy(), reward, False, False, {"t": measurement.t, "s": reference.s}
        result = message[1]
        self._thread.join()
        self._thread = self._episode = None
        if result.status == "error":
            raise SimulationError(f"{ENV_ID}: the run failed: {result.message}")
        error = float(self._observation[MEASUREMENT_FIELDS.index("lateral_error")])
        reward = -error**2 - STEER_RATE_WEIGHT * rate**2 - (FAILURE_PENALTY if result.status in FAILURES else 0.0)
        truncated = (result.status == "ok" and self._duration is not None
                     and result.sim_time >= self._duration - self.control_dt / 2)
        info = {"t": result.sim_time, "status": result.status, "message": result.message}
        return self._observation.copy(), reward, not truncated, truncated, info

    def close(self) -> None:
        self._stop_episode()
        super().close()


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="evaluator.gym:LateralControlEnv")


register()
