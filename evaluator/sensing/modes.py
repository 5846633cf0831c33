"""The sensing modes (:mod:`evaluator.sensing.sensors`), importable without numpy."""

SENSING_MODES = ("ideal", "noisy", "estimated")
