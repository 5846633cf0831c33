"""Campaign files: the JSON Schema, the loader and the validated :class:`Campaign`.

A campaign file (YAML, format in ``docs/CAMPAIGN.md``) names the axes of a sweep: scenarios,
controller variants, vehicle presets, plant variants, a friction table, speed profiles, errors
of the controller's model, sensing variants and seeds, with ``exclude`` and ``include`` rules
or an explicit list of ``cases``. It is validated once, at load: first against the JSON Schema
of :func:`campaign_schema` (draft 2020-12, the single description of the format, which
``evaluate schema`` writes for editors), then by the checks a schema cannot express
(registered controllers and their gains, loadable scenarios, speed profiles, whole-number
step ratios, the names rules and cases refer to). Every problem is a :class:`ConfigError` of
one line: ``FILE: key.path: what is wrong; allowed: ...``.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import yaml

from controllers.registry import controller_names, gains_class, load_plugins, make_gains
from evaluator.cosim.loop import RunLimits
from evaluator.validation import whole_ratio
from evaluator.errors import ConfigError, EvaluatorError
from evaluator.kpi import KpiSettings
from evaluator.scenario import Scenario, load_scenario, scenario_names
from evaluator.validation import MAX_FRICTION
from evaluator.sensing.sensors import SENSING_MODES, SensorNoise
from evaluator.speed import PROFILE_TYPES, SpeedProfile, parse_speed_profile
from evaluator.vehicle.actuator import DEFAULT_TIME_CONSTANT, ActuatorParams
from evaluator.vehicle.params import DEFAULT_VEHICLE, MODEL_ERROR_FIELDS, PRESETS, MagicFormulaShape, VehicleParams
from evaluator.vehicle.plants import PLANT_MODELS
from evaluator.yamlfile import load_yaml

SCENARIO_OWN = "scenario"
"""The value that selects the scenario's own friction zones or speed profile."""
NOMINAL = "nominal"
"""The built-in model error: the controller's model is the truth."""
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.+%-]*$"
MAX_SEED = 2**31 - 1
MAX_MULTIPLIER = 10
MAX_DURATION = 86400
MAX_INITIAL_OFFSET = 3
CASE_KEYS = ("scenario", "controller", "vehicle", "plant", "friction", "mu_known", "speed_profile",
             "model_error", "sensing", "seed")
"""The axes a case or a rule names, in the order of :class:`Axes`."""
EXECUTION_MODES = ("local", "dask")
LIMIT_FIELDS = ("max_lateral_error", "max_heading_error", "desync_threshold")
"""Fields of :class:`RunLimits` a campaign sets under ``limits`` (``wall_time`` is
``execution.time_limit``)."""


# ------------------------------------------------------------------------------ the values


def scenario_digest(scenario: Scenario) -> str:
    """SHA-256 over the bytes of the files a scenario's runs read, in a fixed order."""
    digest = hashlib.sha256()
    for path in (scenario.file, scenario.net_file, *scenario.route_files):
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class ScenarioRef:
    """A scenario by ``name`` (its folder name), the ``source`` that loads it (the absolute
    path of its ``scenario.yaml``; not part of a run's identity) and the ``digest`` of its
    files (SHA-256 of ``scenario.yaml``, the network and the traffic files), so that editing
    a scenario changes the identity of its runs."""

    name: str
    source: str = dataclasses.field(compare=False)
    digest: str = ""


@dataclass(frozen=True)
class ControllerVariant:
    """A registered ``controller`` under the axis value ``name``, with gain overrides
    ``gains`` (pairs sorted by gain name)."""

    name: str
    controller: str
    gains: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class PlantVariant:
    """A plant ``model`` behind a steering actuator: lag ``time_constant`` [s], limits
    ``rate_max`` [rad/s] and ``angle_max`` [rad] (None: the vehicle's own limit); ``tyre``
    replaces the Magic Formula shape of both axles of the true vehicle (None: the preset's)."""

    name: str
    model: str
    time_constant: float = DEFAULT_TIME_CONSTANT
    rate_max: float | None = None
    angle_max: float | None = None
    tyre: MagicFormulaShape | None = None

    def truth(self, vehicle: VehicleParams) -> VehicleParams:
        """The plant's vehicle: ``vehicle`` with this variant's tyre shape, if it has one."""
        if self.tyre is None:
            return vehicle
        return dataclasses.replace(vehicle, tyre_front=self.tyre, tyre_rear=self.tyre)

    def actuator(self, vehicle: VehicleParams) -> ActuatorParams:
        """The actuator of this variant on ``vehicle``."""
        return ActuatorParams(
            time_constant=self.time_constant,
            rate_max=vehicle.steer_rate_max if self.rate_max is None else self.rate_max,
            angle_max=vehicle.steer_max if self.angle_max is None else self.angle_max,
        )


@dataclass(frozen=True)
class FrictionCondition:
    """A road condition ``name`` with a uniform friction ``mu`` [-] (None: the scenario's
    own friction zones)."""

    name: str
    mu: float | None


@dataclass(frozen=True)
class SpeedChoice:
    """A speed ``profile`` under the axis value ``name`` (None: the scenario's own)."""

    name: str
    profile: SpeedProfile | None


@dataclass(frozen=True)
class ModelError:
    """Multipliers on fields of the controller's model of the car (pairs sorted by field),
    e.g. ``(("Cf", 0.6),)`` for "Cf -40 %"."""

    name: str
    multipliers: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class SensingVariant:
    """A sensing ``mode`` (one of ``SENSING_MODES``) with its ``noise``."""

    name: str
    mode: str
    noise: SensorNoise = SensorNoise()


@dataclass(frozen=True)
class Rates:
    """SUMO step, controller step and plant step [s]."""

    sumo_dt: float = 0.1
    control_dt: float = 0.01
    plant_dt: float = 0.001


@dataclass(frozen=True)
class InitialOffset:
    """Start of every run off the path: ``lateral_offset`` [m] (left positive) and
    ``heading_error`` [rad] of the centre of gravity."""

    lateral_offset: float = 0.0
    heading_error: float = 0.0


@dataclass(frozen=True)
class Execution:
    """How a campaign runs: ``mode`` local (process pool) or dask, ``jobs`` (None: all cores),
    the Dask ``scheduler`` address (None: a local Dask cluster of ``jobs`` workers) and the
    wall-clock ``time_limit`` of one run [s]."""

    mode: str = "local"
    jobs: int | None = None
    scheduler: str | None = None
    time_limit: float = RunLimits().wall_time


@dataclass(frozen=True)
class Axes:
    """The values of every axis, in file order (fields named as :data:`CASE_KEYS`)."""

    scenario: tuple[ScenarioRef, ...]
    controller: tuple[ControllerVariant, ...]
    vehicle: tuple[str, ...]
    plant: tuple[PlantVariant, ...]
    friction: tuple[FrictionCondition, ...]
    mu_known: tuple[bool, ...]
    speed_profile: tuple[SpeedChoice, ...]
    model_error: tuple[ModelError, ...]
    sensing: tuple[SensingVariant, ...]
    seed: tuple[int, ...]


@dataclass(frozen=True)
class Case:
    """One value of every axis: one run before the campaign-wide settings are added."""

    scenario: ScenarioRef
    controller: ControllerVariant
    vehicle: str
    plant: PlantVariant
    friction: FrictionCondition
    mu_known: bool
    speed_profile: SpeedChoice
    model_error: ModelError
    sensing: SensingVariant
    seed: int


def axis_label(value: Any) -> Any:
    """The value of an axis as rules and ``kpis.csv`` name it: the ``name`` of a named value,
    else the value itself (vehicle preset, bool, seed)."""
    return getattr(value, "name", value)


@dataclass(frozen=True)
class Rule:
    """An ``exclude`` rule: ``conditions`` pairs (axis, allowed labels); a case matches when
    each named axis has one of its labels."""

    conditions: tuple[tuple[str, tuple[Any, ...]], ...]

    def matches(self, case: Case) -> bool:
        """True when every condition holds for ``case``."""
        return all(axis_label(getattr(case, axis)) in labels for axis, labels in self.conditions)


@dataclass(frozen=True)
class RunSettings:
    """What every run of a campaign shares.

    Attributes
    ----------
    duration : run duration [s] overriding the scenarios' own, or None.
    evaluation_window : KPI window (t_start, t_end) [s], or None for the whole run.
    kpi : the KPI settings.   rates : the time steps.   initial : the start offset from the path.
    limits : divergence and desync limits; ``wall_time`` is ``execution.time_limit``.
    traffic_aware : whether the ego also keeps a safe gap to its SUMO leader.
    plugins : controller plug-in modules to import in every process that runs.
    """

    duration: float | None
    evaluation_window: tuple[float, float] | None
    kpi: KpiSettings
    rates: Rates
    initial: InitialOffset
    limits: RunLimits
    traffic_aware: bool
    plugins: tuple[str, ...]


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file.

    Attributes
    ----------
    name, description : from the file; ``name`` is the default output folder.
    file : the campaign file.
    axes : the value tables of the product.
    assumed_mu : friction the controller assumes when it does not know the road's [-].
    exclude, include : rules removing cases from the product, cases added after them.
    cases : the explicit list of cases that replaces the product, or None.
    settings : what every run shares.
    execution : where and how the runs execute (not part of any run's identity).
    """

    name: str
    description: str
    file: Path
    axes: Axes
    assumed_mu: float
    exclude: tuple[Rule, ...]
    include: tuple[Case, ...]
    cases: tuple[Case, ...] | None
    settings: RunSettings
    execution: Execution


# ------------------------------------------------------------------------------ the schema


def _number(**bounds: float) -> dict[str, Any]:
    return {"type": "number", **bounds}


def _fields(cls: type, value: Callable[[dataclasses.Field], dict[str, Any]], names: Iterable[str] | None = None,
            description: str = "") -> dict[str, Any]:
    """An object schema with one property per field of the dataclass ``cls`` (or ``names``)."""
    chosen = [f for f in dataclasses.fields(cls) if names is None or f.name in names]
    schema = {"type": "object", "additionalProperties": False,
              "properties": {f.name: value(f) for f in chosen}}
    return {**schema, "description": description} if description else schema


def _named_table(value: dict[str, Any], description: str) -> dict[str, Any]:
    return {"type": "object", "description": description, "minProperties": 1,
            "propertyNames": {"$ref": "#/$defs/name"}, "additionalProperties": value}


def _list(item: dict[str, Any], description: str, unique: bool = False) -> dict[str, Any]:
    schema = {"type": "array", "description": description, "minItems": 1, "items": item}
    return {**schema, "uniqueItems": True} if unique else schema


def campaign_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a campaign file."""
    positive = _number(exclusiveMinimum=0)
    mu = _number(exclusiveMinimum=0, maximum=MAX_FRICTION, description=f"friction coefficient in (0, {MAX_FRICTION}]")
    own = {"const": SCENARIO_OWN, "description": f"{SCENARIO_OWN!r} (the scenario's own)"}
    profile_keys = [f.name for f in dataclasses.fields(SpeedProfile)]
    scalar = {"seed": {"type": "integer"}, "mu_known": {"type": "boolean"}}
    rule_values = {key: {"oneOf": [scalar.get(key, {"type": "string"}),
                                   {"type": "array", "minItems": 1, "items": scalar.get(key, {"type": "string"})}]}
                   for key in CASE_KEYS}
    defs = {
        "name": {"type": "string", "pattern": NAME_PATTERN,
                 "description": "a name: letters, digits and _ . + % - (starting with a letter or digit)"},
        "speed_profile": {
            "type": "object", "description": "a speed profile (evaluator.speed)", "required": ["type"],
            "additionalProperties": False,
            "properties": {key: ({"enum": list(PROFILE_TYPES)} if key == "type" else
                                 {"type": "array", "items": {"type": "array", "minItems": 2, "maxItems": 2,
                                                             "items": {"type": "number"}}}
                                 if key == "points" else positive) for key in profile_keys},
        },
        "case": {"type": "object", "description": "one value per axis; an omitted axis takes its first value",
                 "minProperties": 1, "additionalProperties": False,
                 "properties": {key: scalar.get(key, {"type": "string"}) for key in CASE_KEYS}},
    }
    controller = {"oneOf": [
        {"type": "string", "description": "a registered controller with its default gains"},
        {"type": "object", "description": "a variant {name, controller, gains}", "required": ["controller"],
         "additionalProperties": False,
         "properties": {"name": {"$ref": "#/$defs/name"}, "controller": {"type": "string"},
                        "gains": {"type": "object", "additionalProperties": {"type": "number"}}}},
    ]}
    actuator = {"oneOf": [
        {"enum": ["vehicle", "ideal"],
         "description": "vehicle: the vehicle's steering limits and a lag; ideal: no lag, no limits"},
        _fields(ActuatorParams, lambda f: _number(minimum=0) if f.name == "time_constant" else positive,
                description="lag [s] and limits [rad/s], [rad]; omitted limits are the vehicle's"),
    ]}
    plant = {"oneOf": [
        {"enum": list(PLANT_MODELS), "description": "a plant model with the vehicle's actuator"},
        {"type": "object", "description": "a variant {name, model, actuator}", "required": ["model"],
         "additionalProperties": False,
         "properties": {"name": {"$ref": "#/$defs/name"}, "model": {"enum": list(PLANT_MODELS)},
                        "actuator": actuator,
                        "tyre": {"type": "object", "additionalProperties": False, "required": ["C", "E"],
                                 "description": "Magic Formula shape C in [1, 2) and curvature E <= 1 of both axles",
                                 "properties": {"C": _number(minimum=1, exclusiveMaximum=2),
                                                "E": _number(maximum=1)}}}},
    ]}
    sensing = {"oneOf": [
        {"enum": list(SENSING_MODES), "description": "a sensing mode with the default noise"},
        {"type": "object", "description": "a variant {name, mode, noise}", "required": ["mode"],
         "additionalProperties": False,
         "properties": {"name": {"$ref": "#/$defs/name"}, "mode": {"enum": list(SENSING_MODES)},
                        "noise": _fields(SensorNoise, lambda f: _number() if "bias" in f.name else _number(minimum=0))}},
    ]}
    friction = {"oneOf": [
        own,
        {"type": "object", "description": "a friction table and what the controller knows of it",
         "additionalProperties": False, "required": ["table"],
         "properties": {
             "table": _named_table({"oneOf": [mu, own]}, "road conditions: name -> mu, or 'scenario'"),
             "known_to_controller": {"oneOf": [{"type": "boolean"}, _list({"type": "boolean"}, "a list of true and false (an axis)", unique=True)]},
             "assumed_mu": mu,
         }},
    ]}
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
            "description": {"type": "string"},
            "plugins": {"type": "array", "items": {"type": "string"}, "uniqueItems": True,
                        "description": "controller plug-in modules to import (they call controllers.registry.register)"},
            "scenarios": _list({"type": "string"}, "catalogue names or scenario folders (relative to this file)",
                               unique=True),
            "controllers": _list(controller, "registered controllers or variants"),
            "vehicles": _list({"enum": sorted(PRESETS)}, "vehicle presets (the truth)", unique=True),
            "plants": _list(plant, "plant models or variants"),
            "friction": friction,
            "speed_profiles": _named_table({"oneOf": [own, {"$ref": "#/$defs/speed_profile"}]},
                                           "name -> speed profile, or 'scenario'"),
            "model_errors": _named_table(
                {"type": "object", "additionalProperties": False,
                 "properties": {name: _number(exclusiveMinimum=0, maximum=MAX_MULTIPLIER) for name in MODEL_ERROR_FIELDS}},
                "name -> multipliers of the controller model's parameters"),
            "sensing": _list(sensing, "sensing modes or variants"),
            "seeds": _list({"type": "integer", "minimum": 0, "maximum": MAX_SEED}, "run seeds", unique=True),
            "exclude": {"type": "array", "description": "rules: axis -> value or list of values",
                        "items": {"type": "object", "minProperties": 1, "additionalProperties": False,
                                  "properties": rule_values}},
            "include": {"type": "array", "items": {"$ref": "#/$defs/case"}},
            "cases": _list({"$ref": "#/$defs/case"}, "an explicit list of runs instead of the product"),
            "duration": _number(exclusiveMinimum=0, maximum=MAX_DURATION, description="[s], overrides the scenarios'"),
            "evaluation_window": {"type": "array", "minItems": 2, "maxItems": 2,
                                  "prefixItems": [_number(minimum=0), {"type": "number"}],
                                  "description": "KPI window [t_start, t_end] in s; t_end may be .inf"},
            "kpi": _fields(KpiSettings, lambda f: {"type": "integer", "minimum": 1} if f.type == "int" else positive),
            "rates": _fields(Rates, lambda f: _number(exclusiveMinimum=0, maximum=1)),
            "initial": _fields(InitialOffset, lambda f: _number(minimum=-MAX_INITIAL_OFFSET, maximum=MAX_INITIAL_OFFSET)
                               if f.name == "lateral_offset" else _number(minimum=-1.5, maximum=1.5),
                               description="start off the path: lateral_offset [m] (left positive), heading_error [rad]"),
            "limits": _fields(RunLimits, lambda f: positive, LIMIT_FIELDS),
            "traffic_aware": {"type": "boolean"},
            "execution": {"type": "object", "additionalProperties": False, "properties": {
                "mode": {"enum": list(EXECUTION_MODES)},
                "jobs": {"type": "integer", "minimum": 1},
                "scheduler": {"type": "string", "description": "Dask scheduler address, e.g. tcp://host:8786"},
                "time_limit": positive,
            }},
        },
    }


# ------------------------------------------------------------------------------ loading


def _read_yaml(file: Path) -> Any:
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{file}: cannot be read: {error}") from None
    try:
        return load_yaml(text)
    except ConfigError as error:
        raise ConfigError(f"{file}: {error}") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{file}: not valid YAML{at}: {getattr(error, 'problem', None) or error}") from None


def _path(parts: Iterable[Any]) -> str:
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _describe(schema: Mapping[str, Any], root: Mapping[str, Any]) -> str:
    """What a (sub)schema allows, in words."""
    if "$ref" in schema:
        return _describe(root["$defs"][schema["$ref"].rsplit("/", 1)[1]], root)
    for key in ("oneOf", "anyOf"):
        if key in schema:
            return "; or ".join(_describe(branch, root) if "enum" in branch else branch.get("description")
                                or _describe(branch, root) for branch in schema[key])
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return ", ".join(str(value) for value in schema["enum"])
    kind = schema.get("type")
    if kind in ("number", "integer"):
        low = (f"> {schema['exclusiveMinimum']}" if "exclusiveMinimum" in schema else
               f">= {schema['minimum']}" if "minimum" in schema else "")
        high = f"<= {schema['maximum']}" if "maximum" in schema else ""
        bounds = " and ".join(bound for bound in (low, high) if bound)
        return f"{'an integer' if kind == 'integer' else 'a number'}{' ' + bounds if bounds else ''}"
    if "description" in schema:
        return schema["description"]
    return {"string": "a string", "boolean": "true or false", "array": "a list", "object": "a mapping"}.get(
        kind, "see `evaluate schema`")


def _container(schema: Mapping[str, Any], value: Any, root: Mapping[str, Any]) -> bool:
    """Whether a branch of a ``oneOf`` is a mapping or list schema and ``value`` is one."""
    if "$ref" in schema:
        return _container(root["$defs"][schema["$ref"].rsplit("/", 1)[1]], value, root)
    return (schema.get("type") == "object" and isinstance(value, dict)) or (
        schema.get("type") == "array" and isinstance(value, list))


def _best(errors):
    """The most relevant error by jsonschema's ranking (the shallowest first, an unknown key
    before a missing one), without its descent into ``oneOf`` branches (see :func:`_deepest`)."""
    from jsonschema.exceptions import by_relevance

    return max(errors, key=by_relevance(strong=frozenset({"additionalProperties"})), default=None)


def _deepest(error, root: Mapping[str, Any]):
    """The error to report: inside a ``oneOf``, the best error of the mapping or list branch
    that the value is (so a variant with a misspelt key is reported at that key)."""
    while error.validator in ("oneOf", "anyOf"):
        fitting = [i for i, branch in enumerate(error.validator_value) if _container(branch, error.instance, root)]
        if len(fitting) != 1:
            break
        inner = _best(e for e in error.context if e.relative_schema_path[0] == fitting[0])
        if inner is None:
            break
        error = inner
    return error


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _schema_error_message(error, root: Mapping[str, Any]) -> tuple[list[Any], str, str]:
    """(key path, what is wrong, what is allowed) of a jsonschema error."""
    error = _deepest(error, root)
    path, schema, value, kind = list(error.absolute_path), error.schema, error.instance, error.validator
    if kind == "additionalProperties":
        known = schema.get("properties", {})
        unknown = sorted(key for key in value if key not in known)
        return [*path, unknown[0]], "unknown key", ", ".join(sorted(known))
    if kind == "required":
        missing = [key for key in error.validator_value if key not in value]
        return path, f"missing key {missing[0]!r}", ", ".join(sorted(schema.get("properties", {})))
    if kind in ("minItems", "minProperties") and error.validator_value == 1:
        return path, "must not be empty", schema.get("description") or _describe(schema.get("items", {}), root)
    if kind == "uniqueItems":
        return path, "has duplicate entries", "each value once"
    if kind in ("minItems", "maxItems"):
        bound = "at least" if kind == "minItems" else "at most"
        return path, f"must have {bound} {error.validator_value} entries", _describe(schema, root)
    return path, f"{_short(value)} is not allowed", _describe(schema, root)


def _validate_schema(data: Any, file: Path) -> None:
    from jsonschema import Draft202012Validator

    schema = campaign_schema()
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: must be a mapping of campaign keys, got {type(data).__name__}; "
                          f"allowed: {', '.join(sorted(schema['properties']))}")
    error = _best(Draft202012Validator(schema).iter_errors(data))
    if error is not None:
        path, what, allowed = _schema_error_message(error, schema)
        raise ConfigError(f"{file}: {_path(path) or '(top level)'}: {what}; allowed: {allowed}")


_NUMBER_TYPES = {"int": int, int: int, "float": float, float: float}
"""Field annotations (strings under ``from __future__ import annotations``) of numbers."""


def _typed(cls: type, values: Mapping[str, Any], **extra: Any) -> Any:
    """``cls(**values, **extra)`` with numbers converted to the field types, so that ``1`` and
    ``1.0`` in a file give the same run."""
    kinds = {f.name: _NUMBER_TYPES.get(f.type) for f in dataclasses.fields(cls)}
    return cls(**{key: value if kinds[key] is None else kinds[key](value) for key, value in values.items()}, **extra)


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file; ConfigError (one line) on any problem."""
    file = Path(path)
    data = _read_yaml(file)
    _validate_schema(data, file)
    return _Parser(file, data).campaign()


class _Parser:
    """Turns schema-valid data into a :class:`Campaign`, with the semantic checks."""

    def __init__(self, file: Path, data: dict[str, Any]) -> None:
        self.file = file
        self.data = data

    def fail(self, key: str, what: str, allowed: str | None = None) -> ConfigError:
        return ConfigError(f"{self.file}: {key}: {what}" + (f"; allowed: {allowed}" if allowed else ""))

    def wrapped(self, key: str, build: Callable[[], Any]) -> Any:
        """``build()``, its EvaluatorError re-raised as a ConfigError naming the file and key."""
        try:
            return build()
        except EvaluatorError as error:
            raise ConfigError(f"{self.file}: {key}: {error}") from None

    def campaign(self) -> Campaign:
        data = self.data
        plugins = tuple(data.get("plugins", ()))
        self.wrapped("plugins", lambda: load_plugins(plugins))
        friction, mu_known, assumed_mu = self.friction(data.get("friction", SCENARIO_OWN))
        axes = Axes(
            scenario=self.unique("scenarios", [self.scenario(value, f"scenarios[{i}]")
                                               for i, value in enumerate(data["scenarios"])]),
            controller=self.unique("controllers", [self.controller(value, f"controllers[{i}]")
                                                   for i, value in enumerate(data["controllers"])]),
            vehicle=tuple(data.get("vehicles", (DEFAULT_VEHICLE,))),
            plant=self.unique("plants", [self.plant(value) for value in data.get("plants", ("nonlinear",))]),
            friction=friction,
            mu_known=mu_known,
            speed_profile=tuple(self.speed(name, value) for name, value in
                                data.get("speed_profiles", {SCENARIO_OWN: SCENARIO_OWN}).items()),
            model_error=tuple(ModelError(name, tuple(sorted((field, float(factor)) for field, factor in value.items())))
                              for name, value in data.get("model_errors", {NOMINAL: {}}).items()),
            sensing=self.unique("sensing", [self.sensing(value, f"sensing[{i}]")
                                            for i, value in enumerate(data.get("sensing", ("ideal",)))]),
            seed=tuple(int(seed) for seed in data.get("seeds", (0,))),
        )
        rates = _typed(Rates, data.get("rates", {}))
        tick = min(rates.control_dt, rates.sumo_dt)
        self.wrapped("rates", lambda: (whole_ratio(rates.control_dt, tick, "control_dt / sumo_dt"),
                                       whole_ratio(rates.sumo_dt, tick, "sumo_dt / control_dt"),
                                       whole_ratio(tick, rates.plant_dt, "control_dt or sumo_dt / plant_dt")))
        for i, variant in enumerate(axes.sensing):
            if variant.mode != "ideal" and variant.noise.delay > 0:
                self.wrapped(f"sensing[{i}]", lambda noise=variant.noise: whole_ratio(
                    noise.delay, rates.control_dt, "sensor delay / control_dt"))
        duration = data.get("duration")
        if duration is not None:
            self.wrapped("duration", lambda: whole_ratio(duration, tick, "duration / step"))
        window = data.get("evaluation_window")
        if window is not None and not window[0] < window[1]:
            raise self.fail("evaluation_window", f"t_start {window[0]} s is not below t_end {window[1]} s",
                            "[t_start, t_end] with t_start < t_end")
        execution = self.execution(data.get("execution", {}))
        settings = RunSettings(
            duration=None if duration is None else float(duration),
            evaluation_window=None if window is None else (float(window[0]), float(window[1])),
            kpi=self.wrapped("kpi", lambda: _typed(KpiSettings, data.get("kpi", {}))),
            rates=rates,
            initial=_typed(InitialOffset, data.get("initial", {})),
            limits=_typed(RunLimits, data.get("limits", {}), wall_time=execution.time_limit),
            traffic_aware=data.get("traffic_aware", False),
            plugins=plugins,
        )
        return Campaign(
            name=data["name"], description=" ".join(str(data.get("description", "")).split()), file=self.file,
            axes=axes, assumed_mu=assumed_mu,
            exclude=tuple(self.rule(rule, f"exclude[{i}]", axes) for i, rule in enumerate(data.get("exclude", ()))),
            include=tuple(self.case(case, f"include[{i}]", axes) for i, case in enumerate(data.get("include", ()))),
            cases=tuple(self.case(case, f"cases[{i}]", axes) for i, case in enumerate(data["cases"]))
            if "cases" in data else None,
            settings=settings, execution=execution,
        )

    def unique(self, key: str, values: list[Any]) -> tuple[Any, ...]:
        names = [axis_label(value) for value in values]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise self.fail(f"{key}[{i}]", f"the name {name!r} is used twice", "each name once (give variants a name)")
        return tuple(values)

    def scenario(self, value: str, key: str) -> ScenarioRef:
        catalogue = scenario_names()
        candidate = Path(value) if Path(value).is_absolute() else self.file.parent / value
        if value in catalogue and "/" not in value:
            source: str | Path = value
        elif candidate.is_file() or (candidate / "scenario.yaml").is_file():
            source = candidate
        else:
            raise self.fail(key, f"unknown scenario {value!r}",
                            f"{', '.join(catalogue) or 'no catalogue scenario'}, or a scenario folder "
                            f"(relative to the campaign file)")
        scenario = self.wrapped(key, lambda: load_scenario(source))
        return ScenarioRef(scenario.name, str(scenario.file), scenario_digest(scenario))

    def controller(self, value: str | Mapping[str, Any], key: str) -> ControllerVariant:
        spec = {"controller": value} if isinstance(value, str) else value
        name = spec["controller"]
        if name not in controller_names():
            raise self.fail(f"{key}.controller" if isinstance(value, Mapping) else key,
                            f"unknown controller {name!r}", ", ".join(controller_names()) + " (and plug-ins)")
        gains = dict(spec.get("gains", {}))
        self.wrapped(f"{key}.gains", lambda: make_gains(name, gains))  # gain names and values checked
        resolved = _typed(gains_class(name), gains)
        return ControllerVariant(spec.get("name", name), name,
                                 tuple(sorted((gain, getattr(resolved, gain)) for gain in gains)))

    def plant(self, value: str | Mapping[str, Any]) -> PlantVariant:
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

    def friction(self, value: str | Mapping[str, Any]) -> tuple[tuple[FrictionCondition, ...], tuple[bool, ...], float]:
        if value == SCENARIO_OWN:
            return (FrictionCondition(SCENARIO_OWN, None),), (False,), 1.0
        known = value.get("known_to_controller", True)
        table = tuple(FrictionCondition(name, None if mu == SCENARIO_OWN else float(mu))
                      for name, mu in value["table"].items())
        return table, tuple(known) if isinstance(known, list) else (known,), float(value.get("assumed_mu", 1.0))

    def speed(self, name: str, value: str | Mapping[str, Any]) -> SpeedChoice:
        if value == SCENARIO_OWN:
            return SpeedChoice(name, None)
        return SpeedChoice(name, parse_speed_profile(value, f"{self.file}: speed_profiles.{name}"))

    def sensing(self, value: str | Mapping[str, Any], key: str) -> SensingVariant:
        if isinstance(value, str):
            return SensingVariant(value, value)
        noise = self.wrapped(f"{key}.noise", lambda: _typed(SensorNoise, value.get("noise", {})))
        return SensingVariant(value.get("name", value["mode"]), value["mode"], noise)

    def execution(self, value: Mapping[str, Any]) -> Execution:
        mode = value.get("mode", "dask" if "scheduler" in value else "local")
        if mode == "local" and "scheduler" in value:
            raise self.fail("execution.scheduler", "a scheduler address needs mode: dask", "mode: dask with a scheduler")
        return Execution(mode=mode, jobs=None if value.get("jobs") is None else int(value["jobs"]),
                         scheduler=value.get("scheduler"),
                         time_limit=float(value.get("time_limit", Execution.time_limit)))

    def rule(self, value: Mapping[str, Any], key: str, axes: Axes) -> Rule:
        conditions = []
        for axis in CASE_KEYS:
            if axis not in value:
                continue
            labels = tuple(value[axis]) if isinstance(value[axis], list) else (value[axis],)
            present = [axis_label(v) for v in getattr(axes, axis)]
            for label in labels:
                if label not in present:
                    raise self.fail(f"{key}.{axis}", f"{label!r} is not a value of the campaign's {axis} axis",
                                    ", ".join(str(v) for v in present))
            conditions.append((axis, labels))
        return Rule(tuple(conditions))

    def case(self, value: Mapping[str, Any], key: str, axes: Axes) -> Case:
        chosen = {}
        for axis in CASE_KEYS:
            values = getattr(axes, axis)
            if axis not in value:
                chosen[axis] = values[0]
                continue
            label = value[axis]
            defined = {axis_label(v): v for v in values}
            chosen[axis] = defined[label] if label in defined else self.builtin(axis, label, f"{key}.{axis}", defined)
        return Case(**chosen)

    def builtin(self, axis: str, label: Any, key: str, defined: Mapping[Any, Any]) -> Any:
        """A case value not in the campaign's axis: a built-in (a registered controller, a
        plant model, a sensing mode, the scenario's own friction or speed, the nominal model)
        or a plain value (scenario, vehicle preset, seed, mu_known)."""
        builtins: dict[str, Callable[[], Any]] = {
            "scenario": lambda: self.scenario(label, key),
            "controller": lambda: self.controller(label, key) if label in controller_names() else None,
            "vehicle": lambda: label if label in PRESETS else None,
            "plant": lambda: PlantVariant(label, label) if label in PLANT_MODELS else None,
            "friction": lambda: FrictionCondition(SCENARIO_OWN, None) if label == SCENARIO_OWN else None,
            "mu_known": lambda: label,
            "speed_profile": lambda: SpeedChoice(SCENARIO_OWN, None) if label == SCENARIO_OWN else None,
            "model_error": lambda: ModelError(NOMINAL) if label == NOMINAL else None,
            "sensing": lambda: SensingVariant(label, label) if label in SENSING_MODES else None,
            "seed": lambda: int(label) if 0 <= label <= MAX_SEED else None,
        }
        found = builtins[axis]()
        if found is None:
            others = {"controller": "a registered controller", "vehicle": "a vehicle preset",
                      "plant": "a plant model", "friction": repr(SCENARIO_OWN), "speed_profile": repr(SCENARIO_OWN),
                      "model_error": repr(NOMINAL), "sensing": "a sensing mode", "seed": f"a seed 0 to {MAX_SEED}"}
            listed = ", ".join(str(v) for v in defined)
            raise self.fail(key, f"{label!r} is not defined", f"{listed} or {others[axis]}")
        return found
