"""The values of a campaign: what each axis value and shared setting stands for.

Frozen dataclasses, built by :mod:`evaluator.campaign.parser` from a schema-valid file and
hashed into a run's identity by :mod:`evaluator.campaign.expand` (field names and values are
part of the run id). The axes themselves (which value class each holds, its file key, its
built-ins) are the table of :mod:`evaluator.campaign.axes`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from evaluator import defaults
from evaluator.cosim.loop import RunLimits
from evaluator.kpi import KpiSettings
from evaluator.scenario import Scenario
from evaluator.sensing.sensors import SensorNoise
from evaluator.speed import SpeedProfile
from evaluator.vehicle.actuator import DEFAULT_TIME_CONSTANT, ActuatorParams
from evaluator.vehicle.params import MagicFormulaShape, VehicleParams

SCENARIO_OWN = "scenario"
"""The value that selects the scenario's own friction zones or speed profile."""
NOMINAL = "nominal"
"""The built-in model error: the controller's model is the truth."""
DEFAULT_POINTS = 6
"""Values of an envelope's coarse scan, ``low`` and ``high`` included, when ``search.points``
is omitted."""


def scenario_digest(scenario: Scenario) -> str:
    """SHA-256 over the bytes of the files a scenario's runs read, in a fixed order."""
    digest = hashlib.sha256()
    for path in (scenario.file, scenario.net_file, *scenario.route_files):
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class ScenarioRef:
    """A scenario by ``name`` (its folder name), the ``source`` that loads it (the absolute
    path of its ``scenario.yaml``; not part of a run's identity) and the ``digest`` of its
    files (SHA-256 of ``scenario.yaml``, the network and the traffic files), so that editing
    a scenario changes the identity of its runs."""

    name: str
    source: str = dataclasses.field(compare=False)
    digest: str = ""


@dataclass(frozen=True)
class ControllerVariant:
    """A registered ``controller`` under the axis value ``name``, with gain overrides
    ``gains`` (pairs sorted by gain name)."""

    name: str
    controller: str
    gains: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class PlantVariant:
    """A plant ``model`` behind a steering actuator: lag ``time_constant`` [s], limits
    ``rate_max`` [rad/s] and ``angle_max`` [rad] (None: the vehicle's own limit); ``tyre``
    replaces the Magic Formula shape of both axles of the true vehicle (None: the preset's)."""

    name: str
    model: str
    time_constant: float = DEFAULT_TIME_CONSTANT
    rate_max: float | None = None
    angle_max: float | None = None
    tyre: MagicFormulaShape | None = None

    def truth(self, vehicle: VehicleParams) -> VehicleParams:
        """The plant's vehicle: ``vehicle`` with this variant's tyre shape, if it has one."""
        if self.tyre is None:
            return vehicle
        return dataclasses.replace(vehicle, tyre_front=self.tyre, tyre_rear=self.tyre)

    def actuator(self, vehicle: VehicleParams) -> ActuatorParams:
        """The actuator of this variant on ``vehicle``."""
        return ActuatorParams(
            time_constant=self.time_constant,
            rate_max=vehicle.steer_rate_max if self.rate_max is None else self.rate_max,
            angle_max=vehicle.steer_max if self.angle_max is None else self.angle_max,
        )


@dataclass(frozen=True)
class FrictionCondition:
    """A road condition ``name`` with a uniform friction ``mu`` [-] (None: the scenario's
    own friction zones)."""

    name: str
    mu: float | None


@dataclass(frozen=True)
class SpeedChoice:
    """A speed ``profile`` under the axis value ``name`` (None: the scenario's own)."""

    name: str
    profile: SpeedProfile | None


@dataclass(frozen=True)
class ModelError:
    """Multipliers on fields of the controller's model of the car (pairs sorted by field),
    e.g. ``(("Cf", 0.6),)`` for "Cf -40 %"."""

    name: str
    multipliers: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class SensingVariant:
    """A sensing ``mode`` (one of ``SENSING_MODES``) with its ``noise``."""

    name: str
    mode: str
    noise: SensorNoise = SensorNoise()


@dataclass(frozen=True)
class Rates:
    """SUMO step, controller step and plant step [s]."""

    sumo_dt: float = defaults.SUMO_DT
    control_dt: float = defaults.CONTROL_DT
    plant_dt: float = defaults.PLANT_DT


@dataclass(frozen=True)
class InitialOffset:
    """Start of every run off the path: ``lateral_offset`` [m] (left positive) and
    ``heading_error`` [rad] of the centre of gravity."""

    lateral_offset: float = 0.0
    heading_error: float = 0.0


@dataclass(frozen=True)
class Execution:
    """How a campaign runs: ``mode`` local (process pool) or dask, ``jobs`` (None: all cores),
    the Dask ``scheduler`` address (None: a local Dask cluster of ``jobs`` workers) and the
    wall-clock ``time_limit`` of one run [s]."""

    mode: str = "local"
    jobs: int | None = None
    scheduler: str | None = None
    time_limit: float = defaults.WALL_TIME


_NUMBER_TYPES = {"int": int, int: int, "float": float, float: float}
"""Field annotations (strings under ``from __future__ import annotations``) of numbers."""


def typed(cls: type, values: Mapping[str, Any], **extra: Any) -> Any:
    """``cls(**values, **extra)`` with numbers converted to the field types, so that ``1`` and
    ``1.0`` in a file give the same run."""
    kinds = {f.name: _NUMBER_TYPES.get(f.type) for f in dataclasses.fields(cls)}
    return cls(**{key: value if kinds[key] is None else kinds[key](value) for key, value in values.items()}, **extra)


def axis_label(value: Any) -> Any:
    """The value of an axis as rules and ``kpis.csv`` name it: the ``name`` of a named value,
    else the value itself (vehicle preset, bool, seed)."""
    return getattr(value, "name", value)


@dataclass(frozen=True)
class RunSettings:
    """What every run of a campaign shares.

    Attributes
    ----------
    duration : run duration [s] overriding the scenarios' own, or None.
    evaluation_window : KPI window (t_start, t_end) [s], or None for the whole run.
    kpi : the KPI settings.   rates : the time steps.   initial : the start offset from the path.
    limits : divergence and desync limits; ``wall_time`` is ``execution.time_limit``.
    traffic_aware : whether the ego also keeps a safe gap to its SUMO leader.
    plugins : controller plug-in modules to import in every process that runs.
    """

    duration: float | None
    evaluation_window: tuple[float, float] | None
    kpi: KpiSettings
    rates: Rates
    initial: InitialOffset
    limits: RunLimits
    traffic_aware: bool
    plugins: tuple[str, ...]

    def run_fields(self) -> dict[str, Any]:
        """The :class:`~evaluator.cosim.loop.RunConfig` fields these settings set."""
        return {"duration": self.duration, "traffic_aware": self.traffic_aware, "limits": self.limits,
                **dataclasses.asdict(self.rates), "initial_lateral_offset": self.initial.lateral_offset,
                "initial_heading_error": self.initial.heading_error}


@dataclass(frozen=True)
class Search:
    """The ``search:`` key of ``evaluate envelope``: ``axis`` (a name of
    :data:`evaluator.campaign.envelope_search.SEARCH_AXES`) between ``low`` and
    ``high`` (in the axis's unit) to ``tolerance``, after a coarse scan of ``points`` values."""

    axis: str
    low: float
    high: float
    tolerance: float
    points: int = DEFAULT_POINTS

    @property
    def decimals(self) -> int:
        """Decimal places the probed values inside the range are rounded to: one more than
        the tolerance has, so a value is a short decimal (``0.406``) that a plain campaign
        file writes exactly, and a midpoint stays strictly inside its bracket."""
        return max(0, math.ceil(-math.log10(self.tolerance))) + 1
