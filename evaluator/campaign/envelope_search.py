"""The ``search:`` and ``pass:`` keys of a campaign: what ``evaluate envelope`` searches.

``search: {axis: mu, low: 0.05, high: 1.0, tolerance: 0.01}`` (read into
:class:`~evaluator.campaign.values.Search`) names one value the envelope searches between ``low`` and ``high`` to ``tolerance`` (a coarse scan of ``points`` values,
then bisection; :mod:`evaluator.envelope.bisection`), for every cell of the other axes.
:data:`SEARCH_AXES` is the one table of the values that can be searched: each says which
campaign key would otherwise set it (a campaign may not set it both ways), which case axes it
fills, the bounds of a value, and how a value becomes the case and settings of a run, so that
a probe is the run a plain campaign with that value has (same run id):

- ``mu``: a uniform road friction known to the controller, as the friction table entry
  ``{mu_0.35: 0.35}`` (``known_to_controller`` true, the default of a table);
- ``speed``: a constant speed [m/s], as the speed profile ``{speed_25.0: {type: constant, speed: 25.0}}``;
- ``offset``: the initial lateral offset [m] (left positive), as ``initial: {lateral_offset: 0.3}``;
- ``model_error.Cf`` (also ``Cr``, ``m``, ``Iz``): a multiplier on that parameter of the
  controller's model, as the model error ``{Cf_0.6: {Cf: 0.6}}``.

``pass:`` bounds KPIs as ``criteria:`` does (:mod:`evaluator.campaign.criteria`); a run passes
when its status is ``ok`` and its KPIs are within the bounds. Neither key is part of any run id.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

from evaluator.campaign.axes import MAX_MULTIPLIER, Case
from evaluator.campaign.campaign import Campaign
from evaluator.campaign.values import DEFAULT_POINTS, FrictionCondition, ModelError, SpeedChoice
from evaluator.schemas import MU, number
from evaluator.speed import parse_speed_profile
from evaluator.vehicle.params import MODEL_ERROR_FIELDS

MAX_POINTS = 50
MAX_OFFSET = 3.0
"""Largest |initial lateral offset| [m] (as ``initial.lateral_offset``)."""
MAX_SPEED = 70.0
"""Largest searched constant speed [m/s]."""


@dataclass(frozen=True)
class SearchAxis:
    """A value the envelope can search.

    Attributes
    ----------
    name : the ``search.axis`` value.
    key : the campaign key (``head.field`` for a field of one) that sets the value otherwise
        (refused beside the search).
    case_axes : the case fields the value fills (rules and cases may not name them).
    value_schema : JSON schema of one value (its bounds, for ``low`` and ``high``).
    unit : the value's unit, for tables and figures.
    run : ``(case, campaign, value) -> (case, campaign)`` of the probe at ``value``.
    """

    name: str
    key: str
    case_axes: tuple[str, ...]
    value_schema: dict[str, Any]
    unit: str
    run: Callable[[Case, Campaign, float], tuple[Case, Campaign]]


def value_name(prefix: str, value: float) -> str:
    """The name a probe's value has in its axis (``mu_0.35``), which is part of the run id:
    a plain campaign reproduces the run under that name."""
    return f"{prefix}_{value!r}"


def _mu(case: Case, campaign: Campaign, value: float) -> tuple[Case, Campaign]:
    return dataclasses.replace(case, friction=FrictionCondition(value_name("mu", value), value), mu_known=True), campaign


def _speed(case: Case, campaign: Campaign, value: float) -> tuple[Case, Campaign]:
    profile = parse_speed_profile({"type": "constant", "speed": value}, f"{campaign.file}: search")
    return dataclasses.replace(case, speed_profile=SpeedChoice(value_name("speed", value), profile)), campaign


def _offset(case: Case, campaign: Campaign, value: float) -> tuple[Case, Campaign]:
    settings = campaign.settings
    initial = dataclasses.replace(settings.initial, lateral_offset=value)
    return case, dataclasses.replace(campaign, settings=dataclasses.replace(settings, initial=initial))


def _model_error(field: str) -> Callable[[Case, Campaign, float], tuple[Case, Campaign]]:
    def run(case: Case, campaign: Campaign, value: float) -> tuple[Case, Campaign]:
        return dataclasses.replace(case, model_error=ModelError(value_name(field, value), ((field, value),))), campaign

    return run


SEARCH_AXES: dict[str, SearchAxis] = {axis.name: axis for axis in (
    SearchAxis("mu", "friction", ("friction", "mu_known"), MU, "-", _mu),
    SearchAxis("speed", "speed_profiles", ("speed_profile",),
               number(exclusiveMinimum=0, maximum=MAX_SPEED, description=f"a speed in (0, {MAX_SPEED:g}] m/s"),
               "m/s", _speed),
    SearchAxis("offset", "initial.lateral_offset", (), number(minimum=-MAX_OFFSET, maximum=MAX_OFFSET,
                                               description=f"a lateral offset in [-{MAX_OFFSET:g}, {MAX_OFFSET:g}] m"),
               "m", _offset),
    *(SearchAxis(f"model_error.{field}", "model_errors", ("model_error",),
                 number(exclusiveMinimum=0, maximum=MAX_MULTIPLIER,
                        description=f"a multiplier in (0, {MAX_MULTIPLIER}]"), "-", _model_error(field))
      for field in MODEL_ERROR_FIELDS),
)}
"""Every searchable value, by its ``search.axis`` name."""


def search_schema() -> dict[str, Any]:
    """JSON schema of ``search:`` (the bounds of ``low`` and ``high``, which depend on the
    axis, are checked by the parser)."""
    return {"type": "object", "additionalProperties": False, "required": ["axis", "low", "high", "tolerance"],
            "description": "the value evaluate envelope searches for every cell of the other axes",
            "properties": {
                "axis": {"enum": list(SEARCH_AXES)},
                "low": number(description="lower end of the range, in the axis's unit"),
                "high": number(description="upper end of the range, in the axis's unit"),
                "tolerance": number(exclusiveMinimum=0, description="width of the final bracket, in the axis's unit"),
                "points": {"type": "integer", "minimum": 3, "maximum": MAX_POINTS, "default": DEFAULT_POINTS,
                           "description": "values of the coarse scan, low and high included"},
            }}
