"""Shared test set-up: the shipped scenario catalogue, and no user scenario folders.

The tests name the shipped scenarios explicitly, and a user's ``LATEVAL_SCENARIOS`` is
removed for every test, so scenarios a user adds (there or in ``./sumo_nets``) neither shadow
the catalogue's nor get tested.
"""

import re

import pytest

from evaluator.scenario.scenario import SCENARIOS_ENV

CATALOGUE = ("double_lane_change", "highway_curves", "icy_patch", "osm_motorway", "osm_raceway", "paper_circuit",
             "straight", "urban_junction")
"""The shipped scenarios."""


@pytest.fixture(autouse=True)
def no_user_scenario_folders(monkeypatch):
    monkeypatch.delenv(SCENARIOS_ENV, raising=False)


def without_splits(edges_xml: str) -> str:
    """A plain-XML edge file's text without its ``<split>`` elements (the edges as one piece each)."""
    return re.sub(r'"\s*>\s*</edge>', '"/>', re.sub(r"\s*<split [^>]*/>", "", edges_xml))
