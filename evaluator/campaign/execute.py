"""Executing one run of a campaign: RunSpec -> co-simulation -> KPIs -> the ``kpis.csv`` row.

:func:`execute_run` runs in a worker process (a process pool or a Dask worker) or in the
campaign's own process with ``--jobs 1``. It never raises for a failing run: an exception
anywhere gives a row with status ``error`` and the exception as message, so the campaign goes
on; the traceback goes with the result into the run's record. Its time series goes to
``timeseries/<run_id>.parquet`` (atomically, its SHA-256 into the record). Only a failing write
(disk full, read-only folder) raises: :class:`evaluator.files.WriteError`, which stops the campaign.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controllers.base import ControllerModel
from controllers.registry import load_plugins
from evaluator.campaign.axes import AXES
from evaluator.campaign.expand import RunSpec
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.errors import one_line
from evaluator.kpi import FAILURE_KPIS, KPIS, compute_kpis, failure_kpis, run_kpis
from evaluator.status import Status
from evaluator.trajectory import TIMESERIES_SUFFIX, write_timeseries
from evaluator.vehicle.params import vehicle_preset, with_model_error

TIMESERIES_DIR = "timeseries"


def timeseries_path(out_dir: str | Path, run_id: str) -> Path:
    """Where the time series of run ``run_id`` is saved."""
    return Path(out_dir) / TIMESERIES_DIR / f"{run_id}{TIMESERIES_SUFFIX}"


def run_config(spec: RunSpec) -> RunConfig:
    """The co-simulation configuration of ``spec``: the fields each axis sets
    (:attr:`~evaluator.campaign.axes.AxisDef.run_fields`) and the shared settings set
    (:meth:`~evaluator.campaign.values.RunSettings.run_fields`), plus the car, which three axes
    combine: the plant's truth is the vehicle preset with the plant variant's tyres behind its
    actuator; the controller's model is the preset with the model error, at ``controller_mu``.
    No FCD output."""
    case = spec.case
    preset = vehicle_preset(case.vehicle)
    vehicle = case.plant.truth(preset)
    car = {"vehicle": vehicle, "plant": case.plant.model, "actuator": case.plant.actuator(vehicle),
           "controller_model": ControllerModel(with_model_error(preset, dict(case.model_error.multipliers)),
                                               mu=spec.controller_mu)}
    axes = {name: value for axis in AXES if axis.run_fields is not None
            for name, value in axis.run_fields(getattr(case, axis.name)).items()}
    return RunConfig(**axes, **car, **spec.settings.run_fields(), fcd_file=None)


def error_row(spec: RunSpec, message: str, wall_time: float, status: str = Status.ERROR) -> dict[str, Any]:
    """The row of a run that ended (``error``, or ``timeout`` when its worker was stopped)
    before it produced results."""
    return {"run_id": spec.run_id, **spec.axes(), "status": status, "message": message, "sim_time": math.nan,
            **{name: math.nan for name in (*KPIS, *FAILURE_KPIS)}, **run_kpis(wall_time, math.nan)}


@dataclass(frozen=True)
class Executed:
    """What one run leaves for its record: its ``kpis.csv`` ``row``, the SHA-256 (hex) of its
    saved time series (None when it has none) and the ``traceback`` of an ``error`` run."""

    row: dict[str, Any]
    series_digest: str | None = None
    traceback: str | None = None


def execute_run(spec: RunSpec, out_dir: str | Path) -> Executed:
    """Run ``spec``, save its time series under ``out_dir`` and return its row: ``run_id``,
    the axes, ``status``, ``message``, ``sim_time`` [s], the KPIs of :data:`evaluator.kpi.KPIS`
    over the evaluation window, the time and distance to failure (:data:`evaluator.kpi.FAILURE_KPIS`,
    over the whole run), ``wall_time`` [s] and ``real_time_factor`` [-]. Never raises
    for a failing run (status ``error``, with its traceback); raises
    :class:`evaluator.files.WriteError` when the time series cannot be written."""
    started = time.perf_counter()
    try:
        load_plugins(spec.settings.plugins)
        result = run_cosim(run_config(spec))
        kpis = compute_kpis(result.timeseries, spec.settings.evaluation_window, spec.settings.kpi)
    except Exception as error:  # a failing run is a result, never the end of the campaign
        return Executed(error_row(spec, one_line(error), time.perf_counter() - started),
                        traceback=traceback.format_exc())
    digest = write_timeseries(result.timeseries, timeseries_path(out_dir, spec.run_id))
    message = " ".join(result.message.split())
    return Executed({"run_id": spec.run_id, **spec.axes(), "status": result.status, "message": message,
                     "sim_time": result.sim_time, **kpis, **failure_kpis(result.status, result.timeseries),
                     **run_kpis(result.wall_time, result.sim_time)}, digest,
                    result.traceback)
