"""Controllers that fail the way buggy plug-ins do, for the fault-injection tests: each steers
straight until ``t >= fail_after`` [s], then raises, never returns, exits its process or
segfaults it."""

import ctypes
import os
import time
from dataclasses import dataclass

from controllers.base import SteeringCommand
from controllers.registry import register


@dataclass(frozen=True)
class FaultGains:
    fail_after: float = 1.0


class _Faulty:
    diagnostic_names = ()

    def __init__(self, model, gains):
        self.gains = gains

    def reset(self):
        pass

    def step(self, measurement, reference, dt):
        if measurement.t >= self.gains.fail_after:
            self.fail()
        return SteeringCommand(0.0, {})


class Raising(_Faulty):
    def fail(self):
        raise RuntimeError("boom after one second")


class Hanging(_Faulty):
    def fail(self):
        while True:
            time.sleep(0.05)


class Exiting(_Faulty):
    def fail(self):
        os._exit(3)


class Segfaulting(_Faulty):
    def fail(self):
        ctypes.string_at(0)


for _name, _class in (("test_raising", Raising), ("test_hang", Hanging), ("test_exit", Exiting),
                      ("test_segfault", Segfaulting)):
    register(_name, _class, FaultGains)
