"""A validated campaign file (:class:`Campaign`) and its ``exclude`` rules (:class:`Rule`).

Built by :mod:`evaluator.campaign.parser`, expanded into runs by :mod:`evaluator.campaign.expand`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from evaluator import defaults
from evaluator.campaign.axes import Axes, Case
from evaluator.campaign.criteria import Criterion
from evaluator.campaign.values import Execution, RunSettings, Search, axis_label


@dataclass(frozen=True)
class Rule:
    """An ``exclude`` rule: ``conditions`` pairs (axis, allowed labels); a case matches when
    each named axis has one of its labels."""

    conditions: tuple[tuple[str, tuple[Any, ...]], ...]

    def matches(self, case: Case) -> bool:
        """True when every condition holds for ``case``."""
        return all(axis_label(getattr(case, axis)) in labels for axis, labels in self.conditions)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file.

    Attributes
    ----------
    name, description : from the file; ``name`` is the default output folder.
    file : the campaign file.
    axes : the value tables of the product.
    assumed_mu : friction the controller assumes when it does not know the road's [-].
    exclude, include : rules removing cases from the product, cases added after them.
    cases : the explicit list of cases that replaces the product, or None.
    settings : what every run shares.
    execution : where and how the runs execute (not part of any run's identity).
    max_runs : most runs the expansion may give (``max_runs``; not part of any run's identity).
    criteria : KPI bounds every run must meet (:mod:`evaluator.campaign.criteria`; not part of
        any run's identity).
    scenario_paths : folders searched for scenario names before ``LATEVAL_SCENARIOS`` and the
        catalogue (absolute).
    search : the value ``evaluate envelope`` searches (``search:``), or None for a plain campaign.
    passing : the KPI bounds of a passing run in the envelope (``pass:``; status ``ok`` always).
        Neither is part of any run's identity.
    """

    name: str
    description: str
    file: Path
    axes: Axes
    assumed_mu: float
    exclude: tuple[Rule, ...]
    include: tuple[Case, ...]
    cases: tuple[Case, ...] | None
    settings: RunSettings
    execution: Execution
    max_runs: int = defaults.MAX_RUNS
    criteria: tuple[Criterion, ...] = ()
    scenario_paths: tuple[Path, ...] = ()
    search: Search | None = None
    passing: tuple[Criterion, ...] = ()
