"""``evaluate plot RUN_DIR``: draw one run recorded by ``evaluate run`` (the drawing is in
:mod:`evaluator.report.run_plot`, imported when the command runs)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    plot = subparsers.add_parser("plot", help="draw one run of `evaluate run`: its path on the SUMO lane map, "
                                              "lateral error, steering and speed (PNG and PDF)")
    plot.add_argument("run_dir", type=Path, help="the run's folder (holds run.json and its time series)")
    plot.add_argument("--out", type=Path, metavar="STEM",
                      help="files to write, without suffix (default RUN_DIR/plot: plot.png and plot.pdf)")
    plot.set_defaults(handler=plot_command)


def plot_command(args: argparse.Namespace) -> int:
    from evaluator.report.run_plot import plot_run

    written = plot_run(args.run_dir, args.out)
    print(f"wrote {', '.join(str(path) for path in written)}")
    return 0
