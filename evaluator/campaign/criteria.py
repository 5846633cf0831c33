"""Pass criteria of a campaign (its ``criteria:`` key), for CI: KPI bounds every run must meet.

``criteria: {max_abs_lateral_error: 0.25, min_time_to_collision: 1.5}`` bounds each KPI of
:data:`evaluator.kpi.KPIS` by a number: a KPI whose name starts with ``min_`` must be at least
it, any other at most it. ``{KPI: {min: a, max: b}}`` gives either bound or both explicitly.
A run passes when its status is ``ok`` and every bounded KPI is within its bounds (a KPI that
could not be computed, NaN, fails its bound; ``inf`` meets a lower bound). Criteria do not
change what runs or their ids; they judge the recorded rows of ``kpis.csv``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import pandas as pd

KPIS_FILE = "kpis.csv"


LOWER_PREFIX = "min_"
"""A KPI named ``min_...`` bounded by a bare number is bounded from below."""


@dataclass(frozen=True)
class Criterion:
    """``low <= kpi <= high`` (either bound may be None)."""

    kpi: str
    low: float | None = None
    high: float | None = None

    def violation(self, value: float) -> str | None:
        """Why ``value`` breaks the criterion (e.g. ``max_abs_lateral_error 0.0182 > 0.015``),
        or None when it meets it."""
        if math.isnan(value):
            return f"{self.kpi} could not be computed (NaN)"
        if self.high is not None and value > self.high:
            return f"{self.kpi} {_number(value)} > {_number(self.high)}"
        if self.low is not None and value < self.low:
            return f"{self.kpi} {_number(value)} < {_number(self.low)}"
        return None

    def text(self) -> str:
        """The criterion as written in a report: ``max_abs_lateral_error <= 0.015``."""
        parts = [f"{_number(self.low)} <="] if self.low is not None else []
        parts.append(self.kpi)
        if self.high is not None:
            parts.append(f"<= {_number(self.high)}")
        return " ".join(parts)


def _number(value: float) -> str:
    return f"{value:.4g}"


def parse_criteria(value: Mapping[str, Any]) -> tuple[Criterion, ...]:
    """The schema-valid ``criteria:`` mapping as criteria, in file order."""
    criteria = []
    for kpi, bound in value.items():
        if isinstance(bound, Mapping):
            criteria.append(Criterion(kpi, low=_float(bound.get("min")), high=_float(bound.get("max"))))
        elif kpi.startswith(LOWER_PREFIX):
            criteria.append(Criterion(kpi, low=float(bound)))
        else:
            criteria.append(Criterion(kpi, high=float(bound)))
    return tuple(criteria)


def _float(value: Any) -> float | None:
    return None if value is None else float(value)


def as_float(value: Any) -> float:
    """A ``kpis.csv`` cell as a number: empty is NaN, ``inf`` is infinity."""
    return math.nan if value is None or value == "" else float(value)


def criteria_schema(kpis: Mapping[str, Any]) -> dict[str, Any]:
    """JSON schema of ``criteria:``: KPI name -> a bound or ``{min, max}``."""
    number = {"type": "number"}
    bound = {"oneOf": [number, {"type": "object", "additionalProperties": False, "minProperties": 1,
                                "properties": {"min": number, "max": number}}]}
    return {"type": "object", "additionalProperties": False, "default": {},
            "description": "KPI bounds every run must meet (min_* KPIs: at least the number, others: at most); "
                           "a failure exits with code 3",
            "properties": {name: bound for name in kpis}}


def run_failures(row: Mapping[str, Any], criteria: tuple[Criterion, ...]) -> list[str]:
    """Why the run of a ``kpis.csv`` row fails: its status when not ``ok`` (with the message),
    else every violated criterion; empty when it passes."""
    if row["status"] != "ok":
        message = str(row.get("message") or "")
        return [f"status {row['status']}" + (f": {message}" if message else "")]
    failures = []
    for criterion in criteria:
        problem = criterion.violation(as_float(row[criterion.kpi]))
        if problem is not None:
            failures.append(problem)
    return failures


def read_kpis(out_dir: Path) -> pd.DataFrame:
    """The rows of ``out_dir/kpis.csv`` with every cell as its text (empty for NaN)."""
    return pd.read_csv(Path(out_dir) / KPIS_FILE, dtype=str, keep_default_na=False)
