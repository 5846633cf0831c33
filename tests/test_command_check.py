"""A command that is not a finite real number ends the run at once with one line."""

import math
from dataclasses import dataclass

import pytest

from controllers.base import MESSAGE_LIMIT, ControllerModel, SteeringCommand, command_problem
from controllers.registry import register
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.scenario import load_scenario
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")


@dataclass(frozen=True)
class _NoGains:
    pass


def _late(bad):
    """A controller steering straight until t = 0.2 s, then returning ``bad`` as its steer."""

    class Late:
        diagnostic_names = ()

        def __init__(self, model, gains):
            pass

        def reset(self):
            pass

        def step(self, measurement, reference, dt):
            return SteeringCommand(bad if measurement.t >= 0.2 else 0.0, {})

    return Late


register("test_returns_string", _late("0.1"), _NoGains)
register("test_returns_nan", _late(math.nan), _NoGains)


@pytest.mark.parametrize("name, status, message", [
    ("test_returns_string", "error", "controller 'test_returns_string' returned steer '0.1' of type str at "
                                     "t = 0.20 s; it must be a finite real number [rad]"),
    ("test_returns_nan", "diverged", "controller 'test_returns_nan' returned steer nan at t = 0.20 s"),
])
def test_bad_command_ends_the_run_with_one_line(name, status, message):
    result = run_cosim(RunConfig(scenario=load_scenario("straight"), controller=name, vehicle=SEDAN,
                                 controller_model=ControllerModel(SEDAN, 1.0), duration=2.0),
                       raise_user_errors=True)
    assert (result.status, result.message) == (status, message)
    assert result.timeseries.t.iloc[-1] == pytest.approx(0.19)


def test_the_message_is_one_line_of_at_most_300_characters_for_any_value():
    status, message = command_problem("x" * 400, SteeringCommand([1.0] * 1000, {}), 3.0)
    assert status == "error" and len(message) <= MESSAGE_LIMIT and "\n" not in message
    assert command_problem("c", 0.3, 1.0) == (
        "error", "controller 'c' returned 0.3 at t = 1.00 s; step() must return SteeringCommand(steer, diagnostics)")
    assert command_problem("c", SteeringCommand(math.inf, {}), 1.0)[0] == "diverged"
    assert command_problem("c", SteeringCommand(True, {}), 1.0)[0] == "error"
    assert command_problem("c", SteeringCommand(1, {}), 1.0) is None
