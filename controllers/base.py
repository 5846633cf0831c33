"""The controller protocol: what a steering controller sees and returns.

Measurements, references and commands are immutable named tuples (created every control
step, so cheaper than frozen dataclasses); parameters are frozen dataclasses.

A controller is created from its own model of the car (:class:`ControllerModel`), which is
separate from the plant's truth, so a campaign can give it a wrong model (Tagne Section VI).
It is stepped at the controller rate with the measurements and the path reference and keeps
its integrator states explicitly; ``reset()`` clears them. A controller class may declare
``preview_distances`` (see :class:`Preview`), ``uses_model`` (default True) and gains built with
:func:`gain` (unit and meaning); ``docs/CONTROLLERS.md`` documents every field.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable, Mapping, NamedTuple, Protocol, Union

import numpy as np

from evaluator.errors import SimulationError
from evaluator.validation import require_friction, require_non_negative
from evaluator.vehicle.params import VehicleParams


class Measurement(NamedTuple):
    """What the controller sees at one control step (measured or estimated).

    t [s]; vx longitudinal speed [m/s]; yaw_rate r [rad/s]; beta sideslip [rad];
    lateral_error e at the centre of gravity [m], positive to the left of the path;
    lateral_error_rate e_dot [m/s]; heading_error yaw minus path heading [rad].
    """

    t: float
    vx: float
    yaw_rate: float
    beta: float
    lateral_error: float
    lateral_error_rate: float
    heading_error: float


class Preview(NamedTuple):
    """Points of the path ahead, one per preview distance (arrays of equal length, index i is
    the i-th distance), seen from the pose the controller's sensing gives (see
    :func:`evaluator.road.preview.preview`).

    distance [m] along the path ahead of the foot point; x [m] forward and y [m] left in the
    body frame at the centre of gravity; heading [rad] path heading there minus the vehicle
    yaw, wrapped to [-pi, pi); curvature [1/m] (left positive); speed [m/s] the speed
    profile's target there.
    """

    distance: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray


class PathReference(NamedTuple):
    """The path where the vehicle is: s arc length [m], curvature rho [1/m] (left positive);
    ``preview`` the points ahead for a controller that declares ``preview_distances`` (None
    otherwise)."""

    s: float
    curvature: float
    preview: Preview | None = None


PreviewDistances = Union[tuple[float, ...], Callable[[float], tuple[float, ...]]]
"""A controller's ``preview_distances``: a tuple of distances [m] >= 0 ahead of the foot
point, or a method of the measured speed [m/s] returning such a tuple."""


class SteeringCommand(NamedTuple):
    """Front road-wheel steer command [rad] and named diagnostics (e.g. ``s``, ``ke``)."""

    steer: float
    diagnostics: Mapping[str, float]


@dataclass(frozen=True)
class ControllerModel:
    """The controller's model of the car: vehicle parameters and assumed friction ``mu``."""

    vehicle: VehicleParams
    mu: float = 1.0

    def __post_init__(self) -> None:
        require_friction("controller model", mu=self.mu)


class Controller(Protocol):
    """Protocol every steering controller follows.

    ``diagnostic_names`` lists the keys its commands carry in ``diagnostics`` (log columns).
    """

    diagnostic_names: tuple[str, ...]

    def reset(self) -> None:
        """Clear integrator and filter states."""

    def step(self, measurement: Measurement, reference: PathReference, dt: float) -> SteeringCommand:
        """Steering command for the next ``dt`` [s]."""


def validate_gains(owner: str, **gains: float) -> None:
    """ConfigError naming the first gain that is not a finite number >= 0."""
    require_non_negative(f"controller {owner!r}: gain", **gains)


def gain(default: float, unit: str, meaning: str) -> Any:
    """A field of a gains dataclass with its ``unit`` and one-line ``meaning`` (shown by
    ``evaluate controllers``): ``k: float = gain(1.0, "1/s", "cross-track gain")``."""
    return dataclasses.field(default=default, metadata={"unit": unit, "meaning": meaning})


def uses_model(cls: type) -> bool:
    """Whether controller class ``cls`` uses its model of the car (``uses_model``, default
    True): a model-free one gets one run per case of the other axes in a model-error sweep."""
    return bool(getattr(cls, "uses_model", True))


class BadCommand(SimulationError):
    """A controller returned a command that is not a finite real number: the run ends at once
    with ``status`` (``error`` or ``diverged``) and this message."""

    def __init__(self, status: str, message: str) -> None:
        super().__init__(message)
        self.status = status


MESSAGE_LIMIT = 300
"""Longest message of a run ended by a bad command [characters]."""


def command_problem(controller: str, command: Any, t: float) -> tuple[str, str] | None:
    """None when ``command`` is a :class:`SteeringCommand`-like object whose ``steer`` is a
    finite real number; otherwise the run's end as (status, one-line message of at most
    :data:`MESSAGE_LIMIT` characters naming the controller, the value and the time ``t`` [s]):
    ``diverged`` for a NaN or infinite steer, ``error`` for anything that is not a number."""
    if not hasattr(command, "steer"):
        return "error", _limit(f"controller {controller!r} returned {_short(command)} at t = {t:.2f} s; "
                               f"step() must return SteeringCommand(steer, diagnostics)")
    steer = command.steer
    if isinstance(steer, numbers.Real) and not isinstance(steer, bool):
        if math.isfinite(steer):
            return None
        return "diverged", _limit(f"controller {controller!r} returned steer {float(steer)!r} at t = {t:.2f} s")
    return "error", _limit(f"controller {controller!r} returned steer {_short(steer)} of type "
                           f"{type(steer).__name__} at t = {t:.2f} s; it must be a finite real number [rad]")


def _short(value: Any) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


def _limit(message: str) -> str:
    return message if len(message) <= MESSAGE_LIMIT else message[:MESSAGE_LIMIT - 3] + "..."
