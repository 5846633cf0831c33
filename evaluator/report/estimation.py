"""The report's section on state estimation: how good the sideslip and lateral-error rate
were that the controllers were given.

Per controller and sensing (and model error, scenario or friction when the campaign sweeps
them; the other axes are pooled), over the runs that ended ok: the mean of each run's RMS
error of the sideslip and of the lateral-error-rate estimate (the KPIs
``rms_sideslip_estimate_error`` and ``rms_lateral_error_rate_estimate_error``) and the mean
of each run's error relative to the RMS of the true signal (``rms_sideslip``,
``rms_lateral_error_rate``). With ``ideal`` sensing the errors are zero; with ``noisy`` they
are the sensing delay alone; with ``estimated`` they are the Kalman filter's
(:mod:`evaluator.sensing.estimation`) plus the delay.
"""

from __future__ import annotations

import math

import numpy as np

from evaluator.report.results import CampaignResults
from evaluator.report.tables import Table, format_number

ESTIMATES = (
    ("sideslip", "rms_sideslip_estimate_error", "rms_sideslip", "mrad", 1e3),
    ("e_dot", "rms_lateral_error_rate_estimate_error", "rms_lateral_error_rate", "m/s", 1.0),
)
"""Per estimate: its label, the KPI of its error, the KPI of the true signal's RMS, the unit
the table shows and the factor from the KPI's SI unit to it."""

GROUP_AXES = ("scenario", "friction", "model_error", "sensing", "controller")
"""Axes that split the rows when they take more than one value (controller and sensing always)."""


def _relative_percent(errors: np.ndarray, truths: np.ndarray) -> float:
    """Mean over runs of 100 error / truth, over the runs where both are finite and the truth
    is positive; NaN when there is none."""
    usable = np.isfinite(errors) & np.isfinite(truths) & (truths > 0.0)
    return float(np.mean(100.0 * errors[usable] / truths[usable])) if usable.any() else math.nan


def estimation_table(results: CampaignResults) -> Table:
    """One row per group (see the module docstring): its axis labels, the ok runs, then per
    estimate the mean RMS error and the mean relative error [%]."""
    axes = [axis for axis in GROUP_AXES if axis in ("controller", "sensing") or results.varying(axis)]
    header = (*axes, "ok runs", *(text for label, _, _, unit, _ in ESTIMATES
                                  for text in (f"RMS {label} error [{unit}]", f"{label} error / RMS {label} [%]")))
    ok = results.runs[results.runs["status"] == "ok"]
    rows = []
    for _, group in ok.groupby(axes, sort=False):
        first = group.iloc[0]
        cells = [results.label(axis, first[axis]) for axis in axes] + [str(len(group))]
        for _, error_kpi, truth_kpi, _, factor in ESTIMATES:
            errors = group[error_kpi].to_numpy(dtype=float)
            finite = errors[np.isfinite(errors)]
            cells.append(format_number(float(np.mean(finite)) * factor) if finite.size else "n/a")
            relative = _relative_percent(errors, group[truth_kpi].to_numpy(dtype=float))
            cells.append(format_number(relative, 2) if math.isfinite(relative) else "n/a")
        rows.append(tuple(cells))
    return Table(header, tuple(rows), (False,) * len(axes) + (True,) * (len(header) - len(axes)))


def estimation_markdown(results: CampaignResults) -> str:
    """The section ``## State estimation`` of ``report.md``: the table and what it means."""
    ok = results.runs["status"] == "ok"
    if not ok.any():
        return "## State estimation\n\nNo run ended ok; nothing to show.\n"
    return "\n".join([
        "## State estimation\n",
        "What the controllers were given as sideslip and lateral-error rate (e_dot), against the "
        "truth of the same instant, over the runs that ended ok (the other axes pooled): the mean "
        "of each run's RMS error, and the mean of each run's RMS error over the RMS of the true "
        "signal. `ideal` sensing gives the truth; `noisy` the truth delayed by the sensing delay; "
        "`estimated` the Kalman filter on the controller's model of the car (with Magic Formula "
        "tyres on the nonlinear plant, linear ones on the linear plant) fed the noisy, delayed yaw "
        "rate, lateral error and heading error, its estimate predicted over the delay with the "
        "wheel angles that its delayed wheel angle and its commands since give through the "
        "steering actuator's law. KPIs "
        "`rms_sideslip_estimate_error`, "
        "`rms_lateral_error_rate_estimate_error`, `rms_sideslip`, `rms_lateral_error_rate` in "
        "kpis.csv.\n",
        estimation_table(results).markdown(),
    ])
