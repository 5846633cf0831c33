"""The output directory of a campaign (the output contract of docs/CONVENTIONS.md; files in docs/CAMPAIGN.md).

::

    OUT/
      manifest.json          # schema version, campaign name and hash, run ids, versions, seeds, times, settings
      campaign.yaml          # a copy of the campaign file
      kpis.csv               # one row per recorded run, columns KPIS_CSV_COLUMNS, expansion order
      runs/<run_id>.json     # the record of each finished run: identity, row, time-series digest, traceback
                             # (``non_finite`` says which ``null`` of the row was inf, -inf or nan)
      timeseries/<run_id>.parquet
      .lock                  # held by the campaign writing the folder (evaluator.campaign.lock)

Every file is written atomically (:func:`evaluator.files.write_atomic`), so a process killed
at any moment leaves each file either complete or as it was, and every JSON file is strict
(non-finite numbers are ``null``). The records are the truth: ``kpis.csv`` is rebuilt from
them whenever a campaign opens the folder or a report is built; a record counts only when its
time series (if it has one) is present with the SHA-256 the record holds, so a resume reruns
a run whose series is missing or damaged; a damaged ``manifest.json`` is rebuilt from the
campaign and the records. A directory that holds a different campaign (another hash), or
that is not empty and holds neither a manifest nor records of this campaign, is refused
before anything is written.
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib.metadata
import json
import math
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from evaluator.campaign.axes import AXES, AXIS_COLUMNS
from evaluator.campaign.campaign import Campaign
from evaluator.campaign.execute import TIMESERIES_DIR, Executed, timeseries_path
from evaluator.campaign.expand import RunSpec, campaign_hash
from evaluator.campaign.lock import LOCK_FILE
from evaluator.campaign.values import axis_label
from evaluator.errors import ConfigError
from evaluator.files import TEMPORARY_SUFFIX, make_folder, strict_json, write_atomic
from evaluator.kpi import FAILURE_KPIS, KPIS, RUN_KPIS
from evaluator.trajectory import file_digest

RESULTS_SCHEMA_VERSION = 2
"""Version of the output layout (manifest, records, ``kpis.csv`` columns); 2: Parquet time
series, their digests and the tracebacks in the records, the run ids in the manifest."""
MANIFEST_FILE = "manifest.json"
KPIS_FILE = "kpis.csv"
RUNS_DIR = "runs"
CAMPAIGN_COPY = "campaign.yaml"
KPIS_CSV_COLUMNS = ("run_id", *AXIS_COLUMNS, "status", "message", "sim_time", *KPIS, *FAILURE_KPIS, *RUN_KPIS)
"""The columns of ``kpis.csv``, in order (documented in docs/CAMPAIGN.md)."""
TIMING_COLUMNS = tuple(name for name, kpi in {**KPIS, **RUN_KPIS}.items() if kpi.wall_clock)
"""Columns that measure wall-clock time: the only ones that differ between identical runs."""
_TEMPORARY = (TEMPORARY_SUFFIX, ".partial")


def utc_now() -> str:
    """The current time, ISO 8601 in UTC, to the second."""
    return datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()


def versions() -> dict[str, str]:
    """Versions of the package, SUMO, Python and the numerical libraries."""
    found = {"lateval": importlib.metadata.version("lateval"), "eclipse-sumo": importlib.metadata.version("eclipse-sumo")}
    for package in ("numpy", "scipy", "pandas", "numba"):
        found[package] = importlib.metadata.version(package)
    return {**found, "python": platform.python_version(), "platform": platform.platform()}


def axis_values(campaign: Campaign, specs: tuple[RunSpec, ...], axis: str) -> list[Any]:
    """The values of ``axis`` that the campaign defines or its runs use (a case may use a
    built-in), each once: the campaign's in file order, then the others in run order."""
    found: dict[Any, Any] = {}
    for value in [*getattr(campaign.axes, axis), *(getattr(spec.case, axis) for spec in specs)]:
        found.setdefault(axis_label(value), value)
    return list(found.values())


def axis_definitions(campaign: Campaign, specs: tuple[RunSpec, ...]) -> dict[str, Any]:
    """What each named axis value stands for (the manifest's ``axes``, each axis's
    :attr:`~evaluator.campaign.axes.AxisDef.manifest`; ``friction`` and ``model_errors`` are
    also top-level keys): report tools read the levels from here, not from the names."""
    described = {axis.manifest[0]: axis.manifest[1](axis_values(campaign, specs, axis.name))
                 for axis in AXES if axis.manifest is not None}
    return {**described, "assumed_mu": campaign.assumed_mu}


@dataclass(frozen=True)
class Record:
    """A run's record as read back: its ``kpis.csv`` ``row`` and its ``traceback`` (None
    unless the run ended in ``error`` with an exception)."""

    row: dict[str, Any]
    traceback: str | None


def record_path(out_dir: Path, run_id: str) -> Path:
    """Where the record of run ``run_id`` is saved."""
    return Path(out_dir) / RUNS_DIR / f"{run_id}.json"


def read_record(out_dir: Path, run_id: str) -> Record | None:
    """The record of run ``run_id``; None when it is missing or unreadable, or when the
    time series it names is missing or does not have the SHA-256 it holds (the run must then
    run again)."""
    try:
        record = json.loads(record_path(out_dir, run_id).read_text(encoding="utf-8"))
        row, series, trace = record["row"], record["timeseries"], record["traceback"]
        row.update({name: float(text) for name, text in record["non_finite"].items()})
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    if row.get("run_id") != run_id:
        return None
    if series is not None and file_digest(Path(out_dir) / series["file"]) != series["sha256"]:
        return None
    return Record(row, trace)


def _read_manifest(out_dir: Path) -> dict[str, Any] | None:
    """The manifest of ``out_dir``, None when it is missing or damaged."""
    try:
        manifest = json.loads((Path(out_dir) / MANIFEST_FILE).read_text(encoding="utf-8"))
        manifest["campaign_hash"], manifest["campaign"], manifest["schema_version"], manifest["run_ids"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return manifest


def rebuild_kpis(out_dir: Path) -> int:
    """Rebuild ``kpis.csv`` of a finished campaign from its records; return the run count.

    Raises
    ------
    ConfigError
        When the manifest is missing or damaged, or when some run of the campaign has no
        valid record (never recorded, or its time series is missing or damaged): the report
        would be partial; running the campaign again completes and repairs the folder.
    """
    out_dir = Path(out_dir)
    manifest = _read_manifest(out_dir)
    if manifest is None:
        raise ConfigError(f"{out_dir / MANIFEST_FILE}: missing or damaged; run the campaign again into {out_dir} "
                          f"to rebuild it from the records")
    run_ids = manifest["run_ids"]
    records = {run_id: read_record(out_dir, run_id) for run_id in run_ids}
    missing = [run_id for run_id, record in records.items() if record is None]
    if missing:
        raise ConfigError(f"{out_dir}: {len(missing)} of {len(run_ids)} runs have no valid record (never run, or "
                          f"the time series is missing or damaged, e.g. run {missing[0]}); run the campaign again "
                          f"into {out_dir} to complete it before its report")
    _write_kpis(out_dir, [records[run_id].row for run_id in run_ids])
    return len(run_ids)


def _write_kpis(out_dir: Path, rows: list[dict[str, Any]]) -> None:
    frame = pd.DataFrame.from_records(rows, columns=list(KPIS_CSV_COLUMNS))
    write_atomic(Path(out_dir) / KPIS_FILE, frame.to_csv(index=False, lineterminator="\n"))


class ResultStore:
    """The output directory ``out_dir`` of ``campaign`` with runs ``specs``.

    Nothing is read or written on construction: :meth:`check` refuses a directory holding
    another campaign, :meth:`begin` creates the layout and loads the valid records.
    """

    def __init__(self, out_dir: Path, campaign: Campaign, specs: tuple[RunSpec, ...]) -> None:
        self.out_dir = Path(out_dir)
        self.campaign = campaign
        self.specs = specs
        self.hash = campaign_hash(specs)
        self.rows: dict[str, dict[str, Any]] = {}
        self.tracebacks: dict[str, str] = {}
        self.invalid: list[str] = []
        """Runs whose record was set aside when the folder was opened (damaged, or its time
        series missing or damaged): they run again."""
        self.manifest_rebuilt = False
        self._manifest: dict[str, Any] = {}

    @property
    def manifest_path(self) -> Path:
        return self.out_dir / MANIFEST_FILE

    def record_path(self, run_id: str) -> Path:
        return record_path(self.out_dir, run_id)

    def check(self) -> None:
        """ConfigError (nothing written) unless the directory is new, empty or holds this
        campaign: its manifest says so, or (a damaged manifest) its records all belong to it."""
        out = self.out_dir
        if out.exists() and not out.is_dir():
            raise ConfigError(f"{out}: is a file, not an output directory; choose another --out")
        if not out.is_dir() or not [p for p in out.iterdir() if p.name != LOCK_FILE]:
            return
        previous = _read_manifest(out)
        if previous is None:
            self._check_records_belong(out)
            self.manifest_rebuilt = True
            return
        if previous["schema_version"] != RESULTS_SCHEMA_VERSION:
            raise ConfigError(f"{out}: written by another version of lateval (results schema "
                              f"{previous['schema_version']}, this one writes {RESULTS_SCHEMA_VERSION}); choose "
                              f"another --out")
        previous_hash, previous_name = previous["campaign_hash"], previous["campaign"]
        if previous_hash != self.hash and not self._same_file_other_inputs():
            raise ConfigError(f"{out}: holds a different campaign ({previous_name!r}, hash {previous_hash[:12]}; "
                              f"this one is {self.campaign.name!r}, hash {self.hash[:12]}); choose another --out "
                              f"or remove the directory")
        self._manifest = previous

    def _same_file_other_inputs(self) -> bool:
        """True when the folder's copy of the campaign file equals this campaign's file: then a
        different hash comes from the files it refers to (a scenario's, a plug-in's), whose
        changed runs run again while the others are reused."""
        copy = self.out_dir / CAMPAIGN_COPY
        try:
            return copy.read_text(encoding="utf-8") == self.campaign.file.read_text(encoding="utf-8")
        except OSError:
            return False

    def _check_records_belong(self, out: Path) -> None:
        """A folder without a readable manifest is taken as this campaign's only when it has
        records and every one is a run of this campaign, or its copy of the campaign file is
        this file (an envelope's records beyond its scan, runs of an edited scenario)."""
        runs = out / RUNS_DIR
        recorded = {p.stem for p in runs.iterdir() if p.suffix == ".json"} if runs.is_dir() else set()
        ours = {spec.run_id for spec in self.specs}
        if not recorded:
            raise ConfigError(f"{out}: is not empty and holds neither a readable {MANIFEST_FILE} nor run records; "
                              f"choose another --out")
        if not recorded <= ours and not self._same_file_other_inputs():
            raise ConfigError(f"{out}: its {MANIFEST_FILE} is missing or damaged and it holds records of runs that "
                              f"are not in this campaign ({len(recorded - ours)} of {len(recorded)}); choose another "
                              f"--out")

    def begin(self, execution: dict[str, Any]) -> None:
        """Create the layout, remove temporary files a killed run left, copy the campaign
        file, load the valid records and write the manifest of this session."""
        self.check()
        for folder in (self.out_dir, self.out_dir / RUNS_DIR, self.out_dir / TIMESERIES_DIR):
            make_folder(folder)
            for leftover in folder.iterdir():
                if leftover.is_file() and leftover.name.endswith(_TEMPORARY):
                    leftover.unlink(missing_ok=True)
        write_atomic(self.out_dir / CAMPAIGN_COPY, self.campaign.file.read_text(encoding="utf-8"))
        self._load_records(self.specs)
        now = utc_now()
        sessions = list(self._manifest.get("sessions", [])) + [{"start": now, "end": None, **execution}]
        campaign, settings = self.campaign, self.campaign.settings
        axes = axis_definitions(campaign, self.specs)
        self._manifest = {
            "schema_version": RESULTS_SCHEMA_VERSION,
            "campaign": campaign.name,
            "description": campaign.description,
            "campaign_hash": self.hash,
            "campaign_file": CAMPAIGN_COPY,
            "campaign_source": str(campaign.file.resolve()),
            "run_count": len(self.specs),
            "run_ids": [spec.run_id for spec in self.specs],
            "columns": list(KPIS_CSV_COLUMNS),
            "timing_columns": list(TIMING_COLUMNS),
            "versions": versions(),
            "seeds": list(dict.fromkeys(spec.case.seed for spec in self.specs)),
            "friction": axes["friction"],
            "model_errors": axes["model_errors"],
            "axes": axes,
            "kpi_settings": settings.kpi.record(),
            "evaluation_window": None if settings.evaluation_window is None else list(settings.evaluation_window),
            "kpi_units": {name: kpi.unit for name, kpi in {**KPIS, **FAILURE_KPIS, **RUN_KPIS}.items()},
            "rates": dataclasses.asdict(settings.rates),
            "initial": dataclasses.asdict(settings.initial),
            "limits": dataclasses.asdict(settings.limits),
            "duration": settings.duration,
            "traffic_aware": settings.traffic_aware,
            "plugins": list(settings.plugins),
            "start": self._manifest.get("start", now),
            "end": None,
            "sessions": sessions,
            "status_counts": self.status_counts(),
            "manifest_rebuilt": self._manifest.get("manifest_rebuilt") or (now if self.manifest_rebuilt else None),
        }
        write_atomic(self.manifest_path, strict_json(self._manifest))
        self.write_kpis()

    def _load_records(self, specs: Iterable[RunSpec]) -> None:
        """Take the valid records of ``specs`` as finished runs; note the damaged ones."""
        for spec in specs:
            record = read_record(self.out_dir, spec.run_id)
            if record is not None:
                self.rows[spec.run_id] = record.row
                if record.traceback is not None:
                    self.tracebacks[spec.run_id] = record.traceback
            elif self.record_path(spec.run_id).exists():
                self.invalid.append(spec.run_id)

    def add(self, specs: Iterable[RunSpec]) -> tuple[RunSpec, ...]:
        """Append runs chosen after the folder was opened (an envelope's bisection steps, which
        depend on the results): their valid records are loaded and the manifest lists them
        (``run_ids``, ``run_count``, ``seeds``, the axes' values). The campaign hash stays that
        of the runs the store was opened with. Returns the runs it did not hold yet."""
        known = {spec.run_id for spec in self.specs}
        new = tuple({spec.run_id: spec for spec in specs if spec.run_id not in known}.values())
        if not new:
            return new
        self.specs = (*self.specs, *new)
        self._load_records(new)
        axes = axis_definitions(self.campaign, self.specs)
        self._manifest.update(run_count=len(self.specs), run_ids=[spec.run_id for spec in self.specs],
                              seeds=list(dict.fromkeys(spec.case.seed for spec in self.specs)),
                              friction=axes["friction"], model_errors=axes["model_errors"], axes=axes)
        write_atomic(self.manifest_path, strict_json(self._manifest))
        return new

    def save(self, spec: RunSpec, executed: Executed) -> None:
        """Record a finished run (atomically): its identity, row, time-series digest and traceback.
        The row's ``run_id`` and axis columns are this process's (those of ``spec``): the worker
        that ran it may be another process with another axis table (a Dask worker, a test)."""
        executed = dataclasses.replace(executed, row={**executed.row, "run_id": spec.run_id, **spec.axes()})
        series = None
        if executed.series_digest is not None:
            series = {"file": timeseries_path(self.out_dir, spec.run_id).relative_to(self.out_dir).as_posix(),
                      "sha256": executed.series_digest}
        non_finite = {name: repr(value) for name, value in executed.row.items()
                      if isinstance(value, float) and not math.isfinite(value)}
        record = {"schema_version": RESULTS_SCHEMA_VERSION, "run_id": spec.run_id, "identity": spec.identity(),
                  "finished": utc_now(), "row": executed.row, "non_finite": non_finite, "timeseries": series,
                  "traceback": executed.traceback}
        write_atomic(self.record_path(spec.run_id), strict_json(record))
        self.rows[spec.run_id] = executed.row
        if executed.traceback is None:
            self.tracebacks.pop(spec.run_id, None)
        else:
            self.tracebacks[spec.run_id] = executed.traceback

    def forget(self, run_ids: Iterable[str]) -> None:
        """Drop runs from the finished set so that they run again (their records are
        replaced when they finish)."""
        for run_id in run_ids:
            self.rows.pop(run_id, None)

    def status_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for row in self.rows.values():
            counts[row["status"]] = counts.get(row["status"], 0) + 1
        return dict(sorted(counts.items()))

    def write_kpis(self) -> None:
        """Rebuild ``kpis.csv`` from the finished runs, in expansion order."""
        _write_kpis(self.out_dir, [self.rows[spec.run_id] for spec in self.specs if spec.run_id in self.rows])

    def finish(self, executed: int, interrupted: bool) -> None:
        """Write ``kpis.csv`` and the manifest's end time, counts and this session's summary."""
        self.write_kpis()
        now = utc_now()
        self._manifest["sessions"][-1].update(end=now, executed=executed, interrupted=interrupted)
        self._manifest.update(end=now, status_counts=self.status_counts(),
                              finished_runs=len(self.rows))
        write_atomic(self.manifest_path, strict_json(self._manifest))
