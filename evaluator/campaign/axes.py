"""The campaign axes, each described once.

:data:`AXES` is the one table of the swept axes (as :data:`evaluator.kpi.KPIS` is of the
KPIs). Each :class:`AxisDef` names its case field, the campaign-file key its values come from,
the JSON-schema fragment of that key (with the value an omitted key takes), how the parser
turns the file value into axis values, what a case may name beyond the file's values (the
built-ins), its position in the product, its ``kpis.csv`` columns, its entry in the
manifest's ``axes`` and the :class:`~evaluator.cosim.loop.RunConfig` fields it sets.
Everything else is derived from the table: the :class:`Case` and :class:`Axes` records,
:data:`CASE_KEYS`, the schema's top-level axis keys and its rule and case branches
(:mod:`evaluator.campaign.schema`), the parser's axis loop (:mod:`evaluator.campaign.parser`),
the expansion order and axis columns (:mod:`evaluator.campaign.expand`), the manifest's axes
(:mod:`evaluator.campaign.store`) and the report's axes (:mod:`evaluator.report.results`).
``docs/ADDING_AN_AXIS.md`` walks through adding one.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Protocol, Sequence

from controllers.registry import controller_names, gains_class, make_gains
from evaluator import defaults
from evaluator.campaign.values import (NOMINAL, SCENARIO_OWN, ControllerVariant, FrictionCondition, ModelError,
                                       PlantVariant, ScenarioRef, SensingVariant, SpeedChoice, axis_label,
                                       scenario_digest, typed)
from evaluator.errors import ConfigError
from evaluator.campaign.preflight import checked_scenario
from evaluator.scenario import Scenario, load_scenario, scenario_index, scenario_names
from evaluator.schemas import MU, POSITIVE, number
from evaluator.sensing.modes import SENSING_MODES
from evaluator.sensing.sensors import SensorNoise
from evaluator.speed import SpeedProfile, parse_speed_profile
from evaluator.vehicle.actuator import DEFAULT_TIME_CONSTANT, ActuatorParams
from evaluator.vehicle.model_codes import PLANT_MODELS
from evaluator.vehicle.params import MODEL_ERROR_FIELDS, PRESETS, MagicFormulaShape

MAX_SEED = 2**31 - 1
MAX_MULTIPLIER = 10
NAME_REF = {"$ref": "#/$defs/name"}
"""A name (the schema's ``$defs/name``): variants, table entries, the campaign."""


class Context(Protocol):
    """What an axis's parser needs from the campaign parser (:class:`evaluator.campaign.parser.Parser`)."""

    file: Path
    scenario_paths: tuple[Path, ...]
    """Folders searched for scenario names first (the campaign's ``scenario_paths``)."""

    def fail(self, key: str, what: str, allowed: str | None = None) -> ConfigError: ...

    def wrapped(self, key: str, build: Callable[[], Any]) -> Any: ...

    def unique(self, key: str, values: list[Any]) -> tuple[Any, ...]: ...


@dataclass(frozen=True)
class AxisDef:
    """One swept axis.

    Attributes
    ----------
    name : the case field, the key of rules and cases, the ``kpis.csv`` column.
    value_type : the type of one value (the annotation of the :class:`Case` field).
    key : the campaign-file key the values are read from.
    schema : JSON schema of ``key`` (None when another axis's ``key`` declares it).
    default : the file value of an omitted ``key`` (written into the schema as ``default``).
    parse : ``(context, file value) -> values`` of the axis, in file order.
    label_schema : JSON schema of a value's label in rules and cases.
    builtin : ``(context, label, key path) -> value`` a case may name without the file
        defining it, or None.
    builtin_text : what ``builtin`` accepts, in words, for the error message.
    expansion : position in the product (0 outermost; the seed innermost).
    columns : the ``kpis.csv`` columns of the axis: (column, value -> cell).
    manifest : (key, values -> description) of the manifest's ``axes`` entry, or None (the
        seeds are the manifest's own ``seeds``).
    run_fields : value -> the :class:`~evaluator.cosim.loop.RunConfig` fields it sets (the
        car's axes, which combine, are resolved by :func:`evaluator.campaign.execute.run_config`).
    file_order : whether the report orders the values as the campaign file lists them (the
        manifest's entry), rather than sorted.
    """

    name: str
    value_type: str
    key: str
    schema: dict[str, Any] | None
    default: Any
    parse: Callable[[Context, Any], tuple[Any, ...]]
    label_schema: dict[str, Any]
    builtin: Callable[[Context, Any, str], Any]
    builtin_text: str
    expansion: int
    columns: tuple[tuple[str, Callable[[Any], Any]], ...]
    manifest: tuple[str, Callable[[list[Any]], Any]] | None
    run_fields: Callable[[Any], dict[str, Any]] | None = None
    file_order: bool = False


def _list(item: dict[str, Any], description: str, unique: bool = False) -> dict[str, Any]:
    schema = {"type": "array", "description": description, "minItems": 1, "items": item}
    return {**schema, "uniqueItems": True} if unique else schema


def _variants(kind: str, plain: dict[str, Any], plain_description: str, extra: dict[str, Any],
              description: str) -> dict[str, Any]:
    """A list whose entries are each a plain ``kind`` value or a variant ``{name, kind, *extra}``."""
    variant = {"type": "object", "description": f"a variant {{name, {kind}, {', '.join(extra)}}}", "required": [kind],
               "additionalProperties": False, "properties": {"name": NAME_REF, kind: plain, **extra}}
    return _list({"oneOf": [{**plain, "description": plain_description}, variant]}, description)


def _named_table(value: dict[str, Any], description: str) -> dict[str, Any]:
    return {"type": "object", "description": description, "minProperties": 1,
            "propertyNames": NAME_REF, "additionalProperties": value}


def object_schema(cls: type, value: Callable[[dataclasses.Field], dict[str, Any]], names: Iterable[str] | None = None,
                  description: str = "") -> dict[str, Any]:
    """An object schema with one property per field of the dataclass ``cls`` (or ``names``),
    each with the field's default as ``default``."""
    chosen = [f for f in dataclasses.fields(cls) if names is None or f.name in names]
    properties = {}
    for f in chosen:
        properties[f.name] = value(f)
        if f.default is not dataclasses.MISSING and isinstance(f.default, (int, float, str, bool)):
            properties[f.name] = {**properties[f.name], "default": f.default}
    schema = {"type": "object", "additionalProperties": False, "properties": properties}
    return {**schema, "description": description} if description else schema


OWN = {"const": SCENARIO_OWN, "description": f"{SCENARIO_OWN!r} (the scenario's own)"}


# ------------------------------------------------------------------ scenario


@functools.lru_cache(maxsize=16)
def cached_scenario(source: str) -> Scenario:
    """The scenario at ``source``, loaded once per process (it keeps its network and
    reference path, which are the expensive parts)."""
    return load_scenario(source)


def _scenario(context: Context, value: str, key: str) -> ScenarioRef:
    catalogue = scenario_names(search=context.scenario_paths)
    candidate = Path(value) if Path(value).is_absolute() else context.file.parent / value
    if value in catalogue and "/" not in value:
        source: str | Path = scenario_index(context.scenario_paths)[value]
    elif candidate.is_file() or (candidate / "scenario.yaml").is_file():
        source = candidate
    else:
        raise context.fail(key, f"unknown scenario {value!r}",
                           f"{', '.join(catalogue) or 'no catalogue scenario'}, or a scenario folder "
                           f"(relative to the campaign file)")
    scenario = context.wrapped(key, lambda: checked_scenario(source))
    return ScenarioRef(scenario.name, str(scenario.file), scenario_digest(scenario))


SCENARIO = AxisDef(
    name="scenario", value_type="ScenarioRef", key="scenarios",
    schema=_list({"type": "string"}, "catalogue names or scenario folders (relative to this file)", unique=True),
    default=None,
    parse=lambda c, value: c.unique("scenarios", [_scenario(c, v, f"scenarios[{i}]") for i, v in enumerate(value)]),
    label_schema={"type": "string"},
    builtin=_scenario, builtin_text="a scenario",
    expansion=0, columns=(("scenario", axis_label),),
    manifest=("scenarios", lambda values: {ref.name: ref.source for ref in values}),
    run_fields=lambda ref: {"scenario": cached_scenario(ref.source)},
    file_order=True,
)


# ------------------------------------------------------------------ controller


def _controller(context: Context, value: str | Mapping[str, Any], key: str) -> ControllerVariant:
    spec = {"controller": value} if isinstance(value, str) else value
    name = spec["controller"]
    if name not in controller_names():
        raise context.fail(f"{key}.controller" if isinstance(value, Mapping) else key,
                           f"unknown controller {name!r}", ", ".join(controller_names()) + " (and plug-ins)")
    gains = dict(spec.get("gains", {}))
    context.wrapped(f"{key}.gains", lambda: make_gains(name, gains))  # gain names and values checked
    resolved = typed(gains_class(name), gains)
    return ControllerVariant(spec.get("name", name), name, tuple(sorted((gain, getattr(resolved, gain)) for gain in gains)))


CONTROLLER = AxisDef(
    name="controller", value_type="ControllerVariant", key="controllers",
    schema=_variants("controller", {"type": "string"}, "a registered controller with its default gains",
                     {"gains": {"type": "object", "additionalProperties": {"type": "number"}}},
                     "registered controllers or variants"),
    default=None,
    parse=lambda c, value: c.unique("controllers", [_controller(c, v, f"controllers[{i}]") for i, v in enumerate(value)]),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: _controller(c, label, key) if label in controller_names() else None,
    builtin_text="a registered controller",
    expansion=8, columns=(("controller", axis_label),),
    manifest=("controllers", lambda values: {v.name: {"controller": v.controller, "gains": dict(v.gains)}
                                             for v in values}),
    run_fields=lambda variant: {"controller": variant.controller, "gains": dict(variant.gains)},
    file_order=True,
)


# ------------------------------------------------------------------ vehicle and plant (the truth)


VEHICLE = AxisDef(
    name="vehicle", value_type="str", key="vehicles",
    schema=_list({"enum": sorted(PRESETS)}, "vehicle presets (the truth)", unique=True),
    default=[defaults.VEHICLE],
    parse=lambda c, value: tuple(value),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: label if label in PRESETS else None, builtin_text="a vehicle preset",
    expansion=1, columns=(("vehicle", axis_label),),
    manifest=("vehicles", list),
    file_order=True,
)


def _plant(value: str | Mapping[str, Any]) -> PlantVariant:
    if isinstance(value, str):
        return PlantVariant(value, value)
    actuator = value.get("actuator", "vehicle")
    name = value.get("name", value["model"])
    tyre = value.get("tyre")
    tyre = None if tyre is None else MagicFormulaShape(C=float(tyre["C"]), E=float(tyre["E"]))
    if actuator == "ideal":
        ideal = ActuatorParams.ideal()
        return PlantVariant(name, value["model"], ideal.time_constant, ideal.rate_max, ideal.angle_max, tyre)
    if actuator == "vehicle":
        return PlantVariant(name, value["model"], tyre=tyre)
    return PlantVariant(name, value["model"], float(actuator.get("time_constant", DEFAULT_TIME_CONSTANT)),
                        *(None if actuator.get(k) is None else float(actuator[k]) for k in ("rate_max", "angle_max")),
                        tyre)


PLANT = AxisDef(
    name="plant", value_type="PlantVariant", key="plants",
    schema=_variants("model", {"enum": list(PLANT_MODELS)}, "a plant model with the vehicle's actuator", {
        "actuator": {"oneOf": [
            {"enum": ["vehicle", "ideal"],
             "description": "vehicle: the vehicle's steering limits and a lag; ideal: no lag, no limits"},
            object_schema(ActuatorParams, lambda f: number(minimum=0) if f.name == "time_constant" else POSITIVE,
                          description="lag [s] and limits [rad/s], [rad]; omitted limits are the vehicle's"),
        ]},
        "tyre": {"type": "object", "additionalProperties": False, "required": ["C", "E"],
                 "description": "Magic Formula shape C in [1, 2) and curvature E <= 1 of both axles",
                 "properties": {"C": number(minimum=1, exclusiveMaximum=2), "E": number(maximum=1)}},
    }, "plant models or variants"),
    default=[defaults.PLANT],
    parse=lambda c, value: c.unique("plants", [_plant(v) for v in value]),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: PlantVariant(label, label) if label in PLANT_MODELS else None,
    builtin_text="a plant model",
    expansion=2, columns=(("plant", axis_label),),
    manifest=("plants", lambda values: {v.name: {"model": v.model, "time_constant": v.time_constant,
                                                 "rate_max": v.rate_max, "angle_max": v.angle_max} for v in values}),
    file_order=True,
)


# ------------------------------------------------------------------ friction and what the controller knows of it


def _friction(context: Context, value: str | Mapping[str, Any]) -> tuple[FrictionCondition, ...]:
    if value == SCENARIO_OWN:
        return (FrictionCondition(SCENARIO_OWN, None),)
    return tuple(FrictionCondition(name, None if mu == SCENARIO_OWN else float(mu)) for name, mu in value["table"].items())


def _mu_known(context: Context, value: str | Mapping[str, Any]) -> tuple[bool, ...]:
    if value == SCENARIO_OWN:
        return (False,)
    known = value.get("known_to_controller", True)
    return tuple(known) if isinstance(known, list) else (known,)


def assumed_mu(friction: str | Mapping[str, Any]) -> float:
    """Friction the controller assumes when it does not know the road's [-] (``friction.assumed_mu``)."""
    return defaults.ROAD_MU if friction == SCENARIO_OWN else float(friction.get("assumed_mu", defaults.ROAD_MU))


FRICTION = AxisDef(
    name="friction", value_type="FrictionCondition", key="friction",
    schema={"oneOf": [
        OWN,
        {"type": "object", "description": "a friction table and what the controller knows of it",
         "additionalProperties": False, "required": ["table"],
         "properties": {
             "table": _named_table({"oneOf": [MU, OWN]}, "road conditions: name -> mu, or 'scenario'"),
             "known_to_controller": {"oneOf": [{"type": "boolean"}, _list({"type": "boolean"},
                                                                          "a list of true and false (an axis)",
                                                                          unique=True)], "default": True},
             "assumed_mu": {**MU, "default": defaults.ROAD_MU},
         }},
    ]},
    default=SCENARIO_OWN,
    parse=_friction,
    label_schema={"type": "string"},
    builtin=lambda c, label, key: FrictionCondition(SCENARIO_OWN, None) if label == SCENARIO_OWN else None,
    builtin_text=repr(SCENARIO_OWN),
    expansion=4,
    columns=(("friction", axis_label), ("mu", lambda condition: math.nan if condition.mu is None else condition.mu)),
    manifest=("friction", lambda values: {c.name: c.mu for c in values}),
    run_fields=lambda condition: {"mu": condition.mu},
    file_order=True,
)

MU_KNOWN = AxisDef(
    name="mu_known", value_type="bool", key="friction", schema=None, default=SCENARIO_OWN,
    parse=_mu_known,
    label_schema={"type": "boolean"},
    builtin=lambda c, label, key: label, builtin_text="true or false",
    expansion=5, columns=(("mu_known", axis_label),),
    manifest=("mu_known", list),
)


# ------------------------------------------------------------------ speed, the controller's model, sensing, seed


def _speed(context: Context, name: str, value: str | Mapping[str, Any]) -> SpeedChoice:
    if value == SCENARIO_OWN:
        return SpeedChoice(name, None)
    return SpeedChoice(name, parse_speed_profile(value, f"{context.file}: speed_profiles.{name}"))


def _profile(profile: SpeedProfile) -> dict[str, Any]:
    """The fields of a speed profile that apply to its type."""
    return {key: value for key, value in dataclasses.asdict(profile).items() if value not in (None, ())}


SPEED_PROFILE = AxisDef(
    name="speed_profile", value_type="SpeedChoice", key="speed_profiles",
    schema=_named_table({"oneOf": [OWN, {"$ref": "#/$defs/speed_profile"}]}, "name -> speed profile, or 'scenario'"),
    default={SCENARIO_OWN: SCENARIO_OWN},
    parse=lambda c, value: tuple(_speed(c, name, v) for name, v in value.items()),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: SpeedChoice(SCENARIO_OWN, None) if label == SCENARIO_OWN else None,
    builtin_text=repr(SCENARIO_OWN),
    expansion=6, columns=(("speed_profile", axis_label),),
    manifest=("speed_profiles", lambda values: {v.name: None if v.profile is None else _profile(v.profile)
                                                for v in values}),
    run_fields=lambda choice: {"speed": choice.profile},
    file_order=True,
)

MODEL_ERROR = AxisDef(
    name="model_error", value_type="ModelError", key="model_errors",
    schema=_named_table({"type": "object", "additionalProperties": False,
                         "properties": {name: number(exclusiveMinimum=0, maximum=MAX_MULTIPLIER)
                                        for name in MODEL_ERROR_FIELDS}},
                        "name -> multipliers of the controller model's parameters"),
    default={NOMINAL: {}},
    parse=lambda c, value: tuple(ModelError(name, tuple(sorted((field, float(factor)) for field, factor in v.items())))
                                 for name, v in value.items()),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: ModelError(NOMINAL) if label == NOMINAL else None, builtin_text=repr(NOMINAL),
    expansion=7, columns=(("model_error", axis_label),),
    manifest=("model_errors", lambda values: {e.name: dict(e.multipliers) for e in values}),
)


def _sensing(context: Context, value: str | Mapping[str, Any], key: str) -> SensingVariant:
    if isinstance(value, str):
        return SensingVariant(value, value)
    noise = context.wrapped(f"{key}.noise", lambda: typed(SensorNoise, value.get("noise", {})))
    return SensingVariant(value.get("name", value["mode"]), value["mode"], noise)


SENSING = AxisDef(
    name="sensing", value_type="SensingVariant", key="sensing",
    schema=_variants("mode", {"enum": list(SENSING_MODES)}, "a sensing mode with the default noise",
                     {"noise": object_schema(SensorNoise, lambda f: number() if "bias" in f.name else number(minimum=0))},
                     "sensing modes or variants"),
    default=[defaults.SENSING],
    parse=lambda c, value: c.unique("sensing", [_sensing(c, v, f"sensing[{i}]") for i, v in enumerate(value)]),
    label_schema={"type": "string"},
    builtin=lambda c, label, key: SensingVariant(label, label) if label in SENSING_MODES else None,
    builtin_text="a sensing mode",
    expansion=3, columns=(("sensing", axis_label),),
    manifest=("sensing", lambda values: {v.name: {"mode": v.mode, "noise": dataclasses.asdict(v.noise)} for v in values}),
    run_fields=lambda variant: {"sensing": variant.mode, "noise": variant.noise},
)

SEED = AxisDef(
    name="seed", value_type="int", key="seeds",
    schema=_list({"type": "integer", "minimum": 0, "maximum": MAX_SEED}, "run seeds", unique=True),
    default=[defaults.SEED],
    parse=lambda c, value: tuple(int(seed) for seed in value),
    label_schema={"type": "integer"},
    builtin=lambda c, label, key: int(label) if 0 <= label <= MAX_SEED else None,
    builtin_text=f"a seed 0 to {MAX_SEED}",
    expansion=9, columns=(("seed", axis_label),),
    manifest=None,
    run_fields=lambda seed: {"seed": seed},
)


# ------------------------------------------------------------------ the table and what is derived from it


AXES: tuple[AxisDef, ...] = (
    SCENARIO, CONTROLLER, VEHICLE, PLANT, FRICTION, MU_KNOWN, SPEED_PROFILE, MODEL_ERROR, SENSING, SEED,
)
"""Every axis, in the order of the case fields and the ``kpis.csv`` axis columns."""
AXIS_BY_NAME: dict[str, AxisDef] = {axis.name: axis for axis in AXES}
CASE_KEYS = tuple(axis.name for axis in AXES)
"""The axes a case or a rule names, in the order of :class:`Axes`."""
EXPANSION_ORDER = tuple(axis.name for axis in sorted(AXES, key=lambda axis: axis.expansion))
"""The product's axes, the first outermost (the runs of one condition and its controllers
sit together, the seed innermost)."""
AXIS_COLUMNS = tuple(column for axis in AXES for column, _ in axis.columns)
"""The axis columns of ``kpis.csv``, in column order."""
SORT_COLUMNS = tuple(column for name in EXPANSION_ORDER for column, _ in AXIS_BY_NAME[name].columns)
"""The axis columns in expansion order: how the report sorts runs and cells."""


def _record(name: str, field_type: Callable[[str], str], doc: str) -> type:
    """A frozen dataclass with one field per axis, defined in this module (so it pickles)."""
    cls = dataclasses.make_dataclass(name, [(axis.name, field_type(axis.value_type)) for axis in AXES], frozen=True)
    cls.__module__, cls.__doc__ = __name__, doc
    return cls


Case = _record("Case", lambda kind: kind, "One value of every axis (fields :data:`CASE_KEYS`): one run before "
                                          "the campaign-wide settings are added.")
Axes = _record("Axes", lambda kind: f"tuple[{kind}, ...]", "The values of every axis, in file order "
                                                          "(fields :data:`CASE_KEYS`).")


def axis_columns(case: Any) -> dict[str, Any]:
    """The axis cells of ``case`` in ``kpis.csv`` (:data:`AXIS_COLUMNS`)."""
    return {column: cell(getattr(case, axis.name)) for axis in AXES for column, cell in axis.columns}


def resolve_label(context: Context, axis: AxisDef, label: Any, key: str, defined: Sequence[Any]) -> Any:
    """The value of ``axis`` a case names by ``label``: one the campaign defines, else a built-in."""
    by_label = {axis_label(value): value for value in defined}
    if label in by_label:
        return by_label[label]
    found = axis.builtin(context, label, key)
    if found is None:
        listed = ", ".join(str(v) for v in byaxis_label)
        raise context.fail(key, f"{label!r} is not defined", f"{listed} or {axis.builtin_text}")
    return found
