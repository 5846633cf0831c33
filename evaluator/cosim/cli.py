"""``evaluate run`` (one co-simulated run) and ``evaluate replay`` (its SUMO recording)."""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import os
import shlex
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

from evaluator import defaults
from evaluator.errors import ConfigError, EvaluatorError
from evaluator.status import Status
from evaluator.sensing.modes import SENSING_MODES
from evaluator.vehicle.model_codes import PLANT_MODELS

FCD_FILE = "fcd.xml"
VTYPES_FILE = "vtypes.add.xml"
RUN_RECORD = "run.json"


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="one co-simulated run of a scenario with a controller")
    run.add_argument("scenario", help="scenario name (sumo_nets/<name>) or folder")
    run.add_argument("--controller", required=True, help="registered controller name")
    run.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                     help="import a module that registers controllers (repeatable)")
    run.add_argument("--gain", action="append", default=[], metavar="NAME=VALUE",
                     help="override a gain of the controller, e.g. kP=0.34 (repeatable; `evaluate controllers` lists them)")
    run.add_argument("--speed", help="speed profile: a number [m/s] or a YAML mapping, e.g. '{type: constant, speed: 20}'")
    run.add_argument("--mu", type=float, help="uniform road friction, overriding the scenario's")
    run.add_argument("--seed", type=int, default=defaults.SEED)
    run.add_argument("--vehicle", default=defaults.VEHICLE, help="vehicle preset (default %(default)s)")
    run.add_argument("--plant", default=defaults.PLANT, choices=sorted(PLANT_MODELS))
    run.add_argument("--sensing", default=defaults.SENSING, choices=SENSING_MODES)
    run.add_argument("--duration", type=float, help="[s] (default: the scenario's)")
    run.add_argument("--offset", type=float, default=0.0, help="initial lateral offset [m], left positive")
    run.add_argument("--heading", type=float, default=0.0, help="initial heading error [rad]")
    run.add_argument("--sumo-dt", type=float, default=defaults.SUMO_DT, help="SUMO step [s] (default %(default)s)")
    run.add_argument("--control-dt", type=float, default=defaults.CONTROL_DT,
                     help="controller step [s] (default %(default)s)")
    run.add_argument("--plant-dt", type=float, default=defaults.PLANT_DT, help="plant step [s] (default %(default)s)")
    run.add_argument("--traffic-aware", action="store_true", help="also keep a safe gap to the SUMO leader (IDM)")
    run.add_argument("--fcd", action="store_true", help="record SUMO FCD output (10 Hz) for `evaluate replay`")
    run.add_argument("--out", type=Path, help="output folder (default results/run_<scenario>_<controller>_<seed>)")
    run.add_argument("--debug", action="store_true", help="print the full traceback of a run that ends in error")
    run.set_defaults(handler=run_command)
    replay = subparsers.add_parser("replay", help="replay a run's SUMO recording in sumo-gui")
    replay.add_argument("run_dir", type=Path)
    replay.set_defaults(handler=replay_command)


def run_command(args: argparse.Namespace) -> int:
    # Imported here so that `evaluate --help` needs neither numpy, numba nor pandas.
    from evaluator.api import run_config
    from evaluator.cosim.loop import run_cosim
    from evaluator.files import strict_json, write_atomic
    from evaluator.kpi import compute_kpis, run_kpis
    from evaluator.trajectory import TIMESERIES_SUFFIX, write_timeseries

    # The objects of the modules imported by now are never garbage: kept out of the collector,
    # the full collection that the run's set-up triggers costs 11 ms instead of 54-85 ms.
    gc.freeze()
    gains = parse_gains(args.gain)
    if gains:
        _check_gains(args.controller, gains, args.plugin)
    config = run_config(args.scenario, args.controller, gains=gains, speed=args.speed, mu=args.mu, seed=args.seed,
                        vehicle=args.vehicle, plant=args.plant, sensing=args.sensing, duration=args.duration,
                        offset=args.offset, heading=args.heading, sumo_dt=args.sumo_dt, control_dt=args.control_dt,
                        plant_dt=args.plant_dt, traffic_aware=args.traffic_aware, plugins=args.plugin)
    scenario, vehicle = config.scenario, config.vehicle
    out = args.out or Path("results") / f"run_{scenario.name}_{args.controller}_{args.seed}"
    if args.fcd:
        config = dataclasses.replace(config, fcd_file=(out / FCD_FILE).resolve())
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        result = run_cosim(config, raise_user_errors=True)
    except EvaluatorError:
        if created and not any(out.iterdir()):
            out.rmdir()
        raise
    write_timeseries(result.timeseries, out / f"timeseries{TIMESERIES_SUFFIX}")
    kpis = {**compute_kpis(result.timeseries), **run_kpis(result.wall_time, result.sim_time)}
    record = {"scenario": scenario.name, "net_file": str(Path(scenario.net_file).resolve()),
              "route_files": [str(Path(f).resolve()) for f in scenario.route_files],
              "controller": args.controller, "gains": gains, "seed": args.seed, "status": result.status,
              "message": result.message, "sim_time": result.sim_time, "kpis": kpis}
    write_atomic(out / RUN_RECORD, strict_json(record))
    if args.fcd:
        _write_vtypes(scenario.route_files, vehicle, out / VTYPES_FILE)
    print(f"{scenario.name} {args.controller} seed {args.seed}: {result.status} ({result.message}); "
          f"max |e| {kpis['max_abs_lateral_error']:.3f} m, RMS e {kpis['rms_lateral_error']:.3f} m, "
          f"max |steer| {kpis['max_abs_steer']:.3f} rad, {result.sim_time:.1f} s simulated at "
          f"{kpis['real_time_factor']:.0f}x real time -> {out}")
    if args.debug and result.traceback:
        print(result.traceback, file=sys.stderr, end="")
    return 1 if result.status == Status.ERROR else 0


def parse_gains(items: list[str]) -> dict[str, float]:
    """``--gain NAME=VALUE`` options to gain overrides; the names and values are checked against
    the controller's gains class by ``run_config`` (as a campaign variant's ``gains``)."""
    gains: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(f"--gain: {item!r} is not NAME=VALUE; allowed: a gain name and a number, e.g. kP=0.34")
        if name in gains:
            raise ConfigError(f"--gain {name}: given twice; allowed: each gain once")
        try:
            gains[name] = float(text)
        except ValueError:
            raise ConfigError(f"--gain {name}: {text.strip()!r} is not allowed; allowed: a number") from None
    return gains


def _check_gains(controller: str, gains: dict[str, float], plugins: list[str]) -> None:
    """The gain overrides against the controller's gains class, with the message a campaign
    variant's ``gains`` gets, after ``--gain: `` (an unknown controller is left to ``run_config``)."""
    from controllers.registry import controller_names, load_plugins, make_gains

    load_plugins(plugins)
    if controller not in controller_names():
        return
    try:
        make_gains(controller, gains)
    except ConfigError as error:
        raise ConfigError(f"--gain: {error}") from None


def _write_vtypes(route_files, vehicle, path: Path) -> None:
    """The vehicle types of the traffic and of the ego, which sumo-gui needs to replay FCD."""
    root = ElementTree.Element("additional")
    for route_file in route_files:
        for vtype in ElementTree.parse(route_file).getroot().iter("vType"):
            root.append(vtype)
    ElementTree.SubElement(root, "vType", id="ego_type", length=str(vehicle.length),
                           width=str(vehicle.width), color="255,0,0")
    ElementTree.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def replay_command(args: argparse.Namespace) -> int:
    record_file = args.run_dir / RUN_RECORD
    fcd = args.run_dir / FCD_FILE
    if not record_file.is_file() or not fcd.is_file():
        raise ConfigError(f"{args.run_dir}: no {RUN_RECORD} and {FCD_FILE}; record one with `evaluate run ... --fcd`")
    record = json.loads(record_file.read_text())
    gui = shutil.which("sumo-gui") or str(Path(sys.executable).parent / "sumo-gui")
    command = [gui, "-n", record["net_file"], "-a", str((args.run_dir / VTYPES_FILE).resolve()),
               "--device.fcd-replay.files", str(fcd.resolve())]
    if not os.environ.get("DISPLAY"):
        print("no display available; replay with:\n" + shlex.join(command))
        return 0
    return subprocess.call(command)
