"""Schema-valid campaign data -> :class:`~evaluator.campaign.values.Campaign`, with the checks
a JSON schema cannot express.

The parser follows the schema (:func:`evaluator.campaign.schema.campaign_schema`): an omitted
top-level key takes the schema's ``default``, and each axis is read by its
:class:`~evaluator.campaign.axes.AxisDef`. What it checks beyond the schema: registered
controllers and their gains, loadable scenarios, speed profiles, whole-number step ratios,
names used once, and the names that rules and cases refer to.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from controllers.registry import load_plugins, resolve_plugin
from evaluator.campaign.criteria import Criterion, parse_criteria
from evaluator.campaign.envelope_search import SEARCH_AXES
from evaluator.campaign.axes import AXES, AXIS_BY_NAME, CASE_KEYS, Axes, Case, assumed_mu, resolve_label
from evaluator.campaign.messages import config_error
from evaluator.campaign.campaign import Campaign, Rule
from evaluator.campaign.values import DEFAULT_POINTS, Execution, InitialOffset, Rates, RunSettings, Search, axis_label, typed
from evaluator.cosim.loop import RunLimits
from evaluator.errors import ConfigError, EvaluatorError
from evaluator.kpi import KpiSettings
from evaluator.validation import whole_ratio


class Parser:
    """Turns the schema-valid ``data`` of ``file`` into a :class:`Campaign` (:meth:`campaign`)."""

    def __init__(self, file: Path, data: Mapping[str, Any], schema: Mapping[str, Any]) -> None:
        self.file = file
        self.data = data
        self.schema = schema
        self.scenario_paths: tuple[Path, ...] = ()

    def value(self, key: str) -> Any:
        """The file's value of top-level ``key``, or the schema's default."""
        return self.data[key] if key in self.data else self.schema["properties"][key].get("default")

    def fail(self, key: str, what: str, allowed: str | None = None) -> ConfigError:
        return config_error(self.file, key, what, allowed)

    def wrapped(self, key: str, build: Callable[[], Any]) -> Any:
        """``build()``, its EvaluatorError re-raised as a ConfigError naming the file and key."""
        try:
            return build()
        except EvaluatorError as error:
            raise ConfigError(f"{self.file}: {key}: {error}") from None

    def unique(self, key: str, values: list[Any]) -> tuple[Any, ...]:
        """``values``, unless two have the same name."""
        names = [axis_label(value) for value in values]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise self.fail(f"{key}[{i}]", f"the name {name!r} is used twice", "each name once (give variants a name)")
        return tuple(values)

    def campaign(self) -> Campaign:
        plugins = self.plugins()
        self.wrapped("plugins", lambda: load_plugins(plugins))
        self.scenario_paths = self.folders("scenario_paths")
        axes = Axes(**{axis.name: axis.parse(self, self.value(axis.key)) for axis in AXES})
        execution = self.execution(self.value("execution") or {})
        return Campaign(
            name=self.data["name"], description=" ".join(str(self.value("description")).split()), file=self.file,
            axes=axes, assumed_mu=assumed_mu(self.value("friction")),
            exclude=tuple(self.rule(rule, f"exclude[{i}]", axes) for i, rule in enumerate(self.value("exclude"))),
            include=tuple(self.case(case, f"include[{i}]", axes) for i, case in enumerate(self.value("include"))),
            cases=tuple(self.case(case, f"cases[{i}]", axes) for i, case in enumerate(self.data["cases"]))
            if "cases" in self.data else None,
            settings=self.settings(axes, execution), execution=execution, max_runs=int(self.value("max_runs")),
            criteria=self.criteria(self.value("criteria"), "criteria"), scenario_paths=self.scenario_paths,
            search=self.search(), passing=self.criteria(self.value("pass"), "pass"),
        )

    def folders(self, key: str) -> tuple[Path, ...]:
        """The folders listed under ``key``, relative to the campaign file, each existing."""
        folders = []
        for i, entry in enumerate(self.value(key)):
            folder = Path(entry) if Path(entry).is_absolute() else self.file.parent / entry
            if not folder.is_dir():
                raise self.fail(f"{key}[{i}]", f"{entry!r} is not a folder", "folders of scenario folders "
                                "(relative to the campaign file)")
            folders.append(folder.resolve())
        return tuple(folders)

    def criteria(self, value: Mapping[str, Any], key: str) -> tuple[Criterion, ...]:
        """The KPI bounds under ``key`` (``criteria`` or ``pass``)."""
        criteria = parse_criteria(value)
        for criterion in criteria:
            if criterion.low is not None and criterion.high is not None and criterion.low > criterion.high:
                raise self.fail(f"{key}.{criterion.kpi}", f"min {criterion.low} is above max {criterion.high}",
                                "min <= max")
        return criteria

    def search(self) -> Search | None:
        """The ``search:`` key, with the checks its schema cannot express: bounds that fit the
        axis, ``low < high``, a tolerance below the range, and no other key or rule setting
        the searched value; ``pass:`` only beside it, ``criteria:`` never."""
        from jsonschema import Draft202012Validator

        value = self.data.get("search")
        if value is None:
            if "pass" in self.data:
                raise self.fail("pass", "is the criterion of evaluate envelope, which needs a search: key",
                                "search: {axis, low, high, tolerance} beside it (or criteria: in a campaign)")
            return None
        axis = SEARCH_AXES[value["axis"]]
        if "criteria" in self.data:
            raise self.fail("criteria", "evaluate envelope does not use criteria:",
                            "pass: {KPI: bound} for what a passing run is")
        head, _, field = axis.key.partition(".")
        if head in self.data and (not field or field in self.data[head]):
            raise self.fail(axis.key, f"sets {axis.name}, which search: searches",
                            f"leave {axis.key} out (the search gives its values), or search another axis")
        for key in ("exclude", "include", "cases"):
            for i, entry in enumerate(self.data.get(key, [])):
                for case_axis in axis.case_axes:
                    if case_axis in entry:
                        raise self.fail(f"{key}[{i}].{case_axis}", f"names the axis search: searches ({axis.name})",
                                        "the other axes")
        for bound in ("low", "high"):
            if not Draft202012Validator(axis.value_schema).is_valid(value[bound]):
                raise self.fail(f"search.{bound}", f"{value[bound]!r} is not allowed for axis {axis.name}",
                                axis.value_schema["description"])
        low, high, tolerance = float(value["low"]), float(value["high"]), float(value["tolerance"])
        if not low < high:
            raise self.fail("search.low", f"{low:g} is not below high {high:g}", "low < high")
        if not tolerance < high - low:
            raise self.fail("search.tolerance", f"{tolerance:g} is not below the range high - low = {high - low:g}",
                            "0 < tolerance < high - low")
        return Search(axis.name, low, high, tolerance, int(value.get("points", DEFAULT_POINTS)))

    def settings(self, axes: Axes, execution: Execution) -> RunSettings:
        rates = typed(Rates, self.data.get("rates", {}))
        tick = min(rates.control_dt, rates.sumo_dt)
        self.wrapped("rates", lambda: (whole_ratio(rates.control_dt, tick, "control_dt / sumo_dt"),
                                       whole_ratio(rates.sumo_dt, tick, "sumo_dt / control_dt"),
                                       whole_ratio(tick, rates.plant_dt, "control_dt or sumo_dt / plant_dt")))
        for i, variant in enumerate(axes.sensing):
            if variant.mode != "ideal" and variant.noise.delay > 0:
                self.wrapped(f"sensing[{i}]", lambda noise=variant.noise: whole_ratio(
                    noise.delay, rates.control_dt, "sensor delay / control_dt"))
        duration = self.data.get("duration")
        if duration is not None:
            self.wrapped("duration", lambda: whole_ratio(duration, tick, "duration / step"))
        window = self.data.get("evaluation_window")
        if window is not None and not window[0] < window[1]:
            raise self.fail("evaluation_window", f"t_start {window[0]} s is not below t_end {window[1]} s",
                            "[t_start, t_end] with t_start < t_end")
        return RunSettings(
            duration=None if duration is None else float(duration),
            evaluation_window=None if window is None else (float(window[0]), float(window[1])),
            kpi=self.wrapped("kpi", lambda: typed(KpiSettings, self.data.get("kpi", {}))),
            rates=rates,
            initial=typed(InitialOffset, self.data.get("initial", {})),
            limits=typed(RunLimits, self.data.get("limits", {}), wall_time=execution.time_limit),
            traffic_aware=self.value("traffic_aware"),
            plugins=self.plugins(),
        )

    def plugins(self) -> tuple[str, ...]:
        """The ``plugins`` entries, ``.py`` paths made absolute (relative to the campaign file)."""
        return tuple(self.wrapped(f"plugins[{i}]", lambda entry=entry: resolve_plugin(entry, self.file.parent))
                     for i, entry in enumerate(self.value("plugins")))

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
        """A case: each named axis resolved to the campaign's value or a built-in, each omitted
        one the axis's first value."""
        chosen = {}
        for axis in CASE_KEYS:
            values = getattr(axes, axis)
            chosen[axis] = (resolve_label(self, AXIS_BY_NAME[axis], value[axis], f"{key}.{axis}", values)
                            if axis in value else values[0])
        return Case(**chosen)
