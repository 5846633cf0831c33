"""The output directory of a campaign (the contract of DESIGN.md).

::

    OUT/
      manifest.json          # schema version, campaign name and hash, versions, seeds, times, settings
      campaign.yaml          # a copy of the campaign file
      kpis.csv               # one row per finished run, columns KPIS_CSV_COLUMNS, expansion order
      runs/<run_id>.json     # the record of each finished run: its identity and its row
      timeseries/<run_id>.csv.gz

Every file is written atomically (a temporary file in the same folder, then ``os.replace``),
so a process killed at any moment leaves each file either complete or as it was. The records
are the truth: ``kpis.csv`` is rebuilt from them, and a rerun of the same campaign skips the
runs that have one. A directory that holds a different campaign (another hash), or that is
not empty and holds no manifest, is refused before anything is written.
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib.metadata
import json
import os
import platform
import tempfile
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from evaluator.campaign.execute import TIMESERIES_DIR
from evaluator.campaign.axes import AXES, AXIS_COLUMNS
from evaluator.campaign.expand import RunSpec, campaign_hash
from evaluator.campaign.values import Campaign, axis_label
from evaluator.errors import ConfigError
from evaluator.kpi import KPIS, RUN_KPIS

RESULTS_SCHEMA_VERSION = 1
"""Version of the output layout (manifest, records, ``kpis.csv`` columns)."""
MANIFEST_FILE = "manifest.json"
KPIS_FILE = "kpis.csv"
RUNS_DIR = "runs"
CAMPAIGN_COPY = "campaign.yaml"
KPIS_CSV_COLUMNS = ("run_id", *AXIS_COLUMNS, "status", "message", "sim_time", *KPIS, *RUN_KPIS)
"""The columns of ``kpis.csv``, in order (documented in docs/CAMPAIGN.md)."""
TIMING_COLUMNS = tuple(name for name, kpi in {**KPIS, **RUN_KPIS}.items() if kpi.wall_clock)
"""Columns that measure wall-clock time: the only ones that differ between identical runs."""
_TEMPORARY = (".tmp", ".partial")


def utc_now() -> str:
    """The current time, ISO 8601 in UTC, to the second."""
    return datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that ``path`` is never seen half written."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _json(value: Any) -> str:
    return json.dumps(value, indent=2, allow_nan=True) + "\n"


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


class ResultStore:
    """The output directory ``out_dir`` of ``campaign`` with runs ``specs``.

    Nothing is read or written on construction: :meth:`check` refuses a directory holding
    another campaign, :meth:`begin` creates the layout and loads the finished runs.
    """

    def __init__(self, out_dir: Path, campaign: Campaign, specs: tuple[RunSpec, ...]) -> None:
        self.out_dir = Path(out_dir)
        self.campaign = campaign
        self.specs = specs
        self.hash = campaign_hash(specs)
        self.rows: dict[str, dict[str, Any]] = {}
        self._manifest: dict[str, Any] = {}

    @property
    def manifest_path(self) -> Path:
        return self.out_dir / MANIFEST_FILE

    def record_path(self, run_id: str) -> Path:
        return self.out_dir / RUNS_DIR / f"{run_id}.json"

    def check(self) -> None:
        """ConfigError (nothing written) unless the directory is new, empty or holds this campaign."""
        out = self.out_dir
        if out.exists() and not out.is_dir():
            raise ConfigError(f"{out}: is a file, not an output directory; choose another --out")
        if not out.is_dir() or not any(out.iterdir()):
            return
        if not self.manifest_path.is_file():
            raise ConfigError(f"{out}: is not empty and holds no {MANIFEST_FILE}; choose another --out")
        try:
            previous = json.loads(self.manifest_path.read_text(encoding="utf-8"))
            previous_hash, previous_name = previous["campaign_hash"], previous["campaign"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ConfigError(f"{out}: {MANIFEST_FILE} is unreadable ({error}); choose another --out") from None
        if previous_hash != self.hash:
            raise ConfigError(f"{out}: holds a different campaign ({previous_name!r}, hash {previous_hash[:12]}; "
                              f"this one is {self.campaign.name!r}, hash {self.hash[:12]}); choose another --out "
                              f"or remove the directory")
        self._manifest = previous

    def begin(self, execution: dict[str, Any]) -> None:
        """Create the layout, remove temporary files a killed run left, copy the campaign
        file, load the finished runs' records and write the manifest of this session."""
        self.check()
        for folder in (self.out_dir, self.out_dir / RUNS_DIR, self.out_dir / TIMESERIES_DIR):
            folder.mkdir(parents=True, exist_ok=True)
            for leftover in folder.iterdir():
                if leftover.is_file() and leftover.name.endswith(_TEMPORARY):
                    leftover.unlink(missing_ok=True)
        write_atomic(self.out_dir / CAMPAIGN_COPY, self.campaign.file.read_text(encoding="utf-8"))
        for spec in self.specs:
            row = self._read_record(spec.run_id)
            if row is not None:
                self.rows[spec.run_id] = row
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
            "columns": list(KPIS_CSV_COLUMNS),
            "timing_columns": list(TIMING_COLUMNS),
            "versions": versions(),
            "seeds": list(dict.fromkeys(spec.case.seed for spec in self.specs)),
            "friction": axes["friction"],
            "model_errors": axes["model_errors"],
            "axes": axes,
            "kpi_settings": settings.kpi.record(),
            "evaluation_window": None if settings.evaluation_window is None else list(settings.evaluation_window),
            "kpi_units": {name: kpi.unit for name, kpi in {**KPIS, **RUN_KPIS}.items()},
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
        }
        write_atomic(self.manifest_path, _json(self._manifest))
        self.write_kpis()

    def _read_record(self, run_id: str) -> dict[str, Any] | None:
        """The row of a finished run, None when it has no readable record."""
        try:
            record = json.loads(self.record_path(run_id).read_text(encoding="utf-8"))
            row = record["row"]
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return row if isinstance(row, dict) and row.get("run_id") == run_id else None

    def save(self, spec: RunSpec, row: dict[str, Any]) -> None:
        """Record a finished run (atomically)."""
        record = {"schema_version": RESULTS_SCHEMA_VERSION, "run_id": spec.run_id, "identity": spec.identity(),
                  "finished": utc_now(), "row": row}
        write_atomic(self.record_path(spec.run_id), _json(record))
        self.rows[spec.run_id] = row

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
        rows = [self.rows[spec.run_id] for spec in self.specs if spec.run_id in self.rows]
        frame = pd.DataFrame.from_records(rows, columns=list(KPIS_CSV_COLUMNS))
        write_atomic(self.out_dir / KPIS_FILE, frame.to_csv(index=False, lineterminator="\n"))

    def finish(self, executed: int, interrupted: bool) -> None:
        """Write ``kpis.csv`` and the manifest's end time, counts and this session's summary."""
        self.write_kpis()
        now = utc_now()
        self._manifest["sessions"][-1].update(end=now, executed=executed, interrupted=interrupted)
        self._manifest.update(end=now, status_counts=self.status_counts(),
                              finished_runs=len(self.rows))
        write_atomic(self.manifest_path, _json(self._manifest))

