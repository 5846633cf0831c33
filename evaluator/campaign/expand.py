"""The one expansion of a campaign into runs: product (or cases), exclude, include.

The product runs over the axes in :data:`~evaluator.campaign.axes.EXPANSION_ORDER` (the
first axis outermost, the seed innermost), so the runs of one condition and its controllers sit together; then the
``exclude`` rules remove cases and the ``include`` cases are appended. A campaign with
``cases`` uses that list instead of the product. A case that resolves to a run already in the
campaign adds nothing, so every run appears once, in a deterministic order.

Each :class:`RunSpec` is frozen and carries everything that determines its result; its
``run_id`` is the first 12 hex digits of the SHA-256 of the canonical JSON of
:meth:`RunSpec.identity` (sorted keys, floats as ``repr``). The wall-clock limit and the
places code and files are loaded from are not part of the identity.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from controllers.base import uses_model
from controllers.registry import controller_class, plugin_digest
from evaluator.campaign.axes import CASE_KEYS, EXPANSION_ORDER, Case, axis_columns
from evaluator.campaign.campaign import Campaign
from evaluator.campaign.values import NOMINAL, ModelError, RunSettings
from evaluator.errors import ConfigError

RUN_ID_LENGTH = 12
IDENTITY_VERSION = 2
"""Version of the identity layout: bumped when the meaning of a field changes, which changes
every run id."""


def canonical_json(value: Any) -> str:
    """JSON with sorted keys, no spaces and floats as ``repr`` (NaN and infinities as
    ``NaN``/``Infinity``): the same value always gives the same text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _value_data(value: Any) -> Any:
    """An axis value in the identity: a dataclass as its fields, anything else as it is."""
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value


def _scenario_data(ref: Any) -> dict[str, str]:
    """The scenario in the identity: its name and the digest of its files (not its path)."""
    return {"name": ref.name, "digest": ref.digest}


def _controller_data(variant: Any) -> dict[str, Any]:
    """The controller in the identity: its variant's fields and, for a controller registered by
    a plug-in file, the file's SHA-256 (``plugin_digest``), as a scenario's files."""
    data = dataclasses.asdict(variant)
    digest = plugin_digest(variant.controller)
    if digest is not None:
        data["plugin_digest"] = digest
    return data


_PART_DATA = {"scenario": _scenario_data, "controller": _controller_data}
_CASE_PARTS = tuple((axis, f"{json.dumps(axis)}:", _PART_DATA.get(axis, _value_data)) for axis in sorted(CASE_KEYS))
"""(axis, its key in the canonical text, how its value enters the identity), in key order."""


def _settings_data(settings: RunSettings) -> dict[str, Any]:
    """The shared settings in the identity: all but ``plugins`` and ``limits.wall_time``."""
    data = dataclasses.asdict(settings)
    del data["plugins"], data["limits"]["wall_time"]
    return data


_PARTS: dict[int, tuple[Any, str]] = {}
"""Canonical text of identity parts by object id; each entry holds its object, so the id
cannot be reused while the entry lives."""
_PARTS_KEPT = 100_000
"""Entries kept before the cache starts over."""


def _canonical_part(value: Any, data) -> str:
    """``canonical_json(data(value))``, computed once per object ``value``."""
    entry = _PARTS.get(id(value))
    if entry is not None and entry[0] is value:
        return entry[1]
    if len(_PARTS) >= _PARTS_KEPT:
        _PARTS.clear()
    text = canonical_json(data(value))
    _PARTS[id(value)] = (value, text)
    return text


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign, fully resolved.

    Attributes
    ----------
    case : the axis values; ``case.mu_known`` is False whenever the scenario's own friction
        applies.
    controller_mu : friction in the controller's model [-]: the road's when known, else the
        campaign's ``assumed_mu``.
    settings : what the campaign's runs share; ``settings.limits.wall_time`` (the wall-clock
        limit [s]) and ``settings.plugins`` are not part of the identity; the content of the
        plug-in file that registered the controller is (``plugin_digest``).
    """

    case: Case
    controller_mu: float
    settings: RunSettings

    def identity(self) -> dict[str, Any]:
        """Everything that determines the run's result, as JSON-ready data: the case (every
        axis value as a dict, the scenario by name and file digest), the controller's mu and
        the shared settings without ``plugins`` and ``limits.wall_time``."""
        return json.loads(self.identity_text())

    def identity_text(self) -> str:
        """The canonical JSON of :meth:`identity` (what the run id hashes), composed from the
        canonical text of each part; the text of an axis value or of the settings is computed
        once per object (a product shares them among its runs), which keeps a 100,000-run
        expansion to seconds."""
        case = ",".join([key + _canonical_part(getattr(self.case, axis), data) for axis, key, data in _CASE_PARTS])
        return (f'{{"case":{{{case}}},"controller_mu":{canonical_json(self.controller_mu)},'
                f'"identity_version":{IDENTITY_VERSION},"settings":{_canonical_part(self.settings, _settings_data)}}}')

    @cached_property
    def run_id(self) -> str:
        """First :data:`RUN_ID_LENGTH` hex digits of SHA-256 of the canonical identity."""
        return hashlib.sha256(self.identity_text().encode()).hexdigest()[:RUN_ID_LENGTH]

    def axes(self) -> dict[str, Any]:
        """The axis columns of ``kpis.csv`` (:data:`~evaluator.campaign.axes.AXIS_COLUMNS`):
        names of named values, ``mu`` [-] (NaN for the scenario's own friction), ``mu_known``
        and ``seed``."""
        return axis_columns(self.case)


def run_spec(case: Case, campaign: Campaign) -> RunSpec:
    """The run of ``case`` with the campaign's shared settings. A model-free controller
    (``uses_model`` False) always gets the nominal model, so a model-error sweep gives it one
    run per case of the other axes (they have the same run id)."""
    known = case.mu_known and case.friction.mu is not None
    if not uses_model(controller_class(case.controller.controller)):
        case = dataclasses.replace(case, model_error=_NOMINAL_MODEL)
    return RunSpec(case=case if case.mu_known == known else dataclasses.replace(case, mu_known=known),
                   controller_mu=case.friction.mu if known else campaign.assumed_mu, settings=campaign.settings)


_NOMINAL_MODEL = ModelError(NOMINAL)


def _product(campaign: Campaign) -> list[Case]:
    tables = [getattr(campaign.axes, axis) for axis in EXPANSION_ORDER]
    return [Case(**dict(zip(EXPANSION_ORDER, values))) for values in itertools.product(*tables)]


def expand(campaign: Campaign) -> tuple[RunSpec, ...]:
    """The runs of ``campaign`` in expansion order, each once; ConfigError when none is left
    or when there are more than ``campaign.max_runs`` (then before expanding a product that
    no exclude rule can shrink)."""
    if campaign.cases is None and not campaign.exclude:
        _check_size(math.prod(len(getattr(campaign.axes, axis)) for axis in EXPANSION_ORDER), campaign, "up to ")
    base = list(campaign.cases) if campaign.cases is not None else _product(campaign)
    # Rules see the resolved case (mu_known is False wherever the scenario's own friction applies).
    kept = [spec for spec in (run_spec(case, campaign) for case in base)
            if not any(rule.matches(spec.case) for rule in campaign.exclude)]
    runs: dict[str, RunSpec] = {}
    for spec in kept + [run_spec(case, campaign) for case in campaign.include]:
        runs.setdefault(spec.run_id, spec)
    if not runs:
        raise ConfigError(f"{campaign.file}: exclude: the rules exclude every run; allowed: rules that leave at "
                          f"least one run (or include cases)")
    _check_size(len(runs), campaign, "")
    return tuple(runs.values())


def _check_size(count: int, campaign: Campaign, bound: str) -> None:
    """ConfigError naming the count when ``count`` runs exceed the campaign's ``max_runs``."""
    if count > campaign.max_runs:
        raise ConfigError(f"{campaign.file}: max_runs: the campaign expands to {bound}{count} runs, more than "
                          f"max_runs {campaign.max_runs}; allowed: at most max_runs runs (set max_runs: {count} "
                          f"to run them)")


def campaign_hash(specs: tuple[RunSpec, ...]) -> str:
    """SHA-256 of the ordered run ids: equal for campaigns that run the same runs in the
    same order, whatever their files look like."""
    return hashlib.sha256(canonical_json([spec.run_id for spec in specs]).encode()).hexdigest()
