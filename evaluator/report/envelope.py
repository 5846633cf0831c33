"""Figures of an operating envelope (``evaluate envelope``), from its ``envelope.csv`` table.

- ``figures/envelope_<scenario>``: the boundary per controller: for each cell a bar from its
  failing to its passing value (passing ``o``, failing ``x``; the values written beside it, and
  whether the scan was not monotonic), one colour per combination of
  the other axes that vary (speed profile, seed, ...); cells without a change over the range
  are written as ``all pass`` / ``all fail`` (or ``error``) at mid-range.
- ``figures/envelope_speed_<scenario>``, when the campaign sweeps two or more constant speed
  profiles: the boundary against the speed (the middle of each bracket, the bracket as an
  error bar), one line per controller and combination of the other varying axes; the speeds
  whose cell has no bracket are named in the line's legend entry.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd

from evaluator.campaign.envelope_search import SEARCH_AXES
from evaluator.campaign.values import Search
from evaluator.envelope.bisection import BRACKETED
from evaluator.report.figures import _save, new_figure

FIGURES_DIR = "figures"
RESULT_TEXT = {"all_pass": "all pass", "all_fail": "all fail", "error": "error"}
"""How a cell without a bracket is written in the figure."""
SERIES_SEPARATION = 0.6
"""Width of the controller's slot the series of one controller spread over (slots are 1 apart)."""
_NOT_SERIES = ("scenario", "controller", "result", "passing", "failing", "runs", "monotonic", "passing_run_id",
               "failing_run_id")


def _series_columns(rows: pd.DataFrame, also: tuple[str, ...] = ()) -> list[str]:
    """The axis columns (other than scenario, controller and ``also``) with more than one value."""
    return [column for column in rows.columns if column not in (*_NOT_SERIES, *also)
            and rows[column].astype(str).nunique() > 1]


def _label(row: pd.Series, columns: list[str]) -> str:
    return ", ".join(f"{column}={row[column]}" for column in columns) or "all cells"


def _axis_label(search: Search) -> str:
    unit = SEARCH_AXES[search.axis].unit
    return f"{search.axis}" + ("" if unit == "-" else f" [{unit}]")


def boundary_figure(rows: pd.DataFrame, search: Search, scenario: str, figures_dir: Path) -> str:
    """The boundary per controller on ``scenario``; the PNG's path relative to the output folder."""
    controllers = list(dict.fromkeys(rows["controller"]))
    series = _series_columns(rows)
    labels = list(dict.fromkeys(_label(row, series) for _, row in rows.iterrows()))
    figure, panels = new_figure(1, 1, (max(5.5, 1.3 * len(controllers) + 2.5), 4.0))
    panel = panels[0, 0]
    colors = [f"C{i % 10}" for i in range(len(labels))]
    middle = (search.low + search.high) / 2
    for _, row in rows.iterrows():
        index = labels.index(_label(row, series))
        x = controllers.index(row["controller"]) + SERIES_SEPARATION * ((index + 0.5) / len(labels) - 0.5)
        if row["result"] == BRACKETED:
            panel.plot([x, x], [row["failing"], row["passing"]], color=colors[index], linewidth=3)
            panel.plot([x], [row["passing"]], "o", color=colors[index])
            panel.plot([x], [row["failing"]], "x", color=colors[index])
            note = "" if row["monotonic"] else " (scan not monotonic)"
            panel.annotate(f"{row['passing']:g} / {row['failing']:g}{note}", (x, max(row["passing"], row["failing"])),
                           xytext=(4, 4), textcoords="offset points", fontsize="x-small", color=colors[index])
        else:
            panel.text(x, middle, RESULT_TEXT[row["result"]], rotation=90, ha="center", va="center",
                       color=colors[index])
    if series:
        for index, label in enumerate(labels):
            panel.plot([], [], color=colors[index], linewidth=3, label=label)
        panel.legend(fontsize="small")
    panel.set_xticks(range(len(controllers)), controllers)
    panel.set_xlim(-0.6, len(controllers) - 0.1)   # room for the last bracket's values
    panel.set_ylim(search.low, search.high)
    panel.set_ylabel(_axis_label(search))
    panel.set_title(f"{scenario}: boundary per controller (o passes, x fails)", fontsize="medium")
    return _save(figure, figures_dir, "envelope", scenario)


def speed_series_label(name: str, group: pd.DataFrame, speeds: Mapping[str, float]) -> str:
    """The legend entry of one line of the speed figure: ``name``, and the speeds [m/s] whose
    cell has no bracket, with what it gave (``smc (30 m/s: all fail)``), which the line cannot show."""
    unbracketed = group[group["result"] != BRACKETED]
    if unbracketed.empty:
        return name
    notes = sorted((speeds[profile], RESULT_TEXT[result])
                   for profile, result in zip(unbracketed["speed_profile"], unbracketed["result"]))
    return f"{name} ({', '.join(f'{speed:g} m/s: {text}' for speed, text in notes)})"


def speed_figure(rows: pd.DataFrame, search: Search, scenario: str, speeds: Mapping[str, float],
                 figures_dir: Path) -> str:
    """The boundary against the constant speed of each cell's speed profile (``speeds``:
    profile name -> speed [m/s]); the PNG's path relative to the output folder."""
    series = ["controller", *_series_columns(rows, ("speed_profile",))]
    figure, panels = new_figure(1, 1, (6.0, 4.0))
    panel = panels[0, 0]
    for index, (label, group) in enumerate(rows.groupby([rows[c].astype(str) for c in series], sort=False)):
        name = ", ".join(str(part) for part in (label if isinstance(label, tuple) else (label,)))
        found = group[group["result"] == BRACKETED]
        if found.empty:
            results = ", ".join(sorted({RESULT_TEXT[result] for result in group["result"]}))
            panel.plot([], [], " ", label=f"{name}: {results} at every speed")
            continue
        label = speed_series_label(name, group, speeds)
        group = found
        speed = np.array([speeds[profile] for profile in group["speed_profile"]])
        order = np.argsort(speed)
        low = np.minimum(group["passing"], group["failing"]).to_numpy()[order]
        high = np.maximum(group["passing"], group["failing"]).to_numpy()[order]
        middle = (low + high) / 2
        panel.errorbar(speed[order], middle, yerr=[middle - low, high - middle], marker="o", capsize=3,
                       color=f"C{index % 10}", label=label)
    panel.set_xlabel("speed [m/s]")
    panel.set_ylabel(f"boundary: {_axis_label(search)}")
    panel.set_ylim(search.low, search.high)
    panel.set_title(f"{scenario}: boundary against speed (bars: passing to failing)", fontsize="medium")
    panel.legend(fontsize="small")
    return _save(figure, figures_dir, "envelope_speed", scenario)


def envelope_figures(frame: pd.DataFrame, search: Search, out_dir: Path,
                     speeds: Mapping[str, float]) -> list[Path]:
    """Every figure of the envelope ``frame`` (the ``envelope.csv`` table) under
    ``out_dir/figures`` (PNG and PDF); the PNG paths. ``speeds`` maps the campaign's
    constant speed profiles to their speed [m/s] (the speed figure needs two or more)."""
    figures_dir = Path(out_dir) / FIGURES_DIR
    written = []
    for scenario, rows in frame.groupby("scenario", sort=False):
        written.append(boundary_figure(rows, search, scenario, figures_dir))
        profiles = set(rows["speed_profile"]) if "speed_profile" in rows else set()
        if len(profiles) > 1 and profiles <= set(speeds) and (rows["result"] == BRACKETED).any():
            written.append(speed_figure(rows, search, scenario, speeds, figures_dir))
    return [Path(out_dir) / path for path in written]
