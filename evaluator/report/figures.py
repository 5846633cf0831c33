"""The campaign figures (PNG), after Tagne et al. Figs. 9-13, and a friction x speed heatmap.

matplotlib is imported inside :func:`_new_figure` only, and figures are drawn on an explicit
Agg canvas (no pyplot, no global backend switch). Each figure function returns a
:class:`FigureEntry`; a figure whose data is absent is skipped with the reason in its entry.

The time-series figures show one run per controller and scenario, the *reference runs*: the
reference condition (:meth:`CampaignResults.at_reference`: nominal model error, the first
friction, speed profile, ... in report order) and the first seed.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from evaluator.report.results import CampaignResults
from evaluator.report.summary import condition_text
from evaluator.report.tables import format_number

DPI = 110
"""Resolution of the PNG files [dots per inch]."""

REFERENCE_FREE = ("scenario", "controller")
"""Axes left free when choosing the reference runs (one run per controller and scenario)."""

MODEL_ERROR_FREE = ("scenario", "controller", "model_error")
"""Axes left free in the model-error figure."""

HEATMAP_FREE = ("scenario", "controller", "friction", "mu", "speed_profile")
"""Axes left free in the friction x speed heatmap."""


@dataclass(frozen=True)
class FigureEntry:
    """A figure of the report: ``title``, ``path`` relative to the output directory (None when
    skipped) and ``caption`` (what it shows, or why it was skipped)."""

    title: str
    path: str | None
    caption: str


@dataclass(frozen=True)
class ReferenceRuns:
    """The reference runs of a scenario: ``runs`` holds (kpis.csv row, time series) per
    controller; ``condition`` describes the reference condition; ``absent`` says which
    controllers have no run or no time series there."""

    scenario: str
    condition: str
    runs: tuple[tuple[pd.Series, pd.DataFrame], ...]
    absent: tuple[str, ...]


def reference_runs(results: CampaignResults, scenario: str) -> ReferenceRuns:
    """Per controller of ``scenario``, its run at the reference condition with the first seed."""
    in_scenario = results.runs[results.runs["scenario"] == scenario]
    at_reference = results.at_reference(in_scenario, REFERENCE_FREE)
    chosen = at_reference.groupby("controller", sort=False).head(1)
    runs, absent = [], []
    for name in results.orders["controller"]:
        if name not in set(in_scenario["controller"]):
            continue
        rows = chosen[chosen["controller"] == name]
        if rows.empty:
            absent.append(f"{name} has no run at the reference condition")
            continue
        row = rows.iloc[0]
        series = results.timeseries(row["run_id"])
        if series is None:
            absent.append(f"{name}: run {row['run_id']} has no time-series file")
        else:
            runs.append((row, series))
    first = at_reference.iloc[0]
    condition = "; ".join(filter(None, (condition_text(results, first, REFERENCE_FREE), f"seed {first['seed']}")))
    return ReferenceRuns(scenario, condition, tuple(runs), tuple(absent))


def make_figures(results: CampaignResults, summary: pd.DataFrame, out_dir: Path) -> list[FigureEntry]:
    """Draw every figure into ``out_dir/figures``; one entry per figure, written or skipped."""
    figures_dir = out_dir / "figures"
    entries = []
    for scenario in results.orders["scenario"]:
        reference = reference_runs(results, scenario)
        cells = summary[summary["scenario"] == scenario]
        entries += [
            tracking_figure(reference, figures_dir),
            steering_figure(reference, figures_dir),
            pbc_gain_figure(reference, figures_dir),
            model_error_figure(results, cells, scenario, figures_dir),
            friction_speed_figure(results, cells, scenario, figures_dir),
        ]
    return entries


# --- drawing helpers -----------------------------------------------------------------------


def _new_figure(rows: int, columns: int, size: tuple[float, float]) -> tuple[Any, np.ndarray]:
    """A figure on an Agg canvas and its axes as a 2-D array."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(figure)
    return figure, np.atleast_2d(figure.subplots(rows, columns, squeeze=False))


def _save(figure: Any, figures_dir: Path, name: str) -> str:
    """Write ``figure`` as ``figures_dir/name`` atomically; the path relative to the output directory."""
    figures_dir.mkdir(parents=True, exist_ok=True)
    path = figures_dir / name
    partial = path.with_name(path.name + ".partial")
    figure.savefig(partial, dpi=DPI, format="png")
    os.replace(partial, path)
    return f"{figures_dir.name}/{name}"


def _file_name(kind: str, scenario: str) -> str:
    return f"{kind}_{re.sub(r'[^A-Za-z0-9_.-]+', '_', scenario)}.png"


def _run_label(row: pd.Series) -> str:
    return row["controller"] if row["status"] == "ok" else f"{row['controller']} ({row['status']})"


def _reference_caption(reference: ReferenceRuns, shows: str) -> str:
    caption = f"{shows} Runs: {reference.condition}."
    if reference.absent:
        caption += f" Not shown: {'; '.join(reference.absent)}."
    return caption


def _other_axes(results: CampaignResults, cells: pd.DataFrame, free: tuple[str, ...]) -> str:
    """`` Other axes: ...`` for the varying axes held at their reference value, or nothing."""
    text = condition_text(results, cells.iloc[0], free)
    return f" Other axes: {text}." if text else ""


def _skipped(title: str, reason: str) -> FigureEntry:
    return FigureEntry(title, None, f"skipped: {reason}")


# --- the figures ---------------------------------------------------------------------------


def tracking_figure(reference: ReferenceRuns, figures_dir: Path) -> FigureEntry:
    """Paths, lateral error and yaw-rate error over time of every controller (Tagne Fig. 9),
    drawn by :func:`draw_tracking`."""
    title = f"Paths, lateral and yaw-rate errors, {reference.scenario} (cf. Tagne Fig. 9)"
    if not reference.runs:
        return _skipped(title, f"no time series at the reference condition ({'; '.join(reference.absent)})")
    path = _save(draw_tracking(reference), figures_dir, _file_name("tracking", reference.scenario))
    return FigureEntry(title, path, _reference_caption(
        reference, "Top: centre-of-gravity paths and the reference path; middle: lateral error "
                   "(left of the path positive); bottom: yaw rate minus reference yaw rate."))


def draw_tracking(reference: ReferenceRuns) -> Any:
    """The tracking figure of ``reference``'s runs (at least one) as a matplotlib Figure.

    The reference path is recovered from the longest run: the foot point is the centre of
    gravity moved by ``-lateral_error`` along the path's left normal, the path heading being
    ``yaw - heading_error``.
    """
    figure, axes = _new_figure(3, 1, (7.5, 10.0))
    path_axes, lateral_axes, yaw_axes = axes[:, 0]
    longest = max((series for _, series in reference.runs), key=len)
    heading = longest["yaw"] - longest["heading_error"]
    path_axes.plot(longest["x"] + longest["lateral_error"] * np.sin(heading),
                   longest["y"] - longest["lateral_error"] * np.cos(heading), "k--", lw=1.0, label="reference")
    for row, series in reference.runs:
        label = _run_label(row)
        path_axes.plot(series["x"], series["y"], lw=1.0, label=label)
        lateral_axes.plot(series["t"], series["lateral_error"], lw=1.0, label=label)
        yaw_axes.plot(series["t"], series["yaw_rate"] - series["yaw_rate_ref"], lw=1.0, label=label)
    path_axes.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="paths")
    lateral_axes.set(xlabel="t [s]", ylabel="lateral error [m]")
    yaw_axes.set(xlabel="t [s]", ylabel="yaw-rate error [rad/s]")
    for panel in axes[:, 0]:
        panel.grid(alpha=0.3)
        panel.legend(fontsize="small")
    return figure


def steering_figure(reference: ReferenceRuns, figures_dir: Path) -> FigureEntry:
    """Road-wheel steering angle over time of every controller (Tagne Fig. 10)."""
    title = f"Steering angle, {reference.scenario} (cf. Tagne Fig. 10)"
    if not reference.runs:
        return _skipped(title, f"no time series at the reference condition ({'; '.join(reference.absent)})")
    figure, axes = _new_figure(1, 1, (7.5, 4.0))
    panel = axes[0, 0]
    for row, series in reference.runs:
        panel.plot(series["t"], series["steer"], lw=1.0, label=_run_label(row))
    panel.set(xlabel="t [s]", ylabel="steering angle [rad]")
    panel.grid(alpha=0.3)
    panel.legend(fontsize="small")
    path = _save(figure, figures_dir, _file_name("steering", reference.scenario))
    return FigureEntry(title, path, _reference_caption(reference, "Road-wheel angle after the actuator."))


def pbc_gain_figure(reference: ReferenceRuns, figures_dir: Path) -> FigureEntry:
    """The PBC-PI nonlinear gain ``ke`` over time, above the path curvature (Tagne Fig. 11)."""
    title = f"PBC-PI gain ke, {reference.scenario} (cf. Tagne Fig. 11)"
    gain_runs = [(row, series) for row, series in reference.runs if "ctrl_ke" in series.columns]
    if not gain_runs:
        return _skipped(title, f"no reference run of {reference.scenario} logs the PBC gain (ctrl_ke)")
    figure, axes = _new_figure(2, 1, (7.5, 6.0))
    gain_axes, curvature_axes = axes[:, 0]
    for row, series in gain_runs:
        gain_axes.plot(series["t"], series["ctrl_ke"], lw=1.0, label=_run_label(row))
    curvature = gain_runs[0][1]
    curvature_axes.plot(curvature["t"], curvature["curvature_ref"], "k", lw=1.0)
    gain_axes.set(xlabel="t [s]", ylabel="ke [-]")
    gain_axes.legend(fontsize="small")
    curvature_axes.set(xlabel="t [s]", ylabel="path curvature [1/m]")
    for panel in axes[:, 0]:
        panel.grid(alpha=0.3)
    path = _save(figure, figures_dir, _file_name("pbc_gain", reference.scenario))
    return FigureEntry(title, path, _reference_caption(
        reference, "Top: ke = cosh(k0 e_sat) (Tagne (56)); bottom: curvature of the reference path."))


def model_error_figure(results: CampaignResults, cells: pd.DataFrame, scenario: str,
                       figures_dir: Path) -> FigureEntry:
    """Max lateral error against the controller-model error level, one panel per perturbed
    parameter, one line per controller (after Tagne Figs. 12-13).

    Only model errors perturbing a single parameter are plotted; the nominal cell is the 0 %
    point of every panel. Points are means over seeds with their 95 % intervals; a cell
    without an ok run is an ``x`` at the top of its panel.
    """
    title = f"Max lateral error against model error, {scenario} (cf. Tagne Figs. 12-13)"
    cells = results.at_reference(cells, MODEL_ERROR_FREE)
    present = set(cells["model_error"])
    fields: dict[str, list[str]] = {}
    several = []
    for name in results.orders["model_error"]:
        error = results.model_errors[name]
        if name not in present or error.nominal:
            continue
        if error.single is None:
            several.append(error.label)
        else:
            fields.setdefault(error.single[0], []).append(name)
    if not fields:
        return _skipped(title, f"no model error of a single parameter in {scenario}")
    nominal = results.nominal_model_error if results.nominal_model_error in present else None
    figure, axes = _new_figure(1, len(fields), (4.5 * len(fields), 4.0))
    for panel, (field_name, names) in zip(axes[0], fields.items()):
        levels = sorted([(0.0, nominal)] * bool(nominal)
                        + [(100.0 * results.model_errors[name].single[1], name) for name in names])
        for number, controller in enumerate(results.orders["controller"]):
            mine = cells[cells["controller"] == controller].set_index("model_error")
            points = [(x, mine.loc[name]) for x, name in levels if name in mine.index]
            if not points:
                continue
            color = f"C{number}"
            xs = np.array([x for x, _ in points])
            means = np.array([cell["max_abs_lateral_error_mean"] for _, cell in points])
            half = np.nan_to_num(np.array([cell["max_abs_lateral_error_ci95"] for _, cell in points]))
            panel.errorbar(xs, means, yerr=half, color=color, marker="o", capsize=3, lw=1.0, label=controller)
            failed = [x for x, cell in points if cell["n_ok"] == 0]
            if failed:
                panel.plot(failed, [0.97] * len(failed), "x", color=color, ms=9, label="no run ended ok",
                           transform=panel.get_xaxis_transform())
        panel.axhline(results.lateral_bound, color="grey", ls="--", lw=1.0,
                      label=f"bound {format_number(results.lateral_bound)} m")
        panel.set(xlabel=f"error on {field_name} [%]", ylabel="max |lateral error| [m]", title=field_name)
        panel.grid(alpha=0.3)
    legend = {}
    for panel in axes[0]:
        for handle, label in zip(*panel.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    figure.legend(legend.values(), legend.keys(), loc="outside right upper", fontsize="small")
    path = _save(figure, figures_dir, _file_name("model_error", scenario))
    caption = ("Mean over the seeds that ended ok of the max |lateral error|, with 95 % intervals (the tables "
               "give the success rates); x at the top: no run ended ok."
               f"{_other_axes(results, cells, MODEL_ERROR_FREE)}")
    if several:
        caption += f" Not plotted (several parameters at once): {', '.join(several)}."
    return FigureEntry(title, path, caption)


def friction_speed_figure(results: CampaignResults, cells: pd.DataFrame, scenario: str,
                          figures_dir: Path) -> FigureEntry:
    """Heatmap of the mean max lateral error over friction (rows) x speed profile (columns),
    one panel per controller, on a shared colour scale."""
    title = f"Max lateral error over friction and speed profile, {scenario}"
    cells = results.at_reference(cells, HEATMAP_FREE)
    frictions = [name for name in results.orders["friction"] if name in set(cells["friction"])]
    speeds = [name for name in results.orders["speed_profile"] if name in set(cells["speed_profile"])]
    if len(frictions) < 2 or len(speeds) < 2:
        return _skipped(title, f"{scenario} has {len(frictions)} friction(s) and {len(speeds)} speed profile(s); "
                               "the heatmap needs two or more of each")
    controllers = [name for name in results.orders["controller"] if name in set(cells["controller"])]
    matrices, notes = {}, {}
    for controller in controllers:
        mine = cells[cells["controller"] == controller].set_index(["friction", "speed_profile"])
        matrix = np.full((len(frictions), len(speeds)), math.nan)
        texts = np.full(matrix.shape, "—", dtype=object)
        for i, friction in enumerate(frictions):
            for j, speed in enumerate(speeds):
                if (friction, speed) not in mine.index:
                    continue
                cell = mine.loc[(friction, speed)]
                matrix[i, j] = cell["max_abs_lateral_error_mean"]
                texts[i, j] = "failed" if cell["n_ok"] == 0 else format_number(matrix[i, j])
                if 0 < cell["n_ok"] < cell["runs"]:
                    texts[i, j] += f"\n{cell['n_ok']}/{cell['runs']} ok"
        matrices[controller], notes[controller] = matrix, texts
    finite = np.concatenate([matrix[np.isfinite(matrix)] for matrix in matrices.values()])
    top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    figure, axes = _new_figure(1, len(controllers), (3.2 * len(controllers) + 1.5, 0.6 * len(frictions) + 2.0))
    image = None
    for panel, controller in zip(axes[0], controllers):
        matrix = matrices[controller]
        image = panel.imshow(np.ma.masked_invalid(matrix), vmin=0.0, vmax=top, cmap="viridis", aspect="auto")
        for (i, j), value in np.ndenumerate(matrix):
            shade = "white" if not math.isfinite(value) or value < 0.6 * top else "black"
            panel.text(j, i, notes[controller][i, j], ha="center", va="center", fontsize="small", color=shade)
        panel.set_xticks(range(len(speeds)), speeds, rotation=30, ha="right")
        panel.set_yticks(range(len(frictions)), [results.label("friction", name) for name in frictions])
        panel.set(title=controller, xlabel="speed profile")
    figure.colorbar(image, ax=axes[0].tolist(), label="max |lateral error| [m]")
    path = _save(figure, figures_dir, _file_name("friction_speed", scenario))
    return FigureEntry(title, path, ("Mean over seeds of the max |lateral error| [m] of the runs that ended ok "
                                     "(k/n ok when not all did); failed: no run ended ok; —: no such run."
                                     f"{_other_axes(results, cells, HEATMAP_FREE)}"))
