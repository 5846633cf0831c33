"""A campaign's saved results, read back from its output directory.

The directory (written by the campaign runner) holds ``kpis.csv`` (one row per run: ``run_id``,
the axis columns :data:`AXES` and ``seed``, ``status``, ``message``, ``sim_time``, the KPI
columns of :data:`evaluator.kpi.KPIS`, :data:`evaluator.kpi.FAILURE_KPIS` and :data:`evaluator.kpi.RUN_KPIS`), ``manifest.json``
and ``timeseries/<run_id>.parquet``. Axis values are kept as the strings of ``kpis.csv`` (``mu``
is empty when the scenario's own friction applies) so that grouping never meets NaN; the
report orders them with :meth:`CampaignResults.order`, never by file order, so a report does
not depend on the order in which runs finished.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Collection, Mapping

import pandas as pd

from evaluator.campaign.axes import AXES as CAMPAIGN_AXES
from evaluator.campaign.axes import AXIS_COLUMNS, SORT_COLUMNS
from evaluator.status import STATUSES
from evaluator.errors import EvaluatorError, one_line
from evaluator.kpi import FAILURE_KPIS, KPIS, RUN_KPIS
from evaluator.trajectory import TIMESERIES_SUFFIX, read_timeseries

AXES = tuple(column for column in AXIS_COLUMNS if column != "seed")
"""The swept axes of ``kpis.csv`` apart from ``seed``; a summary cell is one value of each."""

SORT_AXES = tuple(column for column in SORT_COLUMNS if column != "seed")
"""The axes in the order runs and cells are sorted by (the expansion order, so a condition's
controllers sit together)."""

KPI_COLUMNS = tuple(KPIS) + tuple(FAILURE_KPIS) + tuple(RUN_KPIS)
"""The KPI columns of ``kpis.csv``, in file order."""

MANIFEST_KEYS = ("campaign", "campaign_hash", "model_errors", "friction", "versions", "start", "end",
                 "kpi_settings")
"""Keys ``manifest.json`` must have."""


class ReportError(EvaluatorError):
    """An output directory (or a file in it) that the report cannot read."""


@dataclass(frozen=True)
class ModelError:
    """One level of the controller-model error axis: its ``name`` in ``kpis.csv`` and the
    ``multipliers`` (parameter field -> factor) applied to the controller's model."""

    name: str
    multipliers: Mapping[str, float]

    @property
    def perturbed(self) -> dict[str, float]:
        """The fields whose multiplier is not 1, in manifest order."""
        return {name: factor for name, factor in self.multipliers.items() if factor != 1.0}

    @property
    def nominal(self) -> bool:
        """True when no field is perturbed."""
        return not self.perturbed

    @property
    def single(self) -> tuple[str, float] | None:
        """``(field, level)`` when exactly one field is perturbed, level = multiplier - 1."""
        perturbed = self.perturbed
        if len(perturbed) != 1:
            return None
        ((name, factor),) = perturbed.items()
        return name, factor - 1.0

    @property
    def label(self) -> str:
        """Human label: ``nominal`` or e.g. ``Cf -40 %, m +20 %``."""
        if self.nominal:
            return "nominal"
        return ", ".join(f"{name} {percent(factor - 1.0)}" for name, factor in self.perturbed.items())


def percent(level: float) -> str:
    """A relative level as a signed percentage, e.g. -0.4 -> ``-40 %``."""
    return f"{round(level * 100.0, 6):+g} %"


@dataclass(frozen=True)
class CampaignResults:
    """The saved results of one campaign.

    Attributes
    ----------
    directory : the output directory.
    runs : one row per run (the ``kpis.csv`` columns; axes as strings, ``seed`` int, KPIs
        float), sorted by :data:`SORT_AXES` in report order, then seed.
    manifest : the parsed ``manifest.json``.
    model_errors : every model error of ``kpis.csv`` by name.
    orders : per axis of :data:`AXES`, its values present in ``runs``, in report order.
    missing_kpis : KPI columns absent from ``kpis.csv`` (NaN in ``runs``).
    lateral_bound : the safe-driving bound on |lateral error| the KPIs used [m].
    chattering_cutoff : the chattering index's cut-off frequency [Hz].
    friction_mu : the ``mu`` string of each friction value ("" for the scenario's own).
    """

    directory: Path
    runs: pd.DataFrame
    manifest: Mapping[str, Any]
    model_errors: Mapping[str, ModelError]
    orders: Mapping[str, tuple[str, ...]]
    missing_kpis: tuple[str, ...]
    lateral_bound: float
    chattering_cutoff: float
    friction_mu: Mapping[str, str]
    _series: dict[str, pd.DataFrame | None] = field(default_factory=dict, repr=False, compare=False)

    @property
    def name(self) -> str:
        """The campaign's name."""
        return str(self.manifest["campaign"])

    @property
    def nominal_model_error(self) -> str | None:
        """The first nominal model error in report order, None when the campaign has none."""
        nominal = [name for name in self.orders["model_error"] if self.model_errors[name].nominal]
        return nominal[0] if nominal else None

    def varying(self, axis: str) -> bool:
        """True when ``axis`` takes more than one value in the campaign."""
        return len(self.orders[axis]) > 1

    def label(self, axis: str, value: str) -> str:
        """Display label of an axis value: model errors by their perturbation, friction with
        its mu (from ``kpis.csv``; none when the scenario's own friction applies)."""
        if axis == "model_error":
            return self.model_errors[value].label
        if axis == "friction":
            mu = self.friction_mu[value]
            return f"{value} (mu {mu})" if mu else value
        return value

    def at_reference(self, frame: pd.DataFrame, free: Collection[str]) -> pd.DataFrame:
        """The rows of ``frame`` (runs or summary cells) at the reference condition.

        For each axis of :data:`AXES` not in ``free``, in that order, keep the rows with the
        first value in report order among those left: the nominal model error, the first
        friction of the manifest, and so on. The rows keep their order.
        """
        selected = frame
        for axis in AXES:
            if axis in free or selected.empty:
                continue
            present = set(selected[axis])
            first = next(value for value in self.orders[axis] if value in present)
            selected = selected[selected[axis] == first]
        return selected

    def timeseries(self, run_id: str) -> pd.DataFrame | None:
        """The saved time series of a run, None when the run has no file."""
        if run_id not in self._series:
            path = self.directory / "timeseries" / f"{run_id}{TIMESERIES_SUFFIX}"
            if not path.is_file():
                self._series[run_id] = None
            else:
                try:
                    self._series[run_id] = read_timeseries(path)
                except (OSError, EOFError, ValueError) as error:
                    raise ReportError(f"{path}: unreadable time series ({one_line(error)})") from error
        return self._series[run_id]


def load_results(out_dir: Path) -> CampaignResults:
    """Read a campaign output directory.

    Raises
    ------
    ReportError
        When ``kpis.csv`` or ``manifest.json`` is missing or malformed: a missing column, an
        unknown status, a non-numeric KPI or seed, a duplicated run id, a model error the
        manifest does not define.
    """
    out_dir = Path(out_dir)
    manifest = _read_manifest(out_dir / "manifest.json")
    path = out_dir / "kpis.csv"
    runs, present = _read_kpis(path)
    model_errors = _model_errors(manifest, set(runs["model_error"]), out_dir / "manifest.json")
    orders = {axis: _order(axis, set(runs[axis]), manifest, model_errors) for axis in AXES}
    ranks = {axis: {value: rank for rank, value in enumerate(orders[axis])} for axis in AXES}
    sort_keys = pd.DataFrame({axis: runs[axis].map(ranks[axis]) for axis in SORT_AXES})
    sort_keys["seed"] = runs["seed"]
    runs = runs.loc[sort_keys.sort_values([*SORT_AXES, "seed"], kind="stable").index].reset_index(drop=True)
    settings = manifest["kpi_settings"]
    return CampaignResults(
        directory=out_dir, runs=runs, manifest=manifest, model_errors=model_errors, orders=orders,
        missing_kpis=tuple(name for name in KPI_COLUMNS if name not in present),
        lateral_bound=_positive(settings, "lateral_bound", out_dir / "manifest.json"),
        chattering_cutoff=_positive(settings, "chattering_cutoff", out_dir / "manifest.json"),
        friction_mu=dict(zip(runs["friction"], runs["mu"])),
    )


def _read_manifest(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ReportError(f"{path}: missing (not a campaign output directory?)")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ReportError(f"{path}: unreadable manifest ({one_line(error)})") from error
    if not isinstance(manifest, dict):
        raise ReportError(f"{path}: must hold a JSON object")
    for key in MANIFEST_KEYS:
        if key not in manifest:
            raise ReportError(f"{path}: missing key {key!r}")
    for key in ("model_errors", "friction", "kpi_settings"):
        if not isinstance(manifest[key], dict):
            raise ReportError(f"{path}: {key} must be an object")
    return manifest


def _read_kpis(path: Path) -> tuple[pd.DataFrame, tuple[str, ...]]:
    """The runs of ``kpis.csv`` and the names of its numeric columns."""
    if not path.is_file():
        raise ReportError(f"{path}: missing (not a campaign output directory?)")
    try:
        with path.open(encoding="utf-8") as stream:
            # a leading '#' line is a schema comment, not a header
            skip = 1 if stream.readline().startswith("#") else 0
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, skiprows=skip)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as error:
        raise ReportError(f"{path}: unreadable ({one_line(error)})") from error
    required = ("run_id", *AXES, "seed", "status", "message")
    missing = [column for column in required if column not in raw.columns]
    if missing:
        raise ReportError(f"{path}: missing column(s) {', '.join(missing)}")
    if raw.empty:
        raise ReportError(f"{path}: no runs")
    duplicated = raw["run_id"][raw["run_id"].duplicated()]
    if not duplicated.empty:
        raise ReportError(f"{path}: run id {duplicated.iloc[0]} appears more than once")
    unknown = sorted(set(raw["status"]) - set(STATUSES))
    if unknown:
        raise ReportError(f"{path}: unknown status {unknown[0]!r} (expected one of {', '.join(STATUSES)})")
    runs = raw[["run_id", *AXES, "status", "message"]].copy()
    try:
        runs["seed"] = raw["seed"].map(int)
    except ValueError as error:
        raise ReportError(f"{path}: column seed must hold integers ({one_line(error)})") from error
    _floats(raw["mu"], "mu", path)
    present = tuple(name for name in ("sim_time", *KPI_COLUMNS) if name in raw.columns)
    for name in ("sim_time", *KPI_COLUMNS):
        runs[name] = _floats(raw[name], name, path) if name in present else math.nan
    return runs, present


def _floats(column: pd.Series, name: str, path: Path) -> pd.Series:
    """A column of number strings as floats (empty -> NaN; ``inf`` and ``nan`` accepted)."""
    try:
        return column.map(lambda text: float(text) if text.strip() else math.nan).astype(float)
    except ValueError as error:
        raise ReportError(f"{path}: column {name} must hold numbers ({one_line(error)})") from error


def _model_errors(manifest: Mapping[str, Any], names: set[str], path: Path) -> dict[str, ModelError]:
    table = manifest["model_errors"]
    result = {}
    for name in sorted(names):
        if name not in table:
            raise ReportError(f"{path}: model error {name!r} of kpis.csv is not in model_errors")
        multipliers = table[name]
        if not isinstance(multipliers, dict) or not all(
                isinstance(value, numbers.Real) and not isinstance(value, bool) for value in multipliers.values()):
            raise ReportError(f"{path}: model_errors.{name} must map parameter names to numbers")
        result[name] = ModelError(name, {key: float(value) for key, value in multipliers.items()})
    return result


def _order(axis: str, values: set[str], manifest: Mapping[str, Any],
           model_errors: Mapping[str, ModelError]) -> tuple[str, ...]:
    """Report order of an axis's values: model errors nominal first, then by perturbed fields
    and multipliers; the axes with :attr:`~evaluator.campaign.axes.AxisDef.file_order`
    (frictions, scenarios, controllers, vehicles, plants, speed profiles) in the campaign
    file's order (the manifest's ``axes``); mu numerically (empty first); the rest, and values
    the manifest does not list, sorted."""
    if axis == "model_error":
        def key(name: str) -> tuple:
            perturbed = model_errors[name].perturbed
            return not model_errors[name].nominal, tuple(perturbed), tuple(perturbed.values()), name
        return tuple(sorted(values, key=key))
    declared = {defined.name: manifest.get("axes", {}).get(defined.manifest[0], ())
                for defined in CAMPAIGN_AXES if defined.file_order}
    declared["friction"] = manifest["friction"]
    if axis in declared:
        listed = [name for name in declared[axis] if name in values]
        return (*listed, *sorted(values - set(listed)))
    if axis == "mu":
        return tuple(sorted(values, key=lambda text: (text != "", float(text) if text else 0.0)))
    return tuple(sorted(values))


def _positive(settings: Mapping[str, Any], key: str, path: Path) -> float:
    if key not in settings:
        raise ReportError(f"{path}: kpi_settings has no {key}")
    value = settings[key]
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (math.isfinite(value) and value > 0):
        raise ReportError(f"{path}: kpi_settings.{key} must be a positive number, got {value!r}")
    return float(value)
