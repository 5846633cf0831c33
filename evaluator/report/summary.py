"""Summary statistics per controller and condition, and the comparison tables.

A *cell* is one value of every axis of :data:`~evaluator.report.results.AXES` (everything but
the seed); its runs differ only by seed. Per cell and KPI the summary holds the mean over the
runs with status ``ok`` whose value is finite, the half-width of the 95 % Student-t
confidence interval of that mean (``n - 1`` degrees of freedom, from two finite values on), the
number of finite values, and the degradation ratio: the cell's mean over the mean of the cell
with the same controller and other axes but the nominal model error. The runs of a cell that
did not end ``ok`` are summarised beside them: the mean and count of each KPI over those runs,
each computed over the time the run ran (``<kpi>_failed_mean``, ``<kpi>_failed_n``), so that
the time and distance to failure and the tracking up to it still compare controllers when most
runs fail; the tables mark these values with a dagger.
"""

from __future__ import annotations

import math
from typing import Any, Collection, Mapping

import numpy as np
import pandas as pd
from scipy import stats

from evaluator.status import STATUSES
from evaluator.kpi import KPIS
from evaluator.report.results import AXES, KPI_COLUMNS, SORT_AXES, CampaignResults
from evaluator.report.tables import Table, format_number, format_stat

CONFIDENCE = 0.95
"""Level of the confidence intervals over seeds."""

STAT_SUFFIXES = ("mean", "ci95", "n", "ratio")
"""Per KPI, the summary columns ``<kpi>_<suffix>``."""

FAILED_SUFFIXES = ("failed_mean", "failed_n")
"""Per KPI, the summary columns over the runs that did not end ok."""

SUMMARY_COLUMNS = (*AXES, "runs", *(f"n_{status}" for status in STATUSES), "n_failed", "success_rate",
                   *(f"{kpi}_{suffix}" for kpi in KPI_COLUMNS for suffix in STAT_SUFFIXES + FAILED_SUFFIXES))
"""The columns of ``summary.csv``, in order."""

MAIN_KPIS = {
    "max_abs_lateral_error": "max |e|",
    "rms_lateral_error": "RMS e",
    "max_abs_heading_error": "max |heading error|",
    "max_abs_steer": "max |steer|",
    "rms_steer_rate": "RMS steer rate",
    "steer_chattering_index": "chattering index",
    "max_abs_lateral_acceleration": "max |ay|",
}
"""The KPIs of the comparison tables, with their column labels."""

RATIO_KPIS = ("max_abs_lateral_error", "rms_lateral_error")
"""The KPIs whose degradation ratio the tables show."""

DISPLAY_AXES = tuple(axis for axis in SORT_AXES if axis != "mu")
"""Axes shown in tables (the friction label carries its mu)."""

FAILED_MARK = "†"
"""Marks a value over the runs that did not end ok (each up to its failure)."""

FAILED_RUNS_LISTED = 20
"""How many failed runs ``summary.md`` lists (``kpis.csv`` has them all)."""

FOOTNOTES = (
    "Values are over the runs with status ok of each cell (a cell is one value of every axis; its "
    "runs differ only by seed); the runs that did not end ok are summarised beside them (marked †). "
    "`[k/n ok]` marks a cell where only k of its n runs ended ok; n/a: no value.",
    "`a ± b`: mean over seeds ± half-width of the 95 % Student-t confidence interval (n - 1 degrees "
    "of freedom), shown when a cell has two or more finite values; a single value is shown alone.",
    "Non-finite values are left out of the mean and the interval: inf means the quantity never "
    "occurred (min time to collision when the ego never closes in on a leader, min gap with no "
    "leader) and NaN that it could not be computed; `(n=k)` marks a cell where only k of its ok runs "
    "gave a finite value, and a cell whose values are all inf shows inf. summary.csv gives the count "
    "in `<kpi>_n`.",
    "†: mean over the cell's runs that did not end ok, each KPI computed over the time the run ran "
    "before it failed (`over T s`: the mean time to failure). A run that failed early had less "
    "time to build up errors, so compare † values with each other (which controller tracked better "
    "and longer before failing) rather than with ok values.",
    "`× nominal`: degradation ratio, the cell's mean over the mean of the same controller and other "
    "axes with the nominal model error (ratio of means).",
)
"""The notes printed under the tables."""


def kpi_statistics(values: np.ndarray) -> tuple[float, float, int]:
    """Mean, 95 % confidence half-width and count of the finite ``values``.

    The half-width is ``t(0.975, n - 1) s / sqrt(n)`` with ``s`` the sample standard deviation,
    NaN below two finite values. With no finite value the mean is the common infinity when all
    non-NaN values are the same infinity, else NaN.
    """
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        infinite = np.unique(values[np.isinf(values)])
        return (float(infinite[0]) if infinite.size == 1 else math.nan), math.nan, 0
    mean = float(np.mean(finite))
    if finite.size < 2:
        return mean, math.nan, 1
    half = stats.t.ppf(0.5 + CONFIDENCE / 2.0, finite.size - 1) * np.std(finite, ddof=1) / math.sqrt(finite.size)
    return mean, float(half), int(finite.size)


def summarize(results: CampaignResults) -> pd.DataFrame:
    """One row per cell with the :data:`SUMMARY_COLUMNS`, cells in report order."""
    rows = []
    for key, group in results.runs.groupby(list(AXES), sort=False):
        ok = group[group["status"] == "ok"]
        row: dict[str, Any] = dict(zip(AXES, key))
        row["runs"] = len(group)
        for status in STATUSES:
            row[f"n_{status}"] = int((group["status"] == status).sum())
        failed = group[group["status"] != "ok"]
        row["n_failed"] = len(failed)
        row["success_rate"] = len(ok) / len(group)
        for kpi in KPI_COLUMNS:
            row[f"{kpi}_mean"], row[f"{kpi}_ci95"], row[f"{kpi}_n"] = kpi_statistics(ok[kpi].to_numpy())
            row[f"{kpi}_failed_mean"], _, row[f"{kpi}_failed_n"] = kpi_statistics(failed[kpi].to_numpy())
        rows.append(row)
    summary = pd.DataFrame(rows)
    reference = _nominal_positions(results, summary)
    has_reference = reference >= 0
    for kpi in KPI_COLUMNS:
        means = summary[f"{kpi}_mean"].to_numpy(dtype=float)
        nominal = np.where(has_reference, means[np.maximum(reference, 0)], math.nan)
        usable = np.isfinite(nominal) & (nominal != 0)
        summary[f"{kpi}_ratio"] = np.divide(means, nominal, out=np.full(len(means), math.nan), where=usable)
    return summary[list(SUMMARY_COLUMNS)]


def _nominal_positions(results: CampaignResults, summary: pd.DataFrame) -> np.ndarray:
    """Per cell, the row of the cell with the same axes but the nominal model error (-1: none)."""
    positions = np.full(len(summary), -1)
    nominal = results.nominal_model_error
    if nominal is None:
        return positions
    keys = [tuple(values) for values in summary[list(AXES)].itertuples(index=False)]
    index = {key: position for position, key in enumerate(keys)}
    at = AXES.index("model_error")
    for position, key in enumerate(keys):
        positions[position] = index.get((*key[:at], nominal, *key[at + 1:]), -1)
    return positions


def condition_axes(results: CampaignResults) -> tuple[str, ...]:
    """The display axes other than the controller that vary in the campaign."""
    return tuple(axis for axis in DISPLAY_AXES if axis != "controller" and results.varying(axis))


def condition_text(results: CampaignResults, row: Mapping[str, Any], exclude: Collection[str] = ()) -> str:
    """The varying conditions of a run or cell but the ``exclude`` axes, e.g.
    ``friction wet (mu 0.7); model_error Cf -40 %``; empty when there are none."""
    return "; ".join(f"{axis} {results.label(axis, row[axis])}"
                     for axis in condition_axes(results) if axis not in exclude)


def fixed_text(results: CampaignResults) -> str:
    """The axes with one value, e.g. ``scenario paper_circuit, vehicle rajamani_sedan, seed 0``."""
    fixed = [f"{axis} {results.label(axis, results.orders[axis][0])}"
             for axis in DISPLAY_AXES if not results.varying(axis)]
    seeds = sorted(set(results.runs["seed"]))
    if len(seeds) == 1:
        fixed.append(f"seed {seeds[0]}")
    return ", ".join(fixed)


def _unit(kpi: str) -> str:
    return KPIS[kpi].unit


def _ratio_shown(results: CampaignResults) -> bool:
    return results.varying("model_error") and results.nominal_model_error is not None


def comparison_table(results: CampaignResults, summary: pd.DataFrame) -> Table:
    """Max |lateral error| per condition (rows) and controller (columns), like the paper's
    comparison: mean ± CI, the degradation ratio, and the success count when not all ran ok."""
    axes = condition_axes(results)
    controllers = results.orders["controller"]
    header = tuple(axes or ("condition",)) + tuple(controllers)
    conditions: dict[tuple[str, ...], dict[str, str]] = {}
    for _, cell in summary.iterrows():
        labels = tuple(results.label(axis, cell[axis]) for axis in axes) or ("all",)
        text = format_stat(cell["max_abs_lateral_error_mean"], cell["max_abs_lateral_error_ci95"],
                           cell["max_abs_lateral_error_n"], cell["n_ok"])
        ratio = cell["max_abs_lateral_error_ratio"]
        if _ratio_shown(results) and not results.model_errors[cell["model_error"]].nominal and not math.isnan(ratio):
            text += f" (×{format_number(ratio)})"
        if cell["n_failed"]:
            failed = _failed_text(cell, "max_abs_lateral_error")
            text = f"{text} [{cell['n_ok']}/{cell['runs']} ok; {failed}]" if cell["n_ok"] else \
                f"{failed} [0/{cell['runs']} ok]"
        conditions.setdefault(labels, {})[cell["controller"]] = text
    rows = tuple(labels + tuple(cells.get(name, "—") for name in controllers) for labels, cells in conditions.items())
    return Table(header, rows, (False,) * max(len(axes), 1) + (True,) * len(controllers))


def _failed_text(cell: Mapping[str, Any], kpi: str) -> str:
    """``†value over T s``: a KPI's mean over the cell's failed runs and their mean time to failure."""
    return (f"{FAILED_MARK}{format_number(cell[f'{kpi}_failed_mean'])} over "
            f"{format_number(cell['time_to_failure_failed_mean'])} s")


def _statuses_text(cell: Mapping[str, Any]) -> str:
    """The statuses of a cell's failed runs, e.g. ``3 collision, 1 left_road``."""
    return ", ".join(f"{cell[f'n_{status}']} {status}" for status in STATUSES if status != "ok" and cell[f"n_{status}"])


def kpi_table(results: CampaignResults, summary: pd.DataFrame) -> Table:
    """The main KPIs of every cell: conditions, controller, runs, success rate, the KPIs of
    :data:`MAIN_KPIS` (mean ± CI), the degradation ratios of :data:`RATIO_KPIS` and the
    mean time and distance to failure. A cell with failed runs gets a second row, its
    controller marked †, with those runs' means (each over the time the run ran) and statuses."""
    axes = (*condition_axes(results), "controller")
    ratios = RATIO_KPIS if _ratio_shown(results) else ()
    header = (*axes, "runs", "success", *(f"{label} [{_unit(kpi)}]" for kpi, label in MAIN_KPIS.items()),
              *(f"{MAIN_KPIS[kpi]} × nominal" for kpi in ratios), "time to failure [s]", "distance to failure [m]")
    rows = []
    for _, cell in summary.iterrows():
        labels = tuple(results.label(axis, cell[axis]) for axis in axes)
        if cell["n_ok"]:
            rows.append((
                *labels, str(cell["n_ok"]), f"{100.0 * cell['success_rate']:.0f} %",
                *(format_stat(cell[f"{kpi}_mean"], cell[f"{kpi}_ci95"], cell[f"{kpi}_n"], cell["n_ok"])
                  for kpi in MAIN_KPIS),
                *(format_number(cell[f"{kpi}_ratio"]) for kpi in ratios), "—", "—",
            ))
        if cell["n_failed"]:
            rows.append((
                *labels[:-1], f"{labels[-1]} {FAILED_MARK}", str(cell["n_failed"]), _statuses_text(cell),
                *(format_number(cell[f"{kpi}_failed_mean"]) for kpi in MAIN_KPIS), *("—" for _ in ratios),
                format_number(cell["time_to_failure_failed_mean"]), format_number(cell["distance_to_failure_failed_mean"]),
            ))
    return Table(header, tuple(rows), (False,) * len(axes) + (True,) * (len(header) - len(axes)))


def status_table(results: CampaignResults) -> Table:
    """Run counts per controller and status, with totals."""
    runs = results.runs
    rows = []
    for name in (*results.orders["controller"], None):
        group = runs if name is None else runs[runs["controller"] == name]
        counts = [int((group["status"] == status).sum()) for status in STATUSES]
        rows.append(("all" if name is None else name, *map(str, counts), str(len(group))))
    return Table(("controller", *STATUSES, "total"), tuple(rows), (False,) + (True,) * (len(STATUSES) + 1))


def failed_runs_table(results: CampaignResults) -> Table | None:
    """The first :data:`FAILED_RUNS_LISTED` runs whose status is not ok, None when all ran ok."""
    failed = results.runs[results.runs["status"] != "ok"].head(FAILED_RUNS_LISTED)
    if failed.empty:
        return None
    rows = tuple((run["run_id"], run["controller"], condition_text(results, run) or "—", str(run["seed"]),
                  run["status"], format_number(run["time_to_failure"]), format_number(run["distance_to_failure"]),
                  format_number(run["max_abs_lateral_error"]), run["message"]) for _, run in failed.iterrows())
    return Table(("run", "controller", "condition", "seed", "status", "ran [s]", "drove [m]", "max |e| [m]", "message"),
                 rows, (False,) * 5 + (True,) * 3 + (False,))


def summary_markdown(results: CampaignResults, summary: pd.DataFrame) -> str:
    """The tables as Markdown sections (second-level headings), with their notes."""
    parts = [
        "## Maximum lateral error by condition and controller\n",
        f"Fixed: {fixed_text(results)}. Unit: m.\n",
        comparison_table(results, summary).markdown(),
        "## Main KPIs\n",
        kpi_table(results, summary).markdown(),
        "## Run status\n",
        status_table(results).markdown(),
    ]
    failed = failed_runs_table(results)
    if failed is not None:
        count = int((results.runs["status"] != "ok").sum())
        listed = ("" if count <= FAILED_RUNS_LISTED
                  else f" (the first {FAILED_RUNS_LISTED} of {count}; kpis.csv has all)")
        parts += [f"Runs that did not end ok{listed}:\n", failed.markdown()]
    parts += ["Notes:\n", "".join(f"{number}. {note}\n" for number, note in enumerate(_notes(results), 1))]
    return "\n".join(parts)


def _notes(results: CampaignResults) -> tuple[str, ...]:
    """The :data:`FOOTNOTES` that apply (the † note only with failed runs, the last one only
    with a degradation-ratio column)."""
    failed = bool((results.runs["status"] != "ok").any())
    return FOOTNOTES[:3] + FOOTNOTES[3:4] * failed + FOOTNOTES[4:] * _ratio_shown(results)


def summary_latex(results: CampaignResults, summary: pd.DataFrame) -> str:
    """The comparison and main-KPI tables as LaTeX ``tabular`` environments."""
    notes = "".join(f"% {number}. {note}\n" for number, note in enumerate(_notes(results), 1))
    return (f"% lateval summary of campaign {results.name}; fixed: {fixed_text(results)}\n{notes}"
            f"% Maximum lateral error [m] by condition and controller\n"
            f"{comparison_table(results, summary).latex()}\n"
            f"% Main KPIs\n{kpi_table(results, summary).latex()}")
