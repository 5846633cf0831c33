"""Names and integer codes of the plant models (:mod:`evaluator.vehicle.plants`).

Kept apart from the compiled right-hand sides so that the command line can list the names
without importing numba.
"""

from __future__ import annotations

from evaluator.errors import ConfigError

LINEAR, NONLINEAR = 0, 1
PLANT_MODELS = {"linear": LINEAR, "nonlinear": NONLINEAR}
FILTER_TYRES = {LINEAR: "linear", NONLINEAR: "magic_formula"}
"""The tyre law of the Kalman filter (:mod:`evaluator.sensing.estimation`) for each plant
model code: the car's estimator models the kind of tyres the car has (the linear plant's are
the design model's, Tagne (1))."""


def plant_model_code(name: str) -> int:
    """Model code for ``name`` ('linear' or 'nonlinear')."""
    try:
        return PLANT_MODELS[name]
    except KeyError:
        raise ConfigError(f"unknown plant model {name!r}; allowed: {', '.join(PLANT_MODELS)}") from None
