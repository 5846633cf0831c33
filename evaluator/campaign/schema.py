"""Campaign files: their JSON Schema and :func:`load_campaign`.

A campaign file (YAML, format in ``docs/CAMPAIGN.md``) names the axes of a sweep (the table
:data:`evaluator.campaign.axes.AXES`), with ``exclude`` and ``include`` rules or an explicit
list of ``cases``, and the settings every run shares. It is validated once, at load: first
against the JSON Schema of :func:`campaign_schema` (draft 2020-12, the single description of
the format, which ``evaluate schema`` writes for editors; the values of omitted keys are its
``default`` annotations), then by the checks a schema cannot express
(:mod:`evaluator.campaign.parser`). Every problem is a :class:`~evaluator.errors.ConfigError`
of one line, ``FILE: key.path: what is wrong; allowed: ...`` (:mod:`evaluator.campaign.messages`).
The values it produces are the classes of :mod:`evaluator.campaign.values`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from evaluator import defaults
from evaluator.campaign.axes import AXES, object_schema
from evaluator.campaign.campaign import Campaign
from evaluator.campaign.criteria import criteria_schema
from evaluator.campaign.envelope_search import search_schema
from evaluator.campaign.messages import read_yaml, validate
from evaluator.campaign.parser import Parser
from evaluator.campaign.values import Execution, InitialOffset, Rates
from evaluator.cosim.loop import RunLimits
from evaluator.kpi import KPIS, KpiSettings
from evaluator.schemas import POSITIVE, number, speed_profile_schema

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.+%-]*$"
MAX_DURATION = 86400
MAX_INITIAL_OFFSET = 3
EXECUTION_MODES = ("local", "dask")
LIMIT_FIELDS = ("max_lateral_error", "max_heading_error", "desync_threshold")
"""Fields of :class:`RunLimits` a campaign sets under ``limits`` (``wall_time`` is
``execution.time_limit``)."""


def _axis_properties() -> dict[str, Any]:
    """The top-level key of each axis that declares one, with the value of an omitted key."""
    properties = {}
    for axis in AXES:
        if axis.schema is not None:
            properties[axis.key] = axis.schema if axis.default is None else {**axis.schema, "default": axis.default}
    return properties


def campaign_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a campaign file."""
    labels = {axis.name: axis.label_schema for axis in AXES}
    defs = {
        "name": {"type": "string", "pattern": NAME_PATTERN,
                 "description": "a name: letters, digits and _ . + % - (starting with a letter or digit)"},
        "speed_profile": speed_profile_schema(),
        "case": {"type": "object", "description": "one value per axis; an omitted axis takes its first value",
                 "minProperties": 1, "additionalProperties": False, "properties": labels},
    }
    rule_values = {key: {"oneOf": [label, {"type": "array", "minItems": 1, "items": label}]}
                   for key, label in labels.items()}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "lateval campaign",
        "description": "A sweep of lateral-controller runs on SUMO scenarios (docs/CAMPAIGN.md).",
        "type": "object",
        "additionalProperties": False,
        "required": ["name", "scenarios", "controllers"],
        "$defs": defs,
        "properties": {
            "name": {"$ref": "#/$defs/name"},
            "description": {"type": "string", "default": ""},
            "plugins": {"type": "array", "items": {"type": "string"}, "uniqueItems": True, "default": [],
                        "description": "controller plug-in modules to import (they call controllers.registry.register)"},
            **_axis_properties(),
            "exclude": {"type": "array", "description": "rules: axis -> value or list of values", "default": [],
                        "items": {"type": "object", "minProperties": 1, "additionalProperties": False,
                                  "properties": rule_values}},
            "include": {"type": "array", "items": {"$ref": "#/$defs/case"}, "default": []},
            "cases": {"type": "array", "description": "an explicit list of runs instead of the product",
                      "minItems": 1, "items": {"$ref": "#/$defs/case"}},
            "duration": number(exclusiveMinimum=0, maximum=MAX_DURATION, description="[s], overrides the scenarios'"),
            "evaluation_window": {"type": "array", "minItems": 2, "maxItems": 2,
                                  "prefixItems": [number(minimum=0), {"type": "number"}],
                                  "description": "KPI window [t_start, t_end] in s; t_end may be .inf"},
            "kpi": object_schema(KpiSettings, lambda f: {"type": "integer", "minimum": 1} if f.type == "int" else POSITIVE),
            "rates": object_schema(Rates, lambda f: number(exclusiveMinimum=0, maximum=1)),
            "initial": object_schema(InitialOffset, lambda f: number(minimum=-MAX_INITIAL_OFFSET, maximum=MAX_INITIAL_OFFSET)
                                     if f.name == "lateral_offset" else number(minimum=-1.5, maximum=1.5),
                                     description="start off the path: lateral_offset [m] (left positive), heading_error [rad]"),
            "limits": object_schema(RunLimits, lambda f: POSITIVE, LIMIT_FIELDS),
            "traffic_aware": {"type": "boolean", "default": False},
            "max_runs": {"type": "integer", "minimum": 1, "default": defaults.MAX_RUNS,
                         "description": "most runs the campaign may expand to (a size guard; raise it for a bigger one)"},
            "execution": object_schema(Execution, lambda f: _EXECUTION[f.name]),
            "criteria": criteria_schema(KPIS),
            "search": search_schema(),
            "pass": {**criteria_schema(KPIS), "description": "evaluate envelope: KPI bounds of a passing run "
                                                             "(min_* KPIs: at least the number, others: at most); "
                                                             "a run passes when its status is ok and it meets them"},
            "scenario_paths": {"type": "array", "items": {"type": "string"}, "default": [],
                               "description": "folders of scenario folders searched by name before "
                                              "LATEVAL_SCENARIOS and the catalogue (relative to this file)"},
        },
    }


_EXECUTION = {
    "mode": {"enum": list(EXECUTION_MODES)},
    "jobs": {"type": "integer", "minimum": 1},
    "scheduler": {"type": "string", "description": "Dask scheduler address, e.g. tcp://host:8786"},
    "time_limit": POSITIVE,
}
"""The keys of ``execution`` (the fields of :class:`~evaluator.campaign.values.Execution`)."""


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file; ConfigError (one line) on any problem."""
    file = Path(path)
    data = read_yaml(file)
    schema = campaign_schema()
    validate(data, schema, file)
    return Parser(file, data, schema).campaign()

