"""``evaluate plot RUN_DIR``: one run on the SUMO lane map, PNG and PDF."""

import math

import numpy as np
import pytest

from evaluator.cli import main
from evaluator.report.run_plot import lane_outline

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_lane_outline_of_a_straight_and_of_an_arc():
    outline = lane_outline(np.array([[0.0, 0.0], [10.0, 0.0]]), 3.2)
    assert outline.tolist() == [[0.0, 1.6], [10.0, 1.6], [10.0, -1.6], [0.0, -1.6]]
    radius, width = 50.0, 3.0
    angles = np.linspace(0.0, math.pi / 2, 40)  # a left turn, centre at the origin
    outline = lane_outline(np.column_stack([radius * np.cos(angles), radius * np.sin(angles)]), width)
    distances = np.hypot(outline[:, 0], outline[:, 1])
    # inner vertices: the mean of two chord normals is radial; the two ends use one chord's normal
    assert distances[1:39] == pytest.approx(radius - width / 2, abs=1e-9)  # left side: towards the centre
    assert distances[41:79] == pytest.approx(radius + width / 2, abs=1e-9)
    assert distances[[0, 39]] == pytest.approx(radius - width / 2, abs=radius * (1 - math.cos(angles[1] / 2)) * 2)


def test_plot_draws_a_run_as_png_and_pdf(tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert main(["run", "urban_junction", "--controller", "smc", "--duration", "3", "--out", str(run_dir)]) == 0
    assert main(["plot", str(run_dir)]) == 0
    assert f"wrote {run_dir / 'plot.png'}, {run_dir / 'plot.pdf'}" in capsys.readouterr().out
    png = (run_dir / "plot.png").read_bytes()
    assert png.startswith(PNG_SIGNATURE)
    assert (int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")) == (12 * 200, 7.5 * 200)
    assert (run_dir / "plot.pdf").read_bytes().startswith(b"%PDF-")
    assert main(["plot", str(run_dir), "--out", str(tmp_path / "figs" / "mine")]) == 0
    assert (tmp_path / "figs" / "mine.png").is_file() and (tmp_path / "figs" / "mine.pdf").is_file()


def test_plot_of_a_folder_without_a_run_is_one_line(tmp_path, capsys):
    assert main(["plot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no run.json and time series here" in err
