"""The written result of a scenario check: ``check.md`` and its figure ``check.png`` (the
path, its curvature and the speed against the lateral-acceleration limit; matplotlib's object
API, no global backend).

The check itself (:mod:`evaluator.scenario.check`) draws nothing; this module imports
matplotlib only when it draws, so a check never loads matplotlib or the report package.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from evaluator.scenario.check import CheckReport

if TYPE_CHECKING:
    from evaluator.road.reference_path import PolylinePath
    from evaluator.scenario.scenario import FrictionProfile, Scenario


def plot_scenario_check(path: PolylinePath, friction: FrictionProfile, report: CheckReport, out_file: Path) -> Path:
    """Write a PNG with three panels: the path in the plane (friction zones marked, start as a
    dot), curvature [1/m] over s [m], and the profile's speed with the allowed speed [m/s]."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 10.0), layout="constrained")
    FigureCanvasAgg(figure)
    plane, curvature, speed = figure.subplots(3, 1, height_ratios=(1.6, 1.0, 1.0))
    plane.plot(path.x, path.y, color="0.3", linewidth=1.0, label="reference path")
    for start, end, mu in zip(friction.starts, friction.ends, friction.mu):
        zone = (path.s >= start) & (path.s <= end)
        plane.plot(path.x[zone], path.y[zone], linewidth=3.0, label=f"mu = {mu:g}")
    x0, y0, _ = path.pose_at(report.start_s)
    plane.plot([x0], [y0], "o", color="tab:red", label="ego start")
    plane.set_aspect("equal", adjustable="datalim")
    plane.set_xlabel("x [m]")
    plane.set_ylabel("y [m]")
    plane.set_title(f"{report.scenario}: {report.length:.0f} m, {'passed' if report.passed else 'FAILED'}")
    plane.legend(loc="best", fontsize="small")

    curvature.plot(path.s, path.curvature, color="tab:blue")
    curvature.set_xlabel("s [m]")
    curvature.set_ylabel("curvature [1/m]")
    curvature.grid(True, alpha=0.3)

    check = report.speed
    allowed = np.where(np.isfinite(check.allowed_speed), check.allowed_speed, np.nan)
    speed.plot(check.s, check.speed, color="tab:blue", label="speed profile")
    speed.plot(check.s, allowed, color="tab:orange", label="allowed by lateral acceleration")
    top = np.nanmax(check.speed) if np.isfinite(check.speed).any() else 1.0
    speed.set_ylim(0.0, 1.5 * top)
    speed.set_xlim(curvature.get_xlim())
    speed.set_xlabel("s [m]")
    speed.set_ylabel("speed [m/s]")
    speed.grid(True, alpha=0.3)
    speed.legend(loc="best", fontsize="small")
    out_file = Path(out_file)
    figure.savefig(out_file, dpi=100, metadata={"Software": None})
    return out_file


def write_check_report(scenario: Scenario, report: CheckReport, out_dir: Path, *, figure: bool = True) -> list[Path]:
    """Write ``check.md`` (and ``check.png`` with ``figure``) into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    figure_name = None
    if figure:
        figure_name = "check.png"
        written.append(plot_scenario_check(scenario.reference_path(), scenario.friction_profile(), report,
                                           out_dir / figure_name))
    markdown = out_dir / "check.md"
    markdown.write_text(report.to_markdown(figure_name), encoding="utf-8")
    return [markdown, *written]
