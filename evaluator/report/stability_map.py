"""The PBC-PI stability map of ``evaluate analyze --stability-map STEM``: where ``kP = kI``
stabilises the loop, over speed, for the paper's ``lam`` and for the shipped variant's.

Each panel shades the gains that make the loop stable on the design model (``ke = 1``, no
lag, no delay: the set ``pbc_pi_min_stable_gain`` starts) and outlines the set with the
default steering lag and the sensing delay; the paper's gains (and ``ke_max`` times them) and
the variant's are marked. The stability test is the spectral abscissa of
:func:`evaluator.analysis.pbc_gain.abscissa_of_gain` on a grid.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from controllers.pbc_pi import MARGIN_GAINS, PBCGains
from evaluator import defaults
from evaluator.analysis.pbc_gain import abscissa_of_gain
from evaluator.report.figures import new_figure, save_figure
from evaluator.sensing.sensors import SensorNoise
from evaluator.vehicle.params import VehicleParams

SPEEDS = np.arange(2.0, 40.01, 0.5)
"""Speeds of the map [m/s]."""
GAINS = np.logspace(-3, 1, 161)
"""Gains ``kP = kI`` of the map [rad s/m]."""


def _abscissa_grid(plant: VehicleParams, mu: float, gains: PBCGains, actuator_lag: float, delay: float) -> np.ndarray:
    """Spectral abscissa [1/s] on the (gain, speed) grid, rows over :data:`GAINS`."""
    grid = np.empty((len(GAINS), len(SPEEDS)))
    for j, vx in enumerate(SPEEDS):
        abscissa = abscissa_of_gain(plant, mu, float(vx), gains, 1.0, actuator_lag, delay)
        grid[:, j] = [abscissa(float(g)) for g in GAINS]
    return grid


def draw_stability_map(plant: VehicleParams, mu: float, stem: Path) -> list[Path]:
    """Draw the map for ``plant`` at friction ``mu`` into ``stem.png`` and ``stem.pdf``; the
    paths written."""
    paper = PBCGains()
    variant = dataclasses.replace(paper, **MARGIN_GAINS)
    lag, delay = defaults.ACTUATOR_TIME_CONSTANT, SensorNoise().delay
    figure, axes = new_figure(1, 2, (11.0, 4.6), sharey=True)
    for ax, (title, gains) in zip(axes[0], ((f"paper's lam = {paper.lam:g} 1/s", paper),
                                            (f"pbc_pi_margin's lam = {variant.lam:g} 1/s", variant))):
        design = _abscissa_grid(plant, mu, gains, 0.0, 0.0)
        lagged = _abscissa_grid(plant, mu, gains, lag, delay)
        ax.contourf(SPEEDS, GAINS, design, levels=[-np.inf, 0.0], colors=["#b9d8ef"])
        ax.contour(SPEEDS, GAINS, design, levels=[0.0], colors=["#1f77b4"], linewidths=1.2)
        ax.contour(SPEEDS, GAINS, lagged, levels=[0.0], colors=["#d62728"], linewidths=1.2, linestyles="--")
        ax.axhline(paper.kP, color="black", linewidth=1.0)
        ax.axhline(paper.kP * paper.ke_max, color="black", linewidth=0.8, linestyle=":")
        ax.axhline(variant.kP, color="#2ca02c", linewidth=1.4)
        ax.axhline(variant.kP * variant.ke_max, color="#2ca02c", linewidth=0.8, linestyle=":")
        ax.set_yscale("log")
        ax.set_xlabel("speed Vx [m/s]")
        ax.set_title(title, fontsize=10)
    axes[0, 0].set_ylabel("kP = kI [rad s/m]")
    handles = [
        _patch("#b9d8ef", "stable on the design model (ke = 1)"),
        _line("#1f77b4", "-", "its boundary"),
        _line("#d62728", "--", f"boundary with a {lag:g} s steering lag and a {delay * 1000:g} ms delay"),
        _line("black", "-", f"paper's kP = kI = {paper.kP:g}"),
        _line("black", ":", f"x ke_max = {paper.ke_max:.3g} (|e| >= emax = {paper.emax:g} m)"),
        _line("#2ca02c", "-", f"pbc_pi_margin kP = kI = {variant.kP:g}"),
        _line("#2ca02c", ":", f"x ke_max = {variant.ke_max:.3g}"),
    ]
    figure.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=8)
    figure.suptitle(f"PBC-PI loop stability, {plant.name}, mu = {mu:g}", fontsize=11)
    return save_figure(figure, stem.parent, stem.name)


def _patch(color: str, label: str):
    from matplotlib.patches import Patch

    return Patch(facecolor=color, label=label)


def _line(color: str, style: str, label: str):
    from matplotlib.lines import Line2D

    return Line2D([], [], color=color, linestyle=style, label=label)
