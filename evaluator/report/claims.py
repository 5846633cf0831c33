"""The paper's Section VI claims, re-measured on a campaign's results.

A campaign is a *paper comparison* (:func:`is_paper_comparison`) when it runs the paper's three
controllers (``smc``, ``ii``, ``pbc_pi``) with controller-model errors on ``Cf`` and on ``m``.
Each claim of the paper's Section VI list (docs/TAGNE2015.md) becomes a :class:`Claim` whose
finding is a sentence built from the numbers, ending with whether the claim holds. The
criteria that turn the paper's words into numbers ("roughly doubles", "almost unchanged",
"without chattering") are the module constants below, stated in every sentence that uses them.

Per scenario, the runs are those at the reference condition for every axis but the model
error (see :meth:`CampaignResults.at_reference`). The claims are checked once per PBC-PI
variant of the campaign (:func:`pbc_variants`: ``pbc_pi`` with the paper's gains, and for
instance ``pbc_pi_margin``), each in the PBC-PI column beside ``smc`` and ``ii``. A value is the worst over the seeds of a
(controller, model error) cell; a cell with a run that did not end ok counts as failed, an
infinite error beyond every bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from evaluator.report.results import CampaignResults
from evaluator.report.summary import condition_text
from evaluator.report.tables import Table, format_number

PAPER_CONTROLLERS = ("smc", "ii", "pbc_pi")
"""The paper's controllers, by registry name, in the paper's order."""

PAPER_FIELDS = ("Cf", "m")
"""The controller-model parameters the paper perturbs (Figs. 12 and 13)."""

NOMINAL_BOUND = 0.10
"""Tagne Section VI: with nominal parameters the lateral error stays under 10 cm [m]."""

CHATTERING_FREE = 0.01
"""A steering angle counts as free of chattering when under 1 % of its energy lies above the
chattering cut-off (the ``steer_chattering_index`` KPI) [-]."""

ROUGHLY_DOUBLE = (1.5, 2.5)
"""Range of max ke / median ke taken as "roughly doubles" [-]."""

ALMOST_UNCHANGED = 0.2
"""Largest relative change of the max lateral error from nominal that counts as "almost
unchanged" [-]."""

LARGE_TURN_SHARE = 0.5
"""The large turn: where the reference lateral acceleration vx^2 |rho| is at least this share of
its maximum over the run [-]."""

HOLDS, FAILS, UNCHECKED = "holds", "does not hold", "cannot be checked"
"""The verdicts."""

ERROR = "max_abs_lateral_error"
SMOOTHNESS = {"steer_chattering_index": "chattering index", "rms_steer_rate": "RMS steering rate",
              "steer_total_variation": "steering total variation"}
"""The steering-smoothness KPIs and their names in sentences."""


@dataclass(frozen=True)
class Claim:
    """One claim: its ``topic``, what the ``paper`` states, our ``finding`` (a sentence from the
    numbers, ending with the verdict) and the ``verdict`` (:data:`HOLDS`, :data:`FAILS` or
    :data:`UNCHECKED`)."""

    topic: str
    paper: str
    finding: str
    verdict: str


def pbc_variants(results: CampaignResults) -> tuple[str, ...]:
    """The controller variants of the campaign that are ``pbc_pi`` (with any gains), in report
    order: those the manifest's ``axes.controllers`` defines as ``pbc_pi``, and a variant named
    ``pbc_pi`` that it does not define."""
    axes = results.manifest["axes"] if "axes" in results.manifest else {}
    defined = axes["controllers"] if "controllers" in axes else {}
    return tuple(name for name in results.orders["controller"]
                 if (defined[name]["controller"] if name in defined else name) == "pbc_pi")


def is_paper_comparison(results: CampaignResults) -> bool:
    """True when the campaign runs smc, ii and a pbc_pi variant with single-parameter model
    errors on both Cf and m."""
    fields = {error.single[0] for error in results.model_errors.values() if error.single is not None}
    return ({"smc", "ii"} <= set(results.orders["controller"]) and bool(pbc_variants(results))
            and set(PAPER_FIELDS) <= fields)


def _cm(value: float) -> str:
    return f"{100.0 * value:.1f} cm"


def _when(times: list[float]) -> str:
    """``at t = 25.0 s`` or ``at t = 24.5 to 25.5 s`` for a non-empty list of times [s]."""
    low, high = f"{min(times):.1f}", f"{max(times):.1f}"
    return f"at t = {low} s" if low == high else f"at t = {low} to {high} s"


def _large_turn_share(series: pd.DataFrame) -> np.ndarray:
    """Per row, the reference lateral acceleration vx^2 |rho| = |vx yaw_rate_ref| as a share of
    its maximum over the run (NaN when it is zero throughout)."""
    demand = np.abs(series["vx"].to_numpy(dtype=float) * series["yaw_rate_ref"].to_numpy(dtype=float))
    peak = float(np.max(demand)) if demand.size else 0.0
    return demand / peak if peak > 0 else np.full(demand.shape, math.nan)


class _Scenario:
    """The cells of one scenario for the claims: worst values over seeds, texts, time series."""

    def __init__(self, results: CampaignResults, scenario: str, pbc: str = "pbc_pi") -> None:
        self.results = results
        self.names = {"smc": "smc", "ii": "ii", "pbc_pi": pbc}
        """The variant in each paper controller's column."""
        runs = results.runs[results.runs["scenario"] == scenario]
        self.runs = results.at_reference(runs, ("scenario", "controller", "model_error"))
        self.nominal = results.nominal_model_error
        present = set(self.runs["model_error"])
        self.errors: dict[str, list[str]] = {name: [] for name in PAPER_FIELDS}
        for name in results.orders["model_error"]:
            single = results.model_errors[name].single
            if name in present and single is not None and single[0] in self.errors:
                self.errors[single[0]].append(name)
        self.seeds = len(set(self.runs["seed"]))
        self.cells = dict(tuple(self.runs.groupby(["controller", "model_error"], sort=False)))

    def _cell(self, controller: str, model_error: str | None) -> pd.DataFrame:
        return self.cells.get((self.names[controller], model_error), self.runs.iloc[0:0])

    def worst(self, controller: str, model_error: str | None, kpi: str) -> float:
        """Largest value over the seeds; inf when a run failed; NaN without runs or values."""
        cell = self._cell(controller, model_error)
        if cell.empty:
            return math.nan
        if (cell["status"] != "ok").any():
            return math.inf
        values = cell[kpi].to_numpy(dtype=float)
        return float(np.max(values)) if not np.all(np.isnan(values)) else math.nan

    def text(self, controller: str, model_error: str | None, kpi: str,
             show: Callable[[float], str] = _cm) -> str:
        """The worst value as text: ``failed (diverged)`` for a failed cell, ``no run``, ``n/a``."""
        cell = self._cell(controller, model_error)
        value = self.worst(controller, model_error, kpi)
        if cell.empty:
            return "no run"
        if math.isinf(value):
            return f"failed ({', '.join(sorted(set(cell['status']) - {'ok'}))})"
        return "n/a" if math.isnan(value) else show(value)

    def ratio(self, controller: str, model_error: str) -> float:
        """Degradation ratio of the worst max |e| against nominal; NaN if nominal is not a positive number."""
        nominal = self.worst(controller, self.nominal, ERROR)
        if not (math.isfinite(nominal) and nominal > 0):
            return math.nan
        return self.worst(controller, model_error, ERROR) / nominal

    def series(self, controller: str, model_error: str | None) -> pd.DataFrame | None:
        """Time series of the cell's first seed, None when absent."""
        cell = self._cell(controller, model_error)
        return None if cell.empty else self.results.timeseries(cell.iloc[0]["run_id"])

    def perturbed(self) -> list[str]:
        """The Cf and m model errors present, Cf first."""
        return [name for field in PAPER_FIELDS for name in self.errors[field]]

    def label(self, model_error: str) -> str:
        return self.results.model_errors[model_error].label


def _verdict(values: list[float], holds: bool) -> str:
    """:data:`UNCHECKED` when a value is NaN, else whether the claim ``holds``."""
    return UNCHECKED if any(math.isnan(value) for value in values) else (HOLDS if holds else FAILS)


def _every(values: list[float], passes: Callable[[float], bool]) -> str:
    """The verdict of "every value ``passes``": :data:`FAILS` as soon as a known value does not,
    else :data:`UNCHECKED` when a value is NaN, else :data:`HOLDS`."""
    known = [value for value in values if not math.isnan(value)]
    if not all(passes(value) for value in known):
        return FAILS
    return UNCHECKED if len(known) < len(values) else HOLDS


def _indicator(first: float, second: float, relation: Callable[[float, float], bool]) -> float:
    """1 when ``relation(first, second)``, 0 when not, NaN when either is NaN."""
    return math.nan if math.isnan(first) or math.isnan(second) else float(relation(first, second))


def _span(values: list[float]) -> str:
    """``low to high`` over the known values, ``n/a`` without any."""
    known = [value for value in values if not math.isnan(value)]
    return f"{format_number(min(known))} to {format_number(max(known))}" if known else "n/a"


@dataclass(frozen=True)
class _Finding:
    """What a measurement found: the ``fact`` (numbers), the ``judgement`` against the
    criterion, the ``verdict``, and ``why`` it cannot be checked when it cannot."""

    fact: str
    judgement: str
    verdict: str
    why: str = "a value is missing"


def _listing(data: _Scenario, model_error: str | None, kpi: str, show: Callable[[float], str] = _cm,
             controllers: tuple[str, ...] = PAPER_CONTROLLERS) -> str:
    return ", ".join(f"{data.names[name]} {data.text(name, model_error, kpi, show)}" for name in controllers)


def _nominal_accuracy(data: _Scenario) -> _Finding:
    values = [data.worst(name, data.nominal, ERROR) for name in PAPER_CONTROLLERS]
    over = [data.names[name] for name, value in zip(PAPER_CONTROLLERS, values) if value >= NOMINAL_BOUND]
    return _Finding(
        f"With nominal parameters the max |lateral error| is {_listing(data, data.nominal, ERROR)}",
        f"{' and '.join(over)} not under {_cm(NOMINAL_BOUND)}" if over else f"all under {_cm(NOMINAL_BOUND)}",
        _every(values, lambda value: value < NOMINAL_BOUND))


def _smallest_error(data: _Scenario) -> _Finding:
    values = {name: data.worst(name, data.nominal, ERROR) for name in PAPER_CONTROLLERS}
    rms = {name: data.worst(name, data.nominal, "rms_lateral_error") for name in PAPER_CONTROLLERS}
    verdict = _verdict([*values.values(), *rms.values()],
                       values["ii"] <= values["smc"] and values["pbc_pi"] <= values["smc"])
    best = data.names[min(PAPER_CONTROLLERS, key=lambda name: values[name])]
    best_rms = data.names[min(PAPER_CONTROLLERS, key=lambda name: rms[name])]
    smallest = (f"{best} has the smallest maximum and RMS error" if best == best_rms
                else f"{best} has the smallest maximum and {best_rms} the smallest RMS error")
    return _Finding(
        f"With nominal parameters the max |lateral error| is {_listing(data, data.nominal, ERROR)} and the RMS "
        f"error {_listing(data, data.nominal, 'rms_lateral_error')}",
        f"{smallest}; I&I and PBC-PI are {'both' if verdict == HOLDS else 'not both'} at or below SMC's maximum",
        verdict)


def _no_chattering(data: _Scenario) -> _Finding:
    kpi, smooth = "steer_chattering_index", ("ii", "pbc_pi")
    values = [data.worst(name, data.nominal, kpi) for name in smooth]
    chattering = [data.names[name] for name, value in zip(smooth, values) if value >= CHATTERING_FREE]
    criterion = f"the {100.0 * CHATTERING_FREE:g} % taken as free of chattering"
    return _Finding(
        f"Share of the nominal steering energy above {format_number(data.results.chattering_cutoff)} Hz: "
        f"{_listing(data, data.nominal, kpi, lambda value: f'{100.0 * value:.2g} %')}",
        f"{' and '.join(chattering)} at or over {criterion}" if chattering else f"I&I and PBC-PI under {criterion}",
        _every(values, lambda value: value < CHATTERING_FREE))


def _smoothest(data: _Scenario) -> _Finding:
    parts, smallest, values = [], [], []
    for kpi, name in SMOOTHNESS.items():
        by_controller = {controller: data.worst(controller, data.nominal, kpi) for controller in PAPER_CONTROLLERS}
        values += by_controller.values()
        smallest.append(min(PAPER_CONTROLLERS, key=lambda controller: by_controller[controller]))
        parts.append(f"{name} {_listing(data, data.nominal, kpi, format_number)}")
    wins = smallest.count("ii")
    lowest = "; ".join(f"lowest {name}: {data.names[best]}" for name, best in zip(SMOOTHNESS.values(), smallest))
    return _Finding(f"With nominal parameters: {'; '.join(parts)}",
                    f"{lowest}; I&I is lowest in {wins} of {len(SMOOTHNESS)} measures",
                    _verdict(values, wins == len(SMOOTHNESS)))


def _pbc_gain(data: _Scenario) -> _Finding:
    series = data.series("pbc_pi", data.nominal)
    if series is None or series.empty or "ctrl_ke" not in series.columns:
        return _Finding(f"The nominal {data.names['pbc_pi']} run", "", UNCHECKED, "no time series with ctrl_ke")
    gain = series["ctrl_ke"].to_numpy(dtype=float)
    peak = int(np.argmax(gain))
    median = float(np.median(gain))
    ratio = float(gain[peak]) / median if median > 0 else math.nan
    share = float(_large_turn_share(series)[peak])
    in_turn = share >= LARGE_TURN_SHARE
    low, high = ROUGHLY_DOUBLE
    return _Finding(
        f"In the nominal {data.names['pbc_pi']} run ke has median {format_number(median)} and maximum {format_number(gain[peak])} "
        f"at t = {series['t'].iloc[peak]:.1f} s, where the reference lateral acceleration is "
        f"{100.0 * share:.0f} % of its maximum",
        f"max/median {format_number(ratio)} is {'within' if low <= ratio <= high else 'outside'} the "
        f"{low:g}-{high:g} taken as roughly double, and the maximum is {'inside' if in_turn else 'outside'} the "
        f"large turn (where that share is {100.0 * LARGE_TURN_SHARE:.0f} % or more)",
        _verdict([ratio, share], low <= ratio <= high and in_turn),
        "ke or the reference lateral acceleration is not positive")


def _stiffness_40(data: _Scenario) -> _Finding:
    size = {name: abs(data.results.model_errors[name].single[1]) for name in data.errors["Cf"]}
    largest = max(size.values())
    levels = [name for name in data.errors["Cf"] if math.isclose(size[name], largest, rel_tol=1e-9)]
    values = [data.worst(controller, name, ERROR) for controller in ("ii", "pbc_pi") for name in levels]
    verdict = _every(values, lambda value: value < data.results.lateral_bound)
    listing = "; ".join(f"{data.label(name)}: {_listing(data, name, ERROR, controllers=('ii', 'pbc_pi'))}"
                        for name in levels)
    return _Finding(f"Max |lateral error| at the largest Cf errors: {listing}",
                    f"{'all' if verdict == HOLDS else 'not all'} under the {_cm(data.results.lateral_bound)} bound",
                    verdict)


def _degradation(data: _Scenario, controller: str) -> str:
    """How one controller's max |e| degrades over the Cf and m errors, against the bound."""
    perturbed = data.perturbed()
    bound = data.results.lateral_bound
    worst = max(perturbed, key=lambda name: data.worst(controller, name, ERROR))
    over = sum(data.worst(controller, name, ERROR) >= bound for name in perturbed)
    ratio = data.ratio(controller, worst)
    growth = f" (×{format_number(ratio)} nominal)" if math.isfinite(ratio) else ""
    return (f"{data.names[controller]} nominal {data.text(controller, data.nominal, ERROR)}, worst "
            f"{data.text(controller, worst, ERROR)} at {data.label(worst)}{growth}, at or over {_cm(bound)} in "
            f"{over} of {len(perturbed)} Cf and m errors")


def _robustness(data: _Scenario) -> _Finding:
    values = [data.worst(controller, name, ERROR) for controller in ("ii", "pbc_pi") for name in data.perturbed()]
    verdict = _every(values, lambda value: value < data.results.lateral_bound)
    return _Finding("Per controller: " + "; ".join(_degradation(data, controller) for controller in PAPER_CONTROLLERS),
                    f"I&I and PBC-PI {'stay' if verdict == HOLDS else 'do not stay'} under the bound for every error",
                    verdict)


def _smc_peak(data: _Scenario) -> _Finding:
    inside, times, unseen = 0, [], []
    for name in data.perturbed():
        series = data.series("smc", name)
        if series is None or series.empty:
            unseen.append(data.label(name))
            continue
        peak = int(np.argmax(np.abs(series["lateral_error"].to_numpy(dtype=float))))
        inside += bool(_large_turn_share(series)[peak] >= LARGE_TURN_SHARE)
        times.append(float(series["t"].iloc[peak]))
    if unseen:
        return _Finding("SMC's error peaks", "", UNCHECKED, f"no time series for {', '.join(unseen)}")
    return _Finding(
        f"SMC's largest |lateral error| under the {len(times)} Cf and m errors occurs {_when(times)}",
        f"in {inside} of {len(times)} runs inside the large turn (reference lateral acceleration "
        f"{100.0 * LARGE_TURN_SHARE:.0f} % of its maximum or more)",
        HOLDS if inside == len(times) else FAILS)


def _pbc_unchanged(data: _Scenario) -> _Finding:
    ratios = [data.ratio("pbc_pi", name) for name in data.perturbed()]
    verdict = _every(ratios, lambda ratio: abs(ratio - 1.0) <= ALMOST_UNCHANGED)
    return _Finding(
        f"{data.names['pbc_pi']}'s max |lateral error| under the {len(ratios)} Cf and m errors is {_span(ratios)} times nominal",
        f"{'within' if verdict == HOLDS else 'not within'} the ±{100.0 * ALMOST_UNCHANGED:.0f} % taken as "
        "almost unchanged",
        verdict, "the nominal pbc_pi run failed, or its error is missing or zero")


def _ii_below_smc(data: _Scenario) -> _Finding:
    pairs = [(name, data.worst("ii", name, ERROR), data.worst("smc", name, ERROR)) for name in data.perturbed()]
    above = [data.label(name) for name, ii, smc in pairs if not ii < smc]
    return _Finding(
        "Max |lateral error| of ii and smc: " + "; ".join(
            f"{data.label(name)} {_listing(data, name, ERROR, controllers=('ii', 'smc'))}" for name, _, _ in pairs),
        f"I&I is below SMC in {len(pairs) - len(above)} of {len(pairs)} errors"
        + (f" (not at {', '.join(above)})" if above else ""),
        _every([_indicator(ii, smc, lambda a, b: a < b) for _, ii, smc in pairs], bool))


def _smc_grows_most(data: _Scenario) -> _Finding:
    worst = {controller: max(((data.ratio(controller, name), name) for name in data.perturbed()),
                             key=lambda pair: -math.inf if math.isnan(pair[0]) else pair[0])
             for controller in PAPER_CONTROLLERS}
    verdict = _every([_indicator(worst["smc"][0], worst[other][0], lambda a, b: a > b) for other in ("ii", "pbc_pi")],
                     bool)
    known = [ratio for ratio, _ in worst.values() if not math.isnan(ratio)]
    leaders = [data.names[controller] for controller, (ratio, _) in worst.items() if known and ratio == max(known)]
    listing = ", ".join(f"{data.names[controller]} ×{format_number(ratio)} ({data.label(name)})"
                        for controller, (ratio, name) in worst.items())
    return _Finding(f"Largest max |lateral error| over nominal: {listing}",
                    f"{' and '.join(leaders)} grow{'s' if len(leaders) == 1 else ''} most",
                    verdict, "a nominal run failed, or its error is missing or zero")


@dataclass(frozen=True)
class _ClaimSpec:
    """A claim of the paper: ``topic``, the ``paper``'s statement, the ``measure`` that checks
    it, and whether it needs the nominal and the Cf and m model errors (``model_errors``)."""

    topic: str
    paper: str
    measure: Callable[[_Scenario], _Finding]
    model_errors: bool


CLAIMS = (
    _ClaimSpec("Nominal accuracy", "With nominal parameters all three controllers keep the lateral error under "
               "10 cm (Fig. 9b).", _nominal_accuracy, False),
    _ClaimSpec("Smallest error", "The controllers have comparable maximum errors; I&I and PBC-PI perform "
               "similarly to or better than SMC.", _smallest_error, False),
    _ClaimSpec("Steering without chattering", "I&I and PBC-PI give a continuous steering angle without "
               "chattering (Fig. 10).", _no_chattering, False),
    _ClaimSpec("Smoothest steering", "I&I gives the smoothest steering angle (Fig. 10).", _smoothest, False),
    _ClaimSpec("PBC gain in the large turn", "In the large turn (around t = 25 s) the nonlinear gain ke roughly "
               "doubles the PBC-PI gains (Fig. 11).", _pbc_gain, False),
    _ClaimSpec("I&I and PBC-PI at the largest Cf errors", "With cornering-stiffness errors of ±40 % I&I and "
               "PBC-PI keep acceptable errors, under the 25 cm safe-driving bound (Fig. 12).", _stiffness_40, True),
    _ClaimSpec("Robustness to Cf and m errors", "I&I's error depends on the uncertainty but remains acceptable "
               "even for large variations; the mass errors give similar results (Fig. 13).", _robustness, True),
    _ClaimSpec("SMC peak in the large turn", "Under parameter errors SMC's lateral error peaks in the large turn "
               "at high speed (around t = 25 s).", _smc_peak, True),
    _ClaimSpec("PBC-PI insensitive to the model", "The PBC-PI error is almost unchanged by the parameter "
               "uncertainty.", _pbc_unchanged, True),
    _ClaimSpec("I&I below SMC under model errors", "Under parameter errors the maximum error of I&I stays lower "
               "than that of SMC.", _ii_below_smc, True),
    _ClaimSpec("SMC degrades most", "SMC's maximum error grows most with the parameter errors.", _smc_grows_most, True),
)
"""The claims of the paper's Section VI (docs/TAGNE2015.md), in its order."""


def _missing_errors(data: _Scenario) -> str:
    """What the model-error claims lack in this scenario (empty when nothing)."""
    if data.nominal is None:
        return "no nominal model error"
    missing = [name for name in PAPER_FIELDS if not data.errors[name]]
    return f"no {' or '.join(missing)} model error" if missing else ""


def _check(spec: _ClaimSpec, data: _Scenario) -> Claim:
    """The claim with its finding: the fact, the judgement, the verdict (or why it is unchecked)."""
    missing = _missing_errors(data) if spec.model_errors else ""
    finding = _Finding("The model-error runs", "", UNCHECKED, missing) if missing else spec.measure(data)
    if finding.verdict == UNCHECKED:
        return Claim(spec.topic, spec.paper, f"{finding.fact}: the claim cannot be checked ({finding.why}).", UNCHECKED)
    return Claim(spec.topic, spec.paper, f"{finding.fact}; {finding.judgement}: the claim {finding.verdict}.",
                 finding.verdict)


@dataclass(frozen=True)
class ScenarioClaims:
    """The claims re-measured on one scenario with one PBC-PI variant (``pbc``): the ``runs`` they use (the reference condition
    of the other axes), the measured test ``conditions``, the ``claims`` and our numbers for the
    paper's Table III (``table``)."""

    scenario: str
    runs: str
    conditions: str
    claims: tuple[Claim, ...]
    table: Table
    pbc: str = "pbc_pi"
    """The PBC-PI variant in the PBC-PI column."""


def paper_claims(results: CampaignResults) -> list[ScenarioClaims]:
    """Every claim for every scenario and PBC-PI variant of a paper comparison (see
    :func:`is_paper_comparison`), the variants of a scenario in report order."""
    measured = []
    for scenario in results.orders["scenario"]:
        for pbc in pbc_variants(results):
            data = _Scenario(results, scenario, pbc)
            held = condition_text(results, data.runs.iloc[0], ("scenario", "controller", "model_error"))
            runs = "; ".join(filter(None, (held, f"{data.seeds} seed(s)")))
            measured.append(ScenarioClaims(scenario, runs, _conditions(data),
                                           tuple(_check(spec, data) for spec in CLAIMS), table_iii(data), pbc))
    return measured


def _conditions(data: _Scenario) -> str:
    """The track as the longest nominal run saw it, beside the paper's test conditions."""
    sensing = ", ".join(sorted(set(data.runs["sensing"])))
    found = [(controller, series) for controller in PAPER_CONTROLLERS
             if (series := data.series(controller, data.nominal)) is not None and not series.empty]
    if not found:
        return f"Test conditions: sensing {sensing}; no nominal time series to measure the track."
    controller, series = max(found, key=lambda pair: len(pair[1]))
    share = _large_turn_share(series)
    peak = ("nowhere (a straight road)" if np.all(np.isnan(share))
            else _when([float(series["t"].iloc[int(np.nanargmax(share))])]))
    curvature, speed = series["curvature_ref"], series["vx"]
    return (f"Test conditions (the nominal {data.names[controller]} run): path curvature {format_number(curvature.min())} to "
            f"{format_number(curvature.max())} 1/m (paper: -0.02 to 0.02), speed {format_number(speed.min())} to "
            f"{format_number(speed.max())} m/s (paper: 5 to 30), the largest reference lateral acceleration "
            f"{peak} (paper: the large turn around t = 25 s); sensing {sensing} (paper: yaw rate and lateral "
            f"error measured, sideslip and its rate estimated).")


def table_iii(data: _Scenario) -> Table:
    """Our numbers for the paper's qualitative Table III, per controller: nominal and worst max
    |e| under the Cf and m errors, the worst degradation ratio, the steering-smoothness KPIs."""
    perturbed = data.perturbed()
    rows = []
    for controller in PAPER_CONTROLLERS:
        if perturbed:
            worst = max(perturbed, key=lambda name: data.worst(controller, name, ERROR))
            worst_text = f"{data.text(controller, worst, ERROR)} ({data.label(worst)})"
            ratio = format_number(data.ratio(controller, worst))
        else:
            worst_text = ratio = "n/a"
        rows.append((data.names[controller], data.text(controller, data.nominal, ERROR), worst_text, ratio,
                     *(data.text(controller, data.nominal, kpi, format_number) for kpi in SMOOTHNESS)))
    header = ("controller", "nominal max |e|", "worst max |e| under Cf, m errors", "worst × nominal",
              *(f"{name} (nominal)" for name in SMOOTHNESS.values()))
    return Table(header, tuple(rows), (False,) + (True,) * (len(header) - 1))


def claims_markdown(results: CampaignResults, claims: list[ScenarioClaims]) -> str:
    """The section "The paper's claims, re-measured" (second-level heading)."""
    parts = ["## The paper's claims, re-measured\n",
             "Each claim of the paper's Section VI (Tagne et al. 2015), measured on this campaign. "
             f"Lateral-error bound {_cm(results.lateral_bound)} (kpi_settings.lateral_bound). A value is the "
             "worst over the seeds of its cell; a run that did not end ok counts as failed, beyond every bound.\n"]
    for measured in claims:
        column = "" if measured.pbc == "pbc_pi" else f", PBC-PI as {measured.pbc}"
        parts += [f"### Scenario {measured.scenario}{column}\n",
                  f"Runs: {measured.runs}. {measured.conditions}\n",
                  "".join(f"{number}. **{claim.topic}**: {claim.verdict}. Paper: {claim.paper} "
                          f"Ours: {claim.finding}\n" for number, claim in enumerate(measured.claims, 1)),
                  "Our numbers for the paper's Table III (which compares the three qualitatively):\n",
                  measured.table.markdown()]
    return "\n".join(parts)
