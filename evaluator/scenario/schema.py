"""The JSON Schema (draft 2020-12) of ``scenario.yaml``.

:func:`evaluator.scenario.scenario.load_scenario` validates a file against it first, so that
every structural problem (an unknown or missing key, a wrong type, a number out of bounds) is
one line in the style of campaign files, ``FILE: key.path: what is wrong; allowed: ...``
(:func:`evaluator.schemas.schema_violation`); the loader then checks what a schema cannot
express (files that exist, one kind of network source, options the evaluator sets itself,
friction zones on the route, a lateral offset whose positions increase). The format is
described in :mod:`evaluator.scenario.scenario`.
"""

from __future__ import annotations

from typing import Any

from evaluator.schemas import MU, number, speed_profile_schema

SOURCE_KINDS = {
    "plain": ({"nodes", "edges"}, {"connections", "traffic_lights", "types"}),
    "osm": ({"osm"}, {"types"}),
    "opendrive": ({"opendrive"}, {"types"}),
}
"""Source kind -> (required files, optional files) under ``sources``."""
MIN_CURVATURE_WINDOW, MAX_CURVATURE_WINDOW = 1.0, 200.0
"""Bounds of ``curvature_window`` [m]."""

_TEXT = {"type": "string", "minLength": 1, "pattern": r"\S", "description": "a non-empty string"}
_WORDS = {"type": "array", "items": {"type": ["string", "number"]}, "description": "a list of strings"}


def _object(properties: dict[str, Any], required: tuple[str, ...] = (), description: str = "") -> dict[str, Any]:
    schema = {"type": "object", "additionalProperties": False, "properties": properties}
    if required:
        schema["required"] = list(required)
    return {**schema, "description": description} if description else schema


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of ``scenario.yaml``."""
    files = sorted(set().union(*(required | optional for required, optional in SOURCE_KINDS.values())))
    zone = _object({"edge": _TEXT, "from": number(minimum=0, description="a route arc length >= 0 m"),
                    "to": number(description="a route arc length [m] after 'from'"), "mu": MU},
                   ("mu",), "a zone {edge, mu} or {from, to, mu}")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "lateval scenario",
        "description": "A road scenario: SUMO network, ego route, end, speed profile, friction (scenario.yaml).",
        **_object({
            "description": _TEXT,
            "network": _TEXT,
            "sources": _object({**{name: _TEXT for name in files}, "netconvert_options": _WORDS},
                               description="the network's sources: nodes + edges (plain XML), osm or opendrive"),
            "traffic": {"type": "array", "items": _TEXT, "description": "a list of SUMO route files"},
            "ego": _object({"route": {"type": "array", "minItems": 1, "items": {"type": ["string", "number"]},
                                      "description": "the ego's edges in driving order"},
                            "start_lane": {"type": "integer", "minimum": 0, "default": 0},
                            "start_position": number(minimum=0, default=0.0)}, ("route",)),
            "end": _object({"route_end": {"type": "boolean", "default": False},
                            "duration": number(exclusiveMinimum=0)},
                           description="route_end: true, a duration [s] or both"),
            "speed_profile": speed_profile_schema(),
            "friction": _object({"default": {**MU, "default": 1.0},
                                 "zones": {"type": "array", "items": zone, "description": "a list of zones"}}),
            "lateral_offset": _object({"points": {"type": "array", "minItems": 1, "description": "[s, offset] pairs [m]",
                                                  "items": {"type": "array", "minItems": 2, "maxItems": 2,
                                                            "items": number()}}}, ("points",)),
            "curvature_window": number(minimum=MIN_CURVATURE_WINDOW, maximum=MAX_CURVATURE_WINDOW),
            "sumo_options": _WORDS,
        }, ("description", "network", "ego", "end", "speed_profile")),
    }
