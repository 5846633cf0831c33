"""One co-simulated run in one figure: its path on the SUMO lane map, the lateral error, the
steering angle and the speed over time (``evaluate plot RUN_DIR``).

The run's folder is the one ``evaluate run`` writes: ``run.json`` (the scenario's network,
controller, seed, status) and the time series. Lane shapes come from the network through
sumolib (internal junction lanes included); the map is zoomed to the run's path. A run that
failed is drawn up to where it failed, marked ``x`` there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from evaluator.cosim.cli import RUN_RECORD
from evaluator.errors import ConfigError
from evaluator.report.figures import Y_MARGIN, new_figure, save_figure
from evaluator.trajectory import TIMESERIES_SUFFIX, read_timeseries

TIMESERIES_FILE = f"timeseries{TIMESERIES_SUFFIX}"
"""The time-series file of an ``evaluate run`` folder."""
MAP_MARGIN = 20.0
"""Margin around the run's path on the lane map [m]."""
PLOT_STEM = "plot"
"""Default file name (without suffix) inside the run's folder."""


def _read_run(run_dir: Path):
    record_file = run_dir / RUN_RECORD
    series_file = run_dir / TIMESERIES_FILE
    if not record_file.is_file() or not series_file.is_file():
        raise ConfigError(f"{run_dir}: no {RUN_RECORD} and time series here; give the folder of an `evaluate run`")
    try:
        record = json.loads(record_file.read_text(encoding="utf-8"))
        series = read_timeseries(series_file)
    except (OSError, ValueError, EOFError) as error:
        raise ConfigError(f"{run_dir}: cannot read the run ({' '.join(str(error).split())})") from None
    for key in ("net_file", "scenario", "controller", "status"):
        if key not in record:
            raise ConfigError(f"{record_file}: no {key!r}; not a run.json of `evaluate run`")
    return record, series


def lane_shapes(net_file: str | Path) -> list[tuple[np.ndarray, float]]:
    """Every lane's centre line (internal junction lanes included) as an (n, 2) array [m] in
    SUMO network coordinates, with the lane's width [m]."""
    import sumolib

    if not Path(net_file).is_file():
        raise ConfigError(f"network {net_file} not found (the run's run.json names it)")
    net = sumolib.net.readNet(str(net_file), withInternal=True)
    return [(np.asarray(lane.getShape(), dtype=float), float(lane.getWidth()))
            for edge in net.getEdges(withInternal=True) for lane in edge.getLanes()]


def lane_outline(centre: np.ndarray, width: float) -> np.ndarray:
    """The polygon of a lane: its centre line moved by +-width/2 along the vertex normals (the
    mean of the adjacent segments' left normals), left side forward, right side back."""
    segments = np.diff(centre, axis=0)
    lengths = np.hypot(segments[:, 0], segments[:, 1])
    keep = lengths > 0
    if not keep.any():
        return centre
    normals = np.column_stack([-segments[keep, 1], segments[keep, 0]]) / lengths[keep, None]
    points = np.vstack([centre[:1], centre[1:][keep]])
    at_vertices = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    at_vertices /= np.maximum(np.hypot(at_vertices[:, 0], at_vertices[:, 1]), 1e-12)[:, None]
    half = 0.5 * width * at_vertices
    return np.vstack([points + half, (points - half)[::-1]])


def plot_run(run_dir: Path, out: Path | None = None) -> list[Path]:
    """Draw the run in ``run_dir`` to ``out`` (a path without suffix; default
    ``run_dir/plot``) as PNG and PDF; the paths written."""
    run_dir = Path(run_dir)
    record, series = _read_run(run_dir)
    failed = record["status"] != "ok"
    figure, axes = new_figure(3, 2, (12.0, 7.5), width_ratios=(1.3, 1.0))
    gs = axes[0, 0].get_subplotspec().get_gridspec()
    for panel in axes[:, 0]:
        panel.remove()
    lane_map = figure.add_subplot(gs[:, 0])
    x, y = series["x"].to_numpy(), series["y"].to_numpy()
    for centre, width in lane_shapes(record["net_file"]):
        lane_map.fill(*lane_outline(centre, width).T, facecolor="0.88", edgecolor="0.6", lw=0.4, zorder=1)
    heading = series["yaw"] - series["heading_error"]
    lane_map.plot(x + series["lateral_error"] * np.sin(heading), y - series["lateral_error"] * np.cos(heading),
                  "k--", lw=0.8, label="reference path", zorder=2)
    lane_map.plot(x, y, color="C3", lw=1.4, label="ego (centre of gravity)", zorder=3)
    lane_map.plot(x[:1], y[:1], "o", color="C3", label="start", zorder=4)
    if failed and len(x):
        lane_map.plot(x[-1:], y[-1:], "x", color="k", ms=10, mew=2, label=record["status"], zorder=5)
    finite = np.isfinite(x) & np.isfinite(y)
    lane_map.ignore_existing_data_limits = True  # zoom to the path, not to the whole network
    lane_map.update_datalim([(x[finite].min() - MAP_MARGIN, y[finite].min() - MAP_MARGIN),
                             (x[finite].max() + MAP_MARGIN, y[finite].max() + MAP_MARGIN)])
    lane_map.set_aspect("equal", adjustable="datalim")
    lane_map.autoscale_view(tight=True)
    lane_map.set(xlabel="x [m]", ylabel="y [m]", title="path on the SUMO lane map (grey: lanes)")
    lane_map.legend(fontsize="small")
    t = series["t"].to_numpy()
    panels = ((axes[0, 1], (("lateral_error", "lateral error"),), "lateral error [m]"),
              (axes[1, 1], (("steer_cmd", "command"), ("steer", "road wheel")), "steering angle [rad]"),
              (axes[2, 1], (("vx", "vx"),), "speed [m/s]"))
    for panel, columns, label in panels:
        for column, name in columns:
            if column in series:
                panel.plot(t, series[column], lw=1.0, label=name)
        if failed and len(t):
            panel.axvline(t[-1], color="k", ls=":", lw=1.0, label=f"{record['status']} at {t[-1]:.1f} s")
        panel.set(xlabel="t [s]", ylabel=label)
        panel.margins(y=Y_MARGIN)
        panel.grid(alpha=0.3)
        panel.legend(fontsize="small")
    figure.suptitle(f"{record['scenario']}, {record['controller']}, seed {record.get('seed', '?')}: "
                    f"{record['status']}" + (f" ({record['message']})" if record.get("message") else ""))
    stem = Path(out) if out is not None else run_dir / PLOT_STEM
    return save_figure(figure, stem.parent, stem.name)
