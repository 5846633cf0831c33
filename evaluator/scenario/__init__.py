"""Road scenarios: ``sumo_nets/<name>/scenario.yaml``, building their networks, checking them
and adding new ones (``evaluate scenario ...``, ``evaluate scenarios``).

The names below are loaded on first use, so that the command line's parsers (which import
``evaluator.scenario.cli``) need neither numpy nor scipy."""

from __future__ import annotations

import importlib

__all__ = ["Scenario", "load_scenario", "scenario_index", "scenario_names"]


def __getattr__(name: str):
    if name in __all__:
        return getattr(importlib.import_module("evaluator.scenario.scenario"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
