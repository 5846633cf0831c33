"""The campaign figures, after Tagne et al. Figs. 9-13, and a friction x speed heatmap.

matplotlib is imported inside :func:`new_figure` only, and figures are drawn on an explicit
Agg canvas (no pyplot, no global backend switch). Every figure is written twice, as PNG at
:data:`DPI` and as PDF (vector, for papers). Each figure function returns a
:class:`FigureEntry`; a figure whose data is absent is skipped with the reason in its entry.

Which runs are drawn: ``where`` (``evaluate report DIR --where friction=wet``) keeps the runs
with those axis values. Of what is left, every value of :data:`DRAWN_AXES` (friction, speed
profile) that the campaign sweeps gets figures of its own (file names end with the values);
every other axis is held at its reference value (:meth:`CampaignResults.at_reference`: the
nominal model error, the first vehicle, ... in report order) and each controller's time
series is that of its representative seed (:func:`representative_run`: a run with the status
most of its seeds ended with, of median max |lateral error| among those). Failed runs are drawn up to where they failed, marked ``x`` there, but the
y-limits come from the runs that ended ok. The paper's figure numbers appear in titles only
for a paper comparison (:func:`evaluator.report.claims.is_paper_comparison`).
"""

from __future__ import annotations

import itertools
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd

from evaluator.report.claims import is_paper_comparison
from evaluator.report.results import AXES, CampaignResults, ReportError
from evaluator.report.summary import condition_text
from evaluator.report.tables import format_number
from evaluator.status import Status

DPI = 200
"""Resolution of the PNG files [dots per inch]; the PDF files are vector graphics."""

FORMATS = ("png", "pdf")
"""The files written per figure."""

DRAWN_AXES = ("friction", "speed_profile")
"""Axes whose every swept value gets figures of its own (unless ``where`` fixes it)."""

WHERE_AXES = (*AXES, "seed")
"""Axes ``where`` may name."""

Y_MARGIN = 0.05
"""Share of the ok runs' range added above and below it as y-limits."""

REFERENCE_FREE = ("scenario", "controller")
"""Axes left free when choosing the reference runs (one run per controller and scenario)."""

MODEL_ERROR_FREE = ("scenario", "controller", "model_error")
"""Axes left free in the model-error figure."""

HEATMAP_FREE = ("scenario", "controller", "friction", "mu", "speed_profile")
"""Axes left free in the friction x speed heatmap."""


@dataclass(frozen=True)
class FigureEntry:
    """A figure of the report: ``title``, ``path`` of the PNG relative to the output directory
    (None when skipped; the PDF is beside it, :attr:`pdf`) and ``caption`` (what it shows, or
    why it was skipped)."""

    title: str
    path: str | None
    caption: str

    @property
    def pdf(self) -> str | None:
        """The PDF file of the figure, relative to the output directory."""
        return None if self.path is None else str(Path(self.path).with_suffix(".pdf"))


def parse_where(items: Iterable[str], results: CampaignResults) -> dict[str, str]:
    """``axis=value`` items (``--where``) as a mapping, checked against the campaign's axes
    and values; a :class:`ReportError` names what is allowed."""
    where: dict[str, str] = {}
    for item in items:
        axis, sep, value = item.partition("=")
        if not sep or axis not in WHERE_AXES:
            raise ReportError(f"--where {item}: give AXIS=VALUE with AXIS one of {', '.join(WHERE_AXES)}")
        present = ([str(seed) for seed in sorted(set(results.runs["seed"]))] if axis == "seed"
                   else list(results.orders[axis]))
        if value not in present:
            raise ReportError(f"--where {item}: {axis} has no value {value!r} in {results.directory}; "
                              f"values: {', '.join(present)}")
        if axis in where and where[axis] != value:
            raise ReportError(f"--where {item}: {axis} is already {where[axis]!r}; one value per axis")
        where[axis] = value
    return where


def select(frame: pd.DataFrame, where: Mapping[str, str]) -> pd.DataFrame:
    """The rows of ``frame`` (runs or summary cells) with the ``where`` values; axes the frame
    has no column for (``seed`` in summary cells) are ignored."""
    for axis, value in where.items():
        if axis in frame.columns:
            frame = frame[frame[axis].astype(str) == value]
    return frame


@dataclass(frozen=True)
class Condition:
    """Values of the drawn axes that one set of figures shows (empty: one set per scenario)."""

    values: tuple[tuple[str, str], ...]

    def rows(self, frame: pd.DataFrame) -> pd.DataFrame:
        """The rows of ``frame`` at this condition."""
        return select(frame, dict(self.values))

    def suffix(self) -> str:
        """What file names get appended: ``_wet_fast``, or nothing."""
        return "".join(f"_{value}" for _, value in self.values)


def conditions(results: CampaignResults, runs: pd.DataFrame) -> list[Condition]:
    """One :class:`Condition` per combination of the values ``runs`` holds of the
    :data:`DRAWN_AXES` the campaign sweeps, in report order (so a figure's file name is the
    same whether ``where`` chose its condition or not)."""
    axes = [axis for axis in DRAWN_AXES if results.varying(axis)]
    present = set(map(tuple, runs[axes].to_numpy())) if axes else {()}
    orders = [results.orders[axis] for axis in axes]
    return [Condition(tuple(zip(axes, combination))) for combination in itertools.product(*orders)
            if combination in present]


@dataclass(frozen=True)
class ReferenceRuns:
    """The reference runs of a scenario: ``runs`` holds (kpis.csv row, time series) per
    controller; ``condition`` describes the reference condition; ``absent`` says which
    controllers have no run or no time series there."""

    scenario: str
    condition: str
    runs: tuple[tuple[pd.Series, pd.DataFrame], ...]
    absent: tuple[str, ...]


def reference_runs(results: CampaignResults, runs: pd.DataFrame, scenario: str) -> ReferenceRuns:
    """Per controller of ``scenario`` in ``runs``, its representative run at the reference
    condition of the axes other than scenario and controller."""
    in_scenario = runs[runs["scenario"] == scenario]
    at_reference = results.at_reference(in_scenario, REFERENCE_FREE)
    found, absent, seeds = [], [], {}
    for name in results.orders["controller"]:
        if name not in set(in_scenario["controller"]):
            continue
        rows = at_reference[at_reference["controller"] == name]
        if rows.empty:
            absent.append(f"{name} has no run at the reference condition")
            continue
        row = representative_run(rows)
        seeds[name] = row["seed"]
        series = results.timeseries(row["run_id"])
        if series is None:
            absent.append(f"{name}: run {row['run_id']} has no time-series file")
        else:
            found.append((row, series))
    first = at_reference.iloc[0]
    if len(set(seeds.values())) <= 1:
        seed_text = f"seed {next(iter(seeds.values()), first['seed'])}"
    else:
        seed_text = "representative seed " + ", ".join(f"{name} {seed}" for name, seed in seeds.items())
    condition = "; ".join(filter(None, (condition_text(results, first, REFERENCE_FREE), seed_text)))
    return ReferenceRuns(scenario, condition, tuple(found), tuple(absent))


def representative_run(rows: pd.DataFrame) -> pd.Series:
    """The run that stands for one controller's seeds: among the runs with the status most of
    them ended with (ties: in the order of :class:`~evaluator.status.Status`), the one of median
    max |lateral error| (the lower median for an even count; then the first seed)."""
    statuses = rows["status"].value_counts()
    order = [str(status) for status in Status]
    common = min(statuses[statuses == statuses.max()].index, key=order.index)
    candidates = rows[rows["status"] == common].sort_values(["max_abs_lateral_error", "seed"], kind="stable")
    return candidates.iloc[(len(candidates) - 1) // 2]


def make_figures(results: CampaignResults, summary: pd.DataFrame, out_dir: Path,
                 where: Mapping[str, str] | None = None) -> list[FigureEntry]:
    """Draw every figure into ``out_dir/figures`` for the runs with the ``where`` axis values
    (see the module docstring); one entry per figure, written or skipped."""
    where = dict(where or {})
    figures_dir = out_dir / "figures"
    runs, cells = select(results.runs, where), select(summary, where)
    paper = is_paper_comparison(results)
    entries = []
    for scenario in results.orders["scenario"]:
        mine = runs[runs["scenario"] == scenario]
        if mine.empty:
            continue
        scenario_cells = cells[cells["scenario"] == scenario]
        for condition in conditions(results, mine):
            reference = reference_runs(results, condition.rows(mine), scenario)
            name = scenario + condition.suffix()
            entries += [
                tracking_figure(reference, figures_dir, name, paper),
                steering_figure(reference, figures_dir, name, paper),
                pbc_gain_figure(reference, figures_dir, name, paper),
                model_error_figure(results, condition.rows(scenario_cells), name, figures_dir, paper),
            ]
        entries.append(friction_speed_figure(results, scenario_cells, scenario, figures_dir))
    return entries


# --- drawing helpers -----------------------------------------------------------------------


def new_figure(rows: int, columns: int, size: tuple[float, float], **grid: Any) -> tuple[Any, np.ndarray]:
    """A figure on an Agg canvas and its axes as a 2-D array (``grid``: ``subplots`` options)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(figure)
    return figure, np.atleast_2d(figure.subplots(rows, columns, squeeze=False, **grid))


def save_figure(figure: Any, folder: Path, stem: str) -> list[Path]:
    """Write ``figure`` as ``folder/stem.png`` (:data:`DPI`) and ``folder/stem.pdf``, each
    atomically; the paths written, PNG first."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for extension in FORMATS:
        path = folder / f"{stem}.{extension}"
        partial = path.with_name(path.name + ".partial")
        figure.savefig(partial, dpi=DPI, format=extension)
        figure.set_layout_engine("none")  # the layout of the first file holds for the next
        os.replace(partial, path)
        written.append(path)
    return written


def _save(figure: Any, figures_dir: Path, kind: str, name: str) -> str:
    """Write the figure ``kind_name`` (PNG and PDF); the PNG's path relative to the output directory."""
    stem = f"{kind}_{re.sub(r'[^A-Za-z0-9_.-]+', '_', name)}"
    save_figure(figure, figures_dir, stem)
    return f"{figures_dir.name}/{stem}.png"


def _title(text: str, figure_number: str, paper: bool) -> str:
    return f"{text} (cf. Tagne {figure_number})" if paper else text


def ok_limits(panel: Any, values: Iterable[np.ndarray], axis: str = "y") -> None:
    """Set the ``axis`` limits of ``panel`` to the range of ``values`` (the ok runs' data)
    with :data:`Y_MARGIN`; nothing when they hold no finite value."""
    finite = [v[np.isfinite(v)] for v in (np.asarray(value, dtype=float) for value in values)]
    finite = [v for v in finite if v.size]
    if not finite:
        return
    low, high = min(float(v.min()) for v in finite), max(float(v.max()) for v in finite)
    pad = Y_MARGIN * (high - low) if high > low else max(abs(high), 1e-3) * Y_MARGIN
    (panel.set_ylim if axis == "y" else panel.set_xlim)(low - pad, high + pad)


def mark_end(panel: Any, x: np.ndarray, y: np.ndarray, color: str) -> None:
    """An ``x`` at the last sample of a failed run, kept inside the panel's current limits."""
    (x_low, x_high), (y_low, y_high) = panel.get_xlim(), panel.get_ylim()
    panel.plot([np.clip(x[-1], x_low, x_high)], [np.clip(y[-1], y_low, y_high)], "x", color=color, ms=8,
               clip_on=False)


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


def _ok(row: pd.Series) -> bool:
    return row["status"] == "ok"


def _draw_runs(panel: Any, runs: tuple[tuple[pd.Series, pd.DataFrame], ...], x: str, y: Any) -> None:
    """One line per run of ``y`` (a column, or a function of the series) over column ``x``;
    y-limits from the runs that ended ok (all runs when none did); failed runs marked at their end."""
    values = [(row, series[x].to_numpy(), (y(series) if callable(y) else series[y]).to_numpy())
              for row, series in runs]
    lines = [panel.plot(xs, ys, lw=1.0, label=_run_label(row))[0] for row, xs, ys in values]
    ok = [ys for row, _, ys in values if _ok(row)] or [ys for _, _, ys in values]
    ok_limits(panel, ok)
    for (row, xs, ys), line in zip(values, lines):
        if not _ok(row) and len(xs):
            mark_end(panel, xs, ys, line.get_color())


def tracking_figure(reference: ReferenceRuns, figures_dir: Path, name: str, paper: bool = False) -> FigureEntry:
    """Paths, lateral error and yaw-rate error over time of every controller (Tagne Fig. 9),
    drawn by :func:`draw_tracking`."""
    title = _title(f"Paths, lateral and yaw-rate errors, {name}", "Fig. 9", paper)
    if not reference.runs:
        return _skipped(title, f"no time series at the reference condition ({'; '.join(reference.absent)})")
    path = _save(draw_tracking(reference), figures_dir, "tracking", name)
    return FigureEntry(title, path, _reference_caption(
        reference, "Top: centre-of-gravity paths and the reference path; middle: lateral error "
                   "(left of the path positive); bottom: yaw rate minus reference yaw rate."))


def draw_tracking(reference: ReferenceRuns) -> Any:
    """The tracking figure of ``reference``'s runs (at least one) as a matplotlib Figure.

    The reference path is recovered from the longest run that ended ok (else the longest):
    the foot point is the centre of gravity moved by ``-lateral_error`` along the path's left
    normal, the path heading being ``yaw - heading_error``. The path panel's limits come from
    the reference path.
    """
    figure, axes = new_figure(3, 1, (7.5, 10.0))
    path_axes, lateral_axes, yaw_axes = axes[:, 0]
    longest = max((series for row, series in reference.runs if _ok(row)), key=len,
                  default=max((series for _, series in reference.runs), key=len))
    heading = longest["yaw"] - longest["heading_error"]
    reference_x = longest["x"] + longest["lateral_error"] * np.sin(heading)
    reference_y = longest["y"] - longest["lateral_error"] * np.cos(heading)
    path_axes.plot(reference_x, reference_y, "k--", lw=1.0, label="reference")
    for row, series in reference.runs:
        line = path_axes.plot(series["x"], series["y"], lw=1.0, label=_run_label(row))[0]
        if not _ok(row) and len(series):
            path_axes.plot(series["x"].iloc[-1:], series["y"].iloc[-1:], "x", color=line.get_color(), ms=8)
    path_axes.set(xlabel="x [m]", ylabel="y [m]", title="paths")
    path_axes.ignore_existing_data_limits = True  # the limits of the reference path, not of a failed run
    path_axes.update_datalim(np.column_stack([reference_x, reference_y]))
    path_axes.set_aspect("equal", adjustable="datalim")
    path_axes.autoscale_view()
    _draw_runs(lateral_axes, reference.runs, "t", "lateral_error")
    _draw_runs(yaw_axes, reference.runs, "t", lambda series: series["yaw_rate"] - series["yaw_rate_ref"])
    lateral_axes.set(xlabel="t [s]", ylabel="lateral error [m]")
    yaw_axes.set(xlabel="t [s]", ylabel="yaw-rate error [rad/s]")
    for panel in axes[:, 0]:
        panel.grid(alpha=0.3)
        panel.legend(fontsize="small")
    return figure


def steering_figure(reference: ReferenceRuns, figures_dir: Path, name: str, paper: bool = False) -> FigureEntry:
    """Road-wheel steering angle over time of every controller (Tagne Fig. 10)."""
    title = _title(f"Steering angle, {name}", "Fig. 10", paper)
    if not reference.runs:
        return _skipped(title, f"no time series at the reference condition ({'; '.join(reference.absent)})")
    figure, axes = new_figure(1, 1, (7.5, 4.0))
    panel = axes[0, 0]
    _draw_runs(panel, reference.runs, "t", "steer")
    panel.set(xlabel="t [s]", ylabel="steering angle [rad]")
    panel.grid(alpha=0.3)
    panel.legend(fontsize="small")
    path = _save(figure, figures_dir, "steering", name)
    return FigureEntry(title, path, _reference_caption(reference, "Road-wheel angle after the actuator."))


def pbc_gain_figure(reference: ReferenceRuns, figures_dir: Path, name: str, paper: bool = False) -> FigureEntry:
    """The PBC-PI nonlinear gain ``ke`` over time, above the path curvature (Tagne Fig. 11)."""
    title = _title(f"PBC-PI gain ke, {name}", "Fig. 11", paper)
    gain_runs = tuple((row, series) for row, series in reference.runs if "ctrl_ke" in series.columns)
    if not gain_runs:
        return _skipped(title, f"no reference run of {name} logs the PBC gain (ctrl_ke)")
    figure, axes = new_figure(2, 1, (7.5, 6.0))
    gain_axes, curvature_axes = axes[:, 0]
    _draw_runs(gain_axes, gain_runs, "t", "ctrl_ke")
    curvature = max(gain_runs, key=lambda run: len(run[1]))[1]
    curvature_axes.plot(curvature["t"], curvature["curvature_ref"], "k", lw=1.0)
    gain_axes.set(xlabel="t [s]", ylabel="ke [-]")
    gain_axes.legend(fontsize="small")
    curvature_axes.set(xlabel="t [s]", ylabel="path curvature [1/m]")
    for panel in axes[:, 0]:
        panel.grid(alpha=0.3)
    path = _save(figure, figures_dir, "pbc_gain", name)
    return FigureEntry(title, path, _reference_caption(
        reference, "Top: ke = cosh(k0 e_sat) (Tagne (56)); bottom: curvature of the reference path."))


def log_scale_interval(mean: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper ends of a 95 % interval of a positive mean, computed on the log scale.

    By the delta method the standard error of ``log(mean)`` is ``se / mean``; with the
    Student-t half-width ``half = t se`` of the mean the interval is
    ``[mean exp(-half / mean), mean exp(half / mean)]``: never below 0, asymmetric, and close to
    ``mean ± half`` when ``half`` is small against ``mean``. NaN where ``mean <= 0`` or
    ``half`` is NaN (no interval).
    """
    mean, half = np.asarray(mean, dtype=float), np.asarray(half, dtype=float)
    usable = (mean > 0) & np.isfinite(half)
    ratio = np.divide(half, mean, out=np.full(mean.shape, math.nan), where=usable)
    return mean * np.exp(-ratio), mean * np.exp(ratio)


def model_error_figure(results: CampaignResults, cells: pd.DataFrame, name: str, figures_dir: Path,
                       paper: bool = False) -> FigureEntry:
    """Max lateral error against the controller-model error level, one panel per perturbed
    parameter, one line per controller (after Tagne Figs. 12-13).

    Only model errors perturbing a single parameter are plotted; the nominal cell is the 0 %
    point of every panel. Points are means over seeds with 95 % intervals computed on the log
    scale (:func:`log_scale_interval`: the KPI is a maximum of |e|, never negative, and so is
    its interval); a cell without an ok run is an ``x`` at the top of its panel.
    """
    title = _title(f"Max lateral error against model error, {name}", "Figs. 12-13", paper)
    cells = results.at_reference(cells, MODEL_ERROR_FREE)
    present = set(cells["model_error"])
    fields: dict[str, list[str]] = {}
    several = []
    for error_name in results.orders["model_error"]:
        error = results.model_errors[error_name]
        if error_name not in present or error.nominal:
            continue
        if error.single is None:
            several.append(error.label)
        else:
            fields.setdefault(error.single[0], []).append(error_name)
    if not fields:
        return _skipped(title, f"no model error of a single parameter in {name}")
    nominal = results.nominal_model_error if results.nominal_model_error in present else None
    figure, axes = new_figure(1, len(fields), (4.5 * len(fields), 4.0))
    for panel, (field_name, names) in zip(axes[0], fields.items()):
        levels = sorted([(0.0, nominal)] * bool(nominal)
                        + [(100.0 * results.model_errors[n].single[1], n) for n in names])
        for number, controller in enumerate(results.orders["controller"]):
            mine = cells[cells["controller"] == controller].set_index("model_error")
            points = [(x, mine.loc[n]) for x, n in levels if n in mine.index]
            if not points:
                continue
            color = f"C{number}"
            xs = np.array([x for x, _ in points])
            means = np.array([cell["max_abs_lateral_error_mean"] for _, cell in points], dtype=float)
            low, high = log_scale_interval(means, [cell["max_abs_lateral_error_ci95"] for _, cell in points])
            bars = np.nan_to_num(np.vstack([means - low, high - means]))
            panel.errorbar(xs, means, yerr=bars, color=color, marker="o", capsize=3, lw=1.0, label=controller)
            failed = [x for x, cell in points if cell["n_ok"] == 0]
            if failed:
                panel.plot(failed, [0.97] * len(failed), "x", color=color, ms=9, label="no run ended ok",
                           transform=panel.get_xaxis_transform())
        panel.axhline(results.lateral_bound, color="grey", ls="--", lw=1.0,
                      label=f"bound {format_number(results.lateral_bound)} m")
        panel.set(xlabel=f"error on {field_name} [%]", ylabel="max |lateral error| [m]", title=field_name)
        panel.set_ylim(bottom=0.0)
        panel.grid(alpha=0.3)
    legend = {}
    for panel in axes[0]:
        for handle, label in zip(*panel.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    figure.legend(legend.values(), legend.keys(), loc="outside right upper", fontsize="small")
    path = _save(figure, figures_dir, "model_error", name)
    caption = ("Mean over the seeds that ended ok of the max |lateral error|, with 95 % intervals on the log "
               "scale (mean × exp(±h/mean), h the Student-t half-width of summary.csv; they stay above 0); "
               "the tables give the success rates; x at the top: no run ended ok."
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
    figure, axes = new_figure(1, len(controllers), (3.2 * len(controllers) + 1.5, 0.6 * len(frictions) + 2.0))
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
    path = _save(figure, figures_dir, "friction_speed", scenario)
    return FigureEntry(title, path, ("Mean over seeds of the max |lateral error| [m] of the runs that ended ok "
                                     "(k/n ok when not all did); failed: no run ended ok; —: no such run."
                                     f"{_other_axes(results, cells, HEATMAP_FREE)}"))
