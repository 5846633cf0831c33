"""SUMO-free runs for tests, notebooks and the demo.

A straight or constant-curvature road, a constant speed, an initial lateral offset and
heading error; the same plant, actuator, sensors and controller objects as the SUMO loop
(:class:`evaluator.ego.EgoVehicle`). Returns the time series as a DataFrame whose columns
are listed in :data:`evaluator.trajectory.BASE_COLUMNS` plus ``ctrl_*`` diagnostics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pandas as pd

from evaluator import defaults
from evaluator.ego import InitialCondition
from evaluator.road.analytic import CirclePath, StraightPath
from evaluator.run_setup import ControlSetup
from evaluator.scenario.scenario import FrictionProfile
from evaluator.speed import SpeedProfile
from evaluator.validation import require_friction, require_positive, whole_ratio


@dataclass(frozen=True, kw_only=True)
class StandaloneRun(ControlSetup):
    """A SUMO-free run: the ego's :class:`~evaluator.run_setup.ControlSetup` on a road of
    ``curvature`` [1/m] (0: straight) with friction ``mu`` [-], at a constant ``speed`` [m/s]
    for ``duration`` [s], starting at ``initial``. The controller's model defaults to the true
    vehicle at ``mu``; the actuator to the vehicle's own limits with the default lag."""

    curvature: float = 0.0
    speed: float = defaults.STANDALONE_SPEED
    mu: float = defaults.ROAD_MU
    duration: float = defaults.STANDALONE_DURATION
    initial: InitialCondition = InitialCondition()


def run_standalone(**fields: Any) -> pd.DataFrame:
    """Run ``StandaloneRun(**fields)`` (keywords: the fields of :class:`StandaloneRun`) and
    return its time series."""
    run = StandaloneRun(**fields)
    require_friction("SUMO-free run", mu=run.mu)
    require_positive("SUMO-free run", speed=run.speed, duration=run.duration)
    steps = whole_ratio(run.duration, run.control_dt, "duration / controller step")
    road_length = run.initial.s + run.speed * run.duration + 100.0
    path = CirclePath(run.curvature, road_length) if run.curvature else StraightPath(road_length)
    ego = run.ego(path=path, friction=FrictionProfile(default=run.mu),
                  speed=SpeedProfile(type="constant", speed=run.speed).follower(path), initial=run.initial, mu=run.mu,
                  log_rows=steps + 1)
    ego.run_ticks(0, steps + 1, run.control_dt, last_tick=steps)
    return pd.DataFrame(ego.log[:ego.rows], columns=list(ego.columns))
