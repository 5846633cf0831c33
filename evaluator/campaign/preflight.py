"""Checks made before any run: a campaign's scenarios load.

A broken scenario must be a one-line error (exit 2) when the campaign is loaded (so at
``evaluate validate`` too), not an ``error`` status in every one of its runs.
:func:`checked_scenario` loads a scenario the way a run does and raises
:class:`evaluator.errors.ScenarioError` unless every file it names exists, the network
parses, the ego route connects, the reference path builds, the start lies on the first lane,
the friction zones resolve and the traffic files parse.
"""

from __future__ import annotations

from pathlib import Path

from evaluator.errors import ScenarioError
from evaluator.scenario import Scenario, load_scenario


def checked_scenario(source: str | Path) -> Scenario:
    """The scenario at ``source`` (a catalogue name, folder or ``scenario.yaml``), checked."""
    scenario = load_scenario(source)
    for path in (scenario.net_file, *scenario.route_files):
        if not Path(path).is_file():
            raise ScenarioError(f"{scenario.file}: names {path}, which does not exist")
    scenario.start_s()  # network -> route geometry -> reference path -> the start on the first lane
    scenario.friction_profile()
    scenario.traffic()
    return scenario
