"""Adding a road: ``evaluate scenario new NAME`` (walkthrough in the README, "Add your own road").

The road comes as a SUMO network (used as given), as plain XML (nodes, edges, optionally
connections), as an OpenStreetMap extract or as an OpenDRIVE file; netconvert builds the
network from the last three. The ego route is a list of edges or the shortest route between
two edges. The new folder gets copies of the inputs, the network, ``scenario.yaml`` and the
check report (``check.md``, ``check.png``). Imports keep what :class:`ImportOptions` says
(road types, vehicle classes, a type file, extra netconvert options) and report the OSM road
types they dropped (:mod:`evaluator.scenario.road_types`); the ego's class must be allowed on
every lane of its route (:mod:`evaluator.scenario.permissions`).
"""

from __future__ import annotations

import re
import shutil
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import yaml

from evaluator.errors import EvaluatorError, ScenarioError
from evaluator.road.sumo_route import read_network, route_lanes, shortest_route
from evaluator.scenario.build import default_type_map, run_netconvert
from evaluator.scenario.permissions import EGO_VCLASS, check_lane_permissions
from evaluator.scenario.road_types import (DroppedType, check_vclasses, dropped_road_types, network_edge_types,
                                           osm_way_types, type_permissions)
from evaluator.scenario.check import CheckReport, check_scenario
from evaluator.scenario.check_report import write_check_report
from evaluator.scenario.scenario import SCENARIO_FILE, Scenario, Sources, load_scenario

OSM_OPTIONS = ("--remove-edges.isolated", "--junctions.join", "--tls.guess-signals", "--tls.discard-simple",
               "--tls.join", "--output.street-names")
"""netconvert options for OpenStreetMap imports (SUMO's recommended ones), before the filters
of :class:`ImportOptions`."""
OSM_KEEP_VCLASSES = ("passenger",)
"""Vehicle classes whose roads an OpenStreetMap import keeps by default (roads for cars)."""
CURVATURE_LIMITED_SPEED = {"type": "curvature_limited", "max_lateral_acceleration": 3.0, "min_speed": 5.0}
"""Default speed profile; ``max_speed`` is the highest lane speed limit on the route, at most 30 m/s."""
MAX_DEFAULT_SPEED = 30.0
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
NO_EDGES = re.compile(r"No edges loaded|has no edges")
"""netconvert's and the network reader's words for an import that kept nothing."""


@dataclass(frozen=True)
class RoadInput:
    """Where the road comes from: exactly one of ``net``, ``nodes`` + ``edges`` (with
    optional ``connections``), ``osm`` or ``opendrive``."""

    net: Path | None = None
    nodes: Path | None = None
    edges: Path | None = None
    connections: Path | None = None
    osm: Path | None = None
    opendrive: Path | None = None

    def kind(self) -> str:
        given = [kind for kind, present in (("net", self.net), ("plain", self.nodes or self.edges or self.connections),
                                             ("osm", self.osm), ("opendrive", self.opendrive)) if present]
        if len(given) != 1:
            raise ScenarioError("scenario new: give exactly one road: --net, --nodes and --edges, --osm or --opendrive")
        if given[0] == "plain" and not (self.nodes and self.edges):
            raise ScenarioError("scenario new: plain XML needs both --nodes and --edges (--connections is optional)")
        for path in (self.net, self.nodes, self.edges, self.connections, self.osm, self.opendrive):
            if path is not None and not Path(path).is_file():
                raise ScenarioError(f"scenario new: input file {path} not found")
        return given[0]


@dataclass(frozen=True)
class ImportOptions:
    """What netconvert keeps of an OSM or OpenDRIVE input: the edges allowing one of
    ``keep_vclasses`` (None: OSM keeps passenger roads unless ``keep_types`` is given,
    OpenDRIVE keeps all), only edges of ``keep_types`` if any; ``types`` a SUMO type file
    loaded after SUMO's own type map (also for plain XML); ``netconvert_options`` added last."""

    keep_vclasses: tuple[str, ...] | None = None
    keep_types: tuple[str, ...] = ()
    types: Path | None = None
    netconvert_options: tuple[str, ...] = ()

    def filters(self, kind: str) -> tuple[str, ...]:
        """The kept vehicle classes for ``kind`` (empty: no class filter)."""
        if self.keep_vclasses is not None:
            return check_vclasses(self.keep_vclasses, "scenario new: --keep-vclass")
        return OSM_KEEP_VCLASSES if kind == "osm" and not self.keep_types else ()

    def options(self, kind: str) -> tuple[str, ...]:
        """The netconvert options of an import of ``kind``."""
        if kind in ("net", "plain") and (self.keep_vclasses is not None or self.keep_types):
            raise ScenarioError("scenario new: --keep-vclass and --keep-types apply to --osm and --opendrive imports")
        if kind == "net" and (self.types or self.netconvert_options):
            raise ScenarioError("scenario new: --types and --netconvert-options need a road to build (not --net)")
        options = OSM_OPTIONS if kind == "osm" else ()
        if self.filters(kind):
            options += ("--keep-edges.by-vclass", ",".join(self.filters(kind)))
        if self.keep_types:
            options += ("--keep-edges.by-type", ",".join(self.keep_types))
        return options + tuple(self.netconvert_options)


@dataclass(frozen=True)
class EgoInput:
    """The ego route: ``route`` edges, or the shortest route ``from_edge`` -> ``to_edge``;
    start lane, start position [m], constant ``speed`` [m/s] (None: curvature-limited) and
    ``duration`` [s] (None: the run ends at the end of the route)."""

    route: tuple[str, ...] = ()
    from_edge: str | None = None
    to_edge: str | None = None
    start_lane: int = 0
    start_position: float = 0.0
    speed: float | None = None
    duration: float | None = None


def _copy_inputs(name: str, road: RoadInput, kind: str, folder: Path,
                 imports: ImportOptions) -> tuple[Sources | None, Path]:
    """Copy the road files into ``folder``; the sources to build from and the network path."""
    net_file = folder / f"{name}.net.xml"
    if kind == "net":
        shutil.copyfile(road.net, net_file)
        return None, net_file
    roles = {"plain": (("nodes", road.nodes, ".nod.xml"), ("edges", road.edges, ".edg.xml"),
                       ("connections", road.connections, ".con.xml")),
             "osm": (("osm", road.osm, ".osm"),),
             "opendrive": (("opendrive", road.opendrive, ".xodr"),)}[kind] + (("types", imports.types, ".typ.xml"),)
    files = []
    for role, source, suffix in roles:
        if source is not None:
            target = folder / f"{name}{suffix}"
            shutil.copyfile(source, target)
            files.append((role, target))
    return Sources(kind=kind, files=tuple(files), netconvert_options=imports.options(kind)), net_file


def _build(sources: Sources, folder: Path, net_file: Path, where: str, imports: ImportOptions) -> list[DroppedType]:
    """Run netconvert; for OSM, the road types it dropped, and a ScenarioError saying why
    when it kept no edge at all."""
    if sources.kind != "osm":
        run_netconvert(sources, folder, net_file, where)
        return []
    way_types = osm_way_types(dict(sources.files)["osm"])
    type_files = [default_type_map("osm"), *(path for role, path in sources.files if role == "types")]

    warnings: list[str] = []

    def dropped(kept: Counter) -> list[DroppedType]:
        return dropped_road_types(way_types, kept, type_permissions(type_files), imports.filters("osm"),
                                  imports.keep_types, warnings)

    try:
        run_netconvert(sources, folder, net_file, where, warnings)
        kept = network_edge_types(read_network(net_file))
    except ScenarioError as error:
        if NO_EDGES.search(str(error)) and dropped(Counter()):
            raise ScenarioError(f"{where}: 0 edges kept: " + "; ".join(map(str, dropped(Counter())))) from None
        raise
    return dropped(kept)


def _route_between(net, ego: EgoInput, where: str) -> tuple[str, ...]:
    """The shortest route for the ego's class, else the shortest one ignoring lane
    permissions (which the permission check then names)."""
    try:
        return shortest_route(net, ego.from_edge, ego.to_edge, where, EGO_VCLASS)
    except ScenarioError:
        return shortest_route(net, ego.from_edge, ego.to_edge, where, None)


def _speed_profile(net, lanes: tuple[str, ...], speed: float | None) -> dict:
    if speed is not None:
        if not speed > 0:
            raise ScenarioError(f"scenario new: --speed must be > 0 m/s, got {speed!r}")
        return {"type": "constant", "speed": float(speed)}
    limit = max(net.getLane(lane).getSpeed() for lane in lanes)
    top = round(min(limit, MAX_DEFAULT_SPEED), 1)
    return {**CURVATURE_LIMITED_SPEED, "max_speed": max(top, CURVATURE_LIMITED_SPEED["min_speed"])}


def _scenario_yaml(name: str, description: str, sources: Sources | None, traffic: list[str], route: tuple[str, ...],
                   ego: EgoInput, speed_profile: dict) -> dict:
    data = {"description": description, "network": f"{name}.net.xml"}
    if sources is not None:
        data["sources"] = {role: path.name for role, path in sources.files}
        if sources.netconvert_options:
            data["sources"]["netconvert_options"] = list(sources.netconvert_options)
    data["traffic"] = traffic
    data["ego"] = {"route": list(route), "start_lane": ego.start_lane, "start_position": float(ego.start_position)}
    data["end"] = {"route_end": True} if ego.duration is None else {"route_end": True, "duration": float(ego.duration)}
    data["speed_profile"] = speed_profile
    return data


def new_scenario(name: str, road: RoadInput, ego: EgoInput, *, root: Path, traffic: tuple[Path, ...] = (),
                 description: str | None = None,
                 imports: ImportOptions = ImportOptions()) -> tuple[Scenario, CheckReport, list[DroppedType]]:
    """Create ``root/name`` from ``road`` and ``ego``, build its network (keeping what
    ``imports`` says), write ``scenario.yaml`` and the check report; also return the road
    types an OSM import dropped. The folder is removed again if any step fails (an import
    that keeps no edge says which types it dropped and how to keep them)."""
    if not _NAME.fullmatch(name):
        raise ScenarioError(f"scenario new: name {name!r} is not allowed; letters, digits, '_' and '-' are")
    kind = road.kind()
    pair = ego.from_edge is not None or ego.to_edge is not None
    if bool(ego.route) == pair or (pair and not (ego.from_edge and ego.to_edge)):
        raise ScenarioError("scenario new: give the route as --route EDGE... or as --from EDGE --to EDGE")
    for path in (*traffic, *([imports.types] if imports.types else [])):
        if not Path(path).is_file():
            raise ScenarioError(f"scenario new: {'types' if path == imports.types else 'traffic'} file {path} not found")
    imports.options(kind)
    folder = Path(root) / name
    if folder.exists():
        raise ScenarioError(f"scenario new: {folder} already exists; choose another name or remove it")
    folder.mkdir(parents=True)
    try:
        sources, net_file = _copy_inputs(name, road, kind, folder, imports)
        where = f"scenario new {name}"
        dropped = _build(sources, folder, net_file, where, imports) if sources is not None else []
        net = read_network(net_file)
        route = ego.route or _route_between(net, ego, f"{where}: --from/--to")
        lanes = route_lanes(net, route, ego.start_lane, f"{where}: ego")
        check_lane_permissions(net, lanes, f"{where}: ego.route")
        copied = []
        for path in traffic:
            shutil.copyfile(path, folder / Path(path).name)
            copied.append(Path(path).name)
        source_name = Path(road.net or road.edges or road.osm or road.opendrive).name
        text = description or (f"Imported from {source_name} by `evaluate scenario new`: "
                               f"the ego drives from edge {route[0]} to edge {route[-1]}.")
        data = _scenario_yaml(name, text, sources, copied, route, ego, _speed_profile(net, lanes, ego.speed))
        (folder / SCENARIO_FILE).write_text(yaml.safe_dump(data, sort_keys=False, width=100), encoding="utf-8")
        scenario = load_scenario(folder / SCENARIO_FILE)
        report = check_scenario(scenario, compare_sources=False)
        write_check_report(scenario, report, folder)
    except EvaluatorError:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    except OSError as error:
        shutil.rmtree(folder, ignore_errors=True)
        raise ScenarioError(f"scenario new {name}: {error}") from None
    return scenario, report, dropped
