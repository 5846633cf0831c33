"""The Python API for notebooks and scripts: one co-simulated run, a campaign's results.

``simulate(scenario, controller=..., **options)`` takes the options of ``evaluate run`` by
the same names and returns a :class:`Simulation`; ``load_results(out_dir)`` reads a campaign's
output folder. Bad input raises :class:`evaluator.errors.EvaluatorError` (a ``ConfigError``
for most) with the one-line message the command line prints; nothing here exits the
interpreter. :func:`run_config` is the one translation of those options into a
:class:`evaluator.cosim.loop.RunConfig`, used by ``evaluate run`` too.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from evaluator import defaults
from evaluator.errors import ConfigError


@dataclass(frozen=True)
class Simulation:
    """One run: ``status`` (``ok``, ``diverged``, ``left_road``, ``collision``, ``desync``,
    ``timeout``, ``error``), ``message``, ``kpis`` (the ``kpis.csv`` names: the KPIs over the
    whole run, ``wall_time`` [s] and ``real_time_factor``), ``timeseries`` (one row per
    control step, the columns of the README's "Time-series columns"), ``sim_time`` [s] and
    the ``scenario`` and ``controller`` names."""

    scenario: str
    controller: str
    status: str
    message: str
    kpis: dict[str, float]
    timeseries: Any  # pandas.DataFrame
    sim_time: float

    def plot(self):
        """The tracking figure (path and reference, lateral error, yaw-rate error over time;
        the report's, cf. Tagne Fig. 9) as a matplotlib Figure."""
        import pandas as pd

        from evaluator.report.figures import ReferenceRuns, draw_tracking

        row = pd.Series({"controller": self.controller, "status": self.status})
        return draw_tracking(ReferenceRuns(self.scenario, "", ((row, self.timeseries),), ()))


def parse_speed_option(text: str):
    """``--speed``: a number is a constant speed [m/s]; anything else a YAML profile mapping."""
    import yaml

    from evaluator.speed import parse_speed_profile
    from evaluator.yamlfile import load_yaml

    try:
        value = load_yaml(text)
    except (yaml.YAMLError, ConfigError) as error:
        raise ConfigError(f"--speed: not a number or a YAML mapping: {' '.join(str(error).split())}") from None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = {"type": "constant", "speed": value}
    return parse_speed_profile(value, "--speed")


def run_config(scenario: str, controller: str, *, speed: Any = None, mu: float | None = None,
               seed: int = defaults.SEED, vehicle: str = defaults.VEHICLE, plant: str = defaults.PLANT,
               sensing: str = defaults.SENSING, duration: float | None = None, offset: float = 0.0,
               heading: float = 0.0, sumo_dt: float = defaults.SUMO_DT, control_dt: float = defaults.CONTROL_DT,
               plant_dt: float = defaults.PLANT_DT, traffic_aware: bool = False,
               gains: Mapping[str, float] | None = None, plugins: Sequence[str] = (),
               fcd_file: Path | None = None):
    """The :class:`~evaluator.cosim.loop.RunConfig` of ``evaluate run SCENARIO --controller
    CONTROLLER`` with these options (see :func:`simulate`); ConfigError on bad input."""
    from controllers.registry import load_plugins, make_gains
    from evaluator.cosim.loop import RunConfig
    from evaluator.scenario import load_scenario
    from evaluator.sensing.modes import SENSING_MODES
    from evaluator.speed import parse_speed_profile
    from evaluator.validation import require_friction
    from evaluator.vehicle.model_codes import PLANT_MODELS
    from evaluator.vehicle.params import vehicle_preset

    for name, value, allowed in (("plant", plant, sorted(PLANT_MODELS)), ("sensing", sensing, SENSING_MODES)):
        if value not in allowed:
            raise ConfigError(f"{name}: {value!r} is not allowed; allowed: {', '.join(allowed)}")
    loaded = load_scenario(scenario)
    truth = vehicle_preset(vehicle)
    if mu is not None:
        require_friction("evaluate run", **{"--mu": mu})
    load_plugins(list(plugins))
    gain_values = dict(gains or {})
    make_gains(controller, gain_values)  # an unknown controller or gain is reported before anything runs
    if speed is None or isinstance(speed, str):
        profile = parse_speed_option(speed) if speed else None
    elif isinstance(speed, (int, float)) and not isinstance(speed, bool):
        profile = parse_speed_profile({"type": "constant", "speed": speed}, "speed")
    else:
        profile = parse_speed_profile(speed, "speed")
    return RunConfig(
        scenario=loaded, controller=controller, vehicle=truth, gains=gain_values, plant=plant, mu=mu,
        speed=profile, traffic_aware=traffic_aware, sensing=sensing, seed=seed, duration=duration,
        initial_lateral_offset=offset, initial_heading_error=heading, sumo_dt=sumo_dt, control_dt=control_dt,
        plant_dt=plant_dt, fcd_file=fcd_file,
    )


def simulate(scenario: str, controller: str, **options: Any) -> Simulation:
    """Run ``controller`` on ``scenario`` once, co-simulated with SUMO.

    Options, named as the options of ``evaluate run``: ``speed`` (a number [m/s], a profile
    mapping or its YAML text), ``mu`` (uniform road friction), ``seed``, ``vehicle`` (preset),
    ``plant``, ``sensing`` (``ideal``, ``noisy``, ``estimated``), ``duration`` [s], ``offset``
    (initial lateral offset [m], left positive), ``heading`` (initial heading error [rad]),
    ``sumo_dt``, ``control_dt``, ``plant_dt`` [s], ``traffic_aware``, ``gains`` (a mapping of
    gain overrides) and ``plugins`` (module names or ``.py`` paths). An unknown option is a
    ConfigError listing the allowed ones.
    """
    import inspect

    from evaluator.cosim.loop import run_cosim
    from evaluator.kpi import compute_kpis, run_kpis

    allowed = [name for name in inspect.signature(run_config).parameters if name not in ("scenario", "controller",
                                                                                          "fcd_file")]
    unknown = [name for name in options if name not in allowed]
    if unknown:
        raise ConfigError(f"simulate: unknown option {unknown[0]!r}; allowed: {', '.join(allowed)}")
    config = run_config(scenario, controller, **options)
    result = run_cosim(config, raise_user_errors=True)
    kpis = {**compute_kpis(result.timeseries), **run_kpis(result.wall_time, result.sim_time)}
    return Simulation(config.scenario.name, controller, result.status, result.message, kpis, result.timeseries,
                      result.sim_time)


class _SeriesByRun(Mapping):
    """Run id -> time series (a DataFrame), read on first access by the results' reader."""

    def __init__(self, results) -> None:
        self._results = results
        self._ids = list(results.runs["run_id"])

    def __getitem__(self, run_id: str):
        if run_id not in self._ids:
            raise KeyError(run_id)
        series = self._results.timeseries(run_id)
        if series is None:
            raise KeyError(f"run {run_id} has no time series")
        return series

    def __iter__(self) -> Iterator[str]:
        return iter(self._ids)

    def __len__(self) -> int:
        return len(self._ids)


@dataclass(frozen=True)
class CampaignTables:
    """A campaign's results: ``kpis`` (the ``kpis.csv`` table, in the report's order) and
    ``timeseries`` (run id -> its time series, read when first used)."""

    kpis: Any  # pandas.DataFrame
    timeseries: Mapping[str, Any]


def load_results(out_dir: str | Path) -> CampaignTables:
    """The results in a campaign's output folder ``out_dir`` (an EvaluatorError when it holds
    no readable ``kpis.csv`` and ``manifest.json``)."""
    from evaluator.report.results import load_results as read

    results = read(Path(out_dir))
    return CampaignTables(results.runs, _SeriesByRun(results))
