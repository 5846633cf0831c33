"""Operating envelopes: for every cell of a campaign's other axes, where its runs stop passing.

A campaign with ``search:`` (:mod:`evaluator.campaign.envelope_search`) is expanded as a plain
campaign with the searched value at its default; each resulting case is a *cell*. Every cell is
searched by :class:`~evaluator.envelope.bisection.Bisection`, and each value it asks for is run
as the run a plain campaign with that value has (:meth:`Envelope.spec`: same case, same
settings, so the same run id). :meth:`Envelope.next_runs` is a pure function of the recorded
rows, handed to :func:`evaluator.campaign.runner.run_campaign` as ``more``: the scan of every
cell is one batch, then each bisection step of all cells is one batch, so the runs of a step go
through the worker pool together. A run passes when its status is ``ok`` and it meets the
``pass:`` bounds; a run with status ``error`` ends its cell's search (result ``error``)
without touching the others.

:func:`envelope_rows` gives the ``envelope.csv`` rows: the fixed axes, ``result``,
``passing`` and ``failing`` (the probed values closest to the change), ``runs``,
``monotonic`` and the run ids of the passing and failing runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import pandas as pd

from evaluator.campaign.axes import AXIS_BY_NAME, AXIS_COLUMNS, Case, axis_columns
from evaluator.campaign.campaign import Campaign
from evaluator.campaign.criteria import run_failures
from evaluator.campaign.envelope_search import SEARCH_AXES
from evaluator.campaign.expand import RunSpec, expand, run_spec
from evaluator.campaign.store import read_record
from evaluator.envelope.bisection import Bisection, Boundary
from evaluator.files import write_atomic
from evaluator.status import Status

ENVELOPE_FILE = "envelope.csv"
ERROR = "error"
"""The result of a cell whose search met a run with status ``error``."""
RESULT_COLUMNS = ("result", "passing", "failing", "runs", "monotonic", "passing_run_id", "failing_run_id")
"""The columns of ``envelope.csv`` after the fixed axes (documented in docs/CAMPAIGN.md)."""


@dataclass(frozen=True)
class CellResult:
    """The search of one cell: its ``case`` (the searched value at its default), the
    :class:`Boundary` (None when a run ended in ``error``; its message is in ``kpis.csv``) and
    the run ids of every value it ran (value -> run id, in the order asked)."""

    case: Case
    boundary: Boundary | None
    run_ids: dict[float, str]


class Envelope:
    """The envelope search of ``campaign`` (which has ``search:``) over its cells."""

    def __init__(self, campaign: Campaign) -> None:
        self.campaign = campaign
        self.axis = SEARCH_AXES[campaign.search.axis]
        self.bisection = Bisection(campaign.search)
        self.cells: tuple[Case, ...] = tuple(dict.fromkeys(spec.case for spec in expand(campaign)))
        self._specs: dict[tuple[int, float], RunSpec] = {}

    def spec(self, cell: int, value: float) -> RunSpec:
        """The run of cell ``cell`` at ``value``: the run a plain campaign with that value has."""
        key = (cell, value)
        if key not in self._specs:
            self._specs[key] = run_spec(*self.axis.run(self.cells[cell], self.campaign, value))
        return self._specs[key]

    def scan_runs(self) -> tuple[RunSpec, ...]:
        """The coarse scan of every cell, cell by cell, each run once."""
        scan = self.bisection.scan()
        runs = {}
        for cell in range(len(self.cells)):
            for value in scan:
                spec = self.spec(cell, value)
                runs.setdefault(spec.run_id, spec)
        return tuple(runs.values())

    def passes(self, row: Mapping[str, Any]) -> bool:
        """Whether a recorded run passes: status ``ok`` and within the ``pass:`` bounds."""
        return not run_failures(row, self.campaign.passing)

    def _walk(self, cell: int, rows: Mapping[str, Mapping[str, Any]]) -> tuple[tuple[RunSpec, ...], CellResult | None]:
        """Replay the search of ``cell`` over the recorded ``rows``: the runs it needs next and
        no result, or no runs and its result."""
        outcomes: dict[float, bool] = {}
        run_ids: dict[float, str] = {}
        while True:
            step = self.bisection.step(outcomes)
            if isinstance(step, Boundary):
                return (), CellResult(self.cells[cell], step, run_ids)
            specs = [self.spec(cell, value) for value in step]
            missing = tuple(spec for spec in specs if spec.run_id not in rows)
            if missing:
                return missing, None
            run_ids.update((value, spec.run_id) for value, spec in zip(step, specs))
            if any(rows[spec.run_id]["status"] == Status.ERROR for spec in specs):
                return (), CellResult(self.cells[cell], None, run_ids)
            outcomes.update((value, self.passes(rows[spec.run_id])) for value, spec in zip(step, specs))

    def next_runs(self, rows: Mapping[str, Mapping[str, Any]]) -> tuple[RunSpec, ...]:
        """The runs every unfinished cell needs next (its missing scan values or its next
        midpoint), each once; empty when every cell is decided."""
        runs: dict[str, RunSpec] = {}
        for cell in range(len(self.cells)):
            for spec in self._walk(cell, rows)[0]:
                runs.setdefault(spec.run_id, spec)
        return tuple(runs.values())

    def results(self, rows: Mapping[str, Mapping[str, Any]]) -> tuple[CellResult, ...] | None:
        """The result of every cell, or None while some cell still needs runs."""
        walked = [self._walk(cell, rows) for cell in range(len(self.cells))]
        if any(needed for needed, _ in walked):
            return None
        return tuple(result for _, result in walked)

    def fixed_columns(self) -> tuple[str, ...]:
        """The axis columns of ``envelope.csv``: those of ``kpis.csv`` but the searched axis's."""
        searched = {column for name in self.axis.case_axes for column, _ in AXIS_BY_NAME[name].columns}
        return tuple(column for column in AXIS_COLUMNS if column not in searched)


class RecordedRows(Mapping):
    """The rows of the valid records of an output folder, by run id, read when first asked
    for (the records are the truth; :func:`evaluator.campaign.store.read_record`)."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = Path(out_dir)
        self._rows: dict[str, dict[str, Any] | None] = {}

    def _row(self, run_id: str) -> dict[str, Any] | None:
        if run_id not in self._rows:
            record = read_record(self.out_dir, run_id)
            self._rows[run_id] = None if record is None else record.row
        return self._rows[run_id]

    def __getitem__(self, run_id: str) -> dict[str, Any]:
        row = self._row(run_id)
        if row is None:
            raise KeyError(run_id)
        return row

    def __contains__(self, run_id: object) -> bool:
        return isinstance(run_id, str) and self._row(run_id) is not None

    def __iter__(self) -> Iterator[str]:
        return (run_id for run_id, row in self._rows.items() if row is not None)

    def __len__(self) -> int:
        return sum(row is not None for row in self._rows.values())


def envelope_rows(envelope: Envelope, results: tuple[CellResult, ...]) -> list[dict[str, Any]]:
    """The ``envelope.csv`` rows, one per cell in expansion order: the fixed axes (as in
    ``kpis.csv``), then :data:`RESULT_COLUMNS`."""
    fixed = envelope.fixed_columns()
    rows = []
    for result in results:
        axes = axis_columns(result.case)
        boundary = result.boundary
        found = boundary is not None and boundary.passing is not None
        rows.append({
            **{column: axes[column] for column in fixed},
            "result": ERROR if boundary is None else boundary.result,
            "passing": boundary.passing if found else math.nan,
            "failing": boundary.failing if found else math.nan,
            "runs": len(set(result.run_ids.values())),
            "monotonic": None if boundary is None else boundary.monotonic,
            "passing_run_id": result.run_ids[boundary.passing] if found else "",
            "failing_run_id": result.run_ids[boundary.failing] if found else "",
        })
    return rows


def write_envelope(out_dir: Path, envelope: Envelope, results: tuple[CellResult, ...]) -> pd.DataFrame:
    """Write ``out_dir/envelope.csv`` (atomically) and return it as a table."""
    frame = pd.DataFrame.from_records(envelope_rows(envelope, results),
                                      columns=[*envelope.fixed_columns(), *RESULT_COLUMNS])
    write_atomic(Path(out_dir) / ENVELOPE_FILE, frame.to_csv(index=False, lineterminator="\n"))
    return frame
