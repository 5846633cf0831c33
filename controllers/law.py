"""What the built-in controller classes share: their law's float vectors.

A built-in controller's equations are one numba-compiled function of its module (the *law*);
the class holds what the law reads and updates: ``law_gains``, ``law_model``
(:func:`controllers.feedforward.pack_model`), ``law_state`` (integrators) and the diagnostics
vector, so that the compiled inner loop (:mod:`controllers.compiled`) can call the same law
on the same vectors. ``law_code`` (the module's ``LAW_CODE``) names the law there.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from controllers.base import ControllerModel, SteeringCommand
from controllers.feedforward import pack_model


class LawController:
    """Base of the built-in controllers (see the module docstring)."""

    diagnostic_names: tuple[str, ...] = ()
    law_code: int = -1

    def __init__(self, model: ControllerModel, gains, gain_values: Sequence[float], state_size: int) -> None:
        self.model = model
        self.gains = gains
        self.law_gains = np.array(gain_values, dtype=float)
        self.law_model = pack_model(model)
        self.law_state = np.zeros(state_size)
        self.law_diagnostics = np.zeros(len(self.diagnostic_names))

    def reset(self) -> None:
        """Clear the law's integrators."""
        self.law_state[:] = 0.0

    def command(self, steer: float) -> SteeringCommand:
        """The command of ``steer`` [rad] with the diagnostics the law wrote."""
        return SteeringCommand(steer, dict(zip(self.diagnostic_names, self.law_diagnostics.tolist())))
