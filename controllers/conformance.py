"""Conformance checks every registered controller must pass (docs/CONVENTIONS.md, "Conformance").

Run by the test suite over every controller and by ``evaluate controllers --check`` for a
user's plug-ins. Each check returns nothing and raises ConfigError naming the controller and
what it breaks.
"""

from __future__ import annotations

import dataclasses
import math

from controllers.base import ControllerModel, Measurement, PathReference, command_problem
from controllers.registry import create_controller, gains_class
from evaluator.errors import ConfigError
from evaluator.road.analytic import CirclePath, StraightPath
from evaluator.road.preview import preview, resolve_distances
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset

_PROBES = (
    (Measurement(0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0), PathReference(0.0, 0.0)),
    (Measurement(0.01, 20.0, 0.05, 0.002, 0.3, -0.1, 0.01), PathReference(0.2, 0.01)),
    (Measurement(0.02, 5.0, -0.1, -0.01, -0.5, 0.4, -0.05), PathReference(0.3, -0.02)),
    (Measurement(0.03, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0), PathReference(0.31, 0.0)),
)
"""Measurements covering straight, both turn directions and a near-standstill speed. A
controller that declares ``preview_distances`` gets the preview of a road of the probe's
constant curvature at the probe's constant speed."""


def check_controller(name: str) -> None:
    """Raise ConfigError if controller ``name`` breaks the protocol of controllers.base."""
    gains = gains_class(name)
    params = gains.__dataclass_params__
    if not params.frozen:
        raise ConfigError(f"controller {name!r}: its gains dataclass must be frozen")
    missing = [f.name for f in dataclasses.fields(gains)
               if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ConfigError(f"controller {name!r}: gains without defaults: {', '.join(missing)}")
    controller = create_controller(name, ControllerModel(vehicle_preset(DEFAULT_VEHICLE), 1.0))
    names = controller.diagnostic_names
    if not isinstance(names, tuple) or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"controller {name!r}: diagnostic_names must be a tuple of str")
    first = _steers(name, controller)
    controller.reset()
    if _steers(name, controller) != first:
        raise ConfigError(f"controller {name!r}: reset() does not restore the initial state")


def _steers(name: str, controller) -> list[float]:
    steers = []
    declared = getattr(controller, "preview_distances", None)
    for measurement, reference in _PROBES:
        if declared is not None:
            path = CirclePath(reference.curvature) if reference.curvature else StraightPath()
            distances = resolve_distances(name, declared, measurement.vx)
            reference = reference._replace(preview=preview(
                path, reference.s, measurement.lateral_error, measurement.heading_error, distances,
                lambda s: measurement.vx))
        command = controller.step(measurement, reference, 0.01)
        problem = command_problem(name, command, measurement.t)
        if problem is not None:
            raise ConfigError(problem[1])
        if tuple(command.diagnostics) != controller.diagnostic_names:
            raise ConfigError(f"controller {name!r}: diagnostics keys {tuple(command.diagnostics)} differ "
                              f"from diagnostic_names {controller.diagnostic_names}")
        if not all(math.isfinite(v) for v in command.diagnostics.values()):
            raise ConfigError(f"controller {name!r}: non-finite diagnostics {dict(command.diagnostics)}")
        steers.append(command.steer)
    return steers
