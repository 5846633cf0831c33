"""``scenario.yaml``: the schema, the loader and the :class:`Scenario` it gives.

A scenario is a folder ``sumo_nets/<name>/`` holding a SUMO network, the sources it is built
from, background traffic and ``scenario.yaml``::

    description: One or more sentences on what the scenario tests.
    network: NAME.net.xml               # built by `evaluate scenario build NAME`
    sources:                            # optional: without it the network is used as given
      nodes: NAME.nod.xml               # plain XML: nodes and edges, optionally
      edges: NAME.edg.xml               #   connections, traffic_lights, types
      netconvert_options: [--junctions.internal-link-detail, "20"]   # optional
      # or `osm: FILE.osm` or `opendrive: FILE.xodr` instead of the plain-XML files
    traffic: [NAME.rou.xml]             # optional SUMO route files (vehicle types, vehicles, flows)
    ego:
      route: [edge1, edge2, ...]        # the ego's edges in driving order
      start_lane: 0                     # lane index on the first edge (0 = rightmost), default 0
      start_position: 10.0              # [m] of the centre of gravity along the first edge's lane, default 0
    end: {route_end: true, duration: 80.0}   # at least one: the end of the route, a time [s]
    speed_profile: {type: constant, speed: 20.0}   # see evaluator.speed
    friction:                           # optional; mu in (0, 1.5]
      default: 1.0
      zones:
        - {edge: edge2, mu: 0.2}        # a whole edge (every time the route passes it)
        - {from: 300.0, to: 420.0, mu: 0.1}   # an interval of route arc length [m]
                                        # lanes with a SUMO `friction` attribute keep it outside the zones
    lateral_offset: {points: [[s, d], ...]}   # optional offset [m] of the reference, left positive
    curvature_window: 10.0              # optional smoothing window [m] of the reference path
    sumo_options: [--lateral-resolution, "0.8"]   # optional extra SUMO arguments

Arc lengths in ``friction`` and ``lateral_offset`` are measured along the route's lanes from
the start of the first lane; the reference path's ``s`` equals them unless a lateral offset
lengthens or shortens the path (then friction zones are mapped onto the path's ``s``).
The file is validated against the JSON Schema of :func:`evaluator.scenario.schema.scenario_schema`
(unknown keys, types and bounds), then by the checks below; every error is a
:class:`ScenarioError` of one line naming the file and the key (``FILE: key.path: what is
wrong; allowed: ...``).
"""

from __future__ import annotations

import functools
import math
import os
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from evaluator.errors import ConfigError, ScenarioError
from evaluator.resources import catalogue_root
from evaluator.road.friction import friction_law
from evaluator.road.reference_path import LateralOffset, PolylinePath
from evaluator.road.sumo_route import RouteGeometry, read_network, route_geometry, route_reference_path
from evaluator.scenario.permissions import check_lane_permissions
from evaluator.scenario.schema import SOURCE_KINDS, scenario_schema
from evaluator.schemas import schema_violation
from evaluator.speed import SpeedProfile, parse_speed_profile
from evaluator.validation import MAX_FRICTION
from evaluator.yamlfile import load_yaml, yaml_problem

SCENARIO_FILE = "scenario.yaml"
RESERVED_SUMO_OPTIONS = ("-n", "--net-file", "-r", "--route-files", "--seed", "--step-length", "-c",
                         "--configuration-file")
"""SUMO options the evaluator sets itself."""

SCENARIOS_ENV = "LATEVAL_SCENARIOS"
"""Environment variable: folders of user scenarios (each like ``sumo_nets/``), separated by
``os.pathsep``, searched before the catalogue."""
USER_FOLDER = Path("sumo_nets")
"""The working directory's scenario folder (where ``evaluate scenario new`` writes)."""


def scenario_roots(search: Sequence[str | Path] = ()) -> tuple[Path, ...]:
    """The folders a scenario name is looked up in, first match first: ``search`` (a
    campaign's ``scenario_paths``), the folders of ``LATEVAL_SCENARIOS``, ``./sumo_nets`` of
    the working directory, the shipped catalogue; each once, missing ones left out."""
    roots = [Path(folder) for folder in search]
    for entry in os.environ.get(SCENARIOS_ENV, "").split(os.pathsep):
        if entry and not Path(entry).is_dir():
            raise ScenarioError(f"{SCENARIOS_ENV}: {entry} is not a folder; allowed: folders of scenario "
                                f"folders, separated by {os.pathsep!r}")
        roots += [Path(entry)] if entry else []
    unique: dict[Path, Path] = {}
    for root in (*roots, USER_FOLDER, catalogue_root()):
        if root.is_dir():
            unique.setdefault(root.resolve(), root)
    return tuple(unique.values())


def _names_in(root: Path) -> list[str]:
    if not root.is_dir():
        return []
    return sorted(folder.name for folder in root.iterdir() if (folder / SCENARIO_FILE).is_file())


def scenario_index(search: Sequence[str | Path] = ()) -> dict[str, Path]:
    """Scenario name -> its folder, over :func:`scenario_roots` (a name in an earlier root
    hides the same name in later ones), sorted by name."""
    index: dict[str, Path] = {}
    for root in scenario_roots(search):
        for name in _names_in(root):
            index.setdefault(name, root / name)
    return dict(sorted(index.items()))


def scenario_names(root: Path | None = None, search: Sequence[str | Path] = ()) -> list[str]:
    """Names (folder names) of the scenarios under ``root``, or, without it, of every
    scenario found on :func:`scenario_roots`, sorted."""
    return _names_in(Path(root)) if root is not None else list(scenario_index(search))


@dataclass(frozen=True)
class Sources:
    """What netconvert builds the network from: ``kind`` (plain, osm, opendrive), the
    ``files`` as (role, path) pairs and extra ``netconvert_options``."""

    kind: str
    files: tuple[tuple[str, Path], ...]
    netconvert_options: tuple[str, ...] = ()


@dataclass(frozen=True)
class FrictionZone:
    """Friction ``mu`` [-] on a whole ``edge`` or on route arc lengths [start, end) [m]."""

    mu: float
    edge: str | None = None
    start: float | None = None
    end: float | None = None


@dataclass(frozen=True)
class FrictionProfile:
    """Piecewise-constant friction over the reference path's ``s``: ``mu`` [-] on
    [starts[i], ends[i]) [m], ``default`` elsewhere."""

    default: float
    starts: tuple[float, ...] = ()
    ends: tuple[float, ...] = ()
    mu: tuple[float, ...] = ()

    @functools.cached_property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(starts, ends, mu)`` as float arrays (what :func:`friction_law` reads)."""
        return (np.array(self.starts, dtype=float), np.array(self.ends, dtype=float),
                np.array(self.mu, dtype=float))

    def friction_at(self, s: float) -> float:
        """Friction coefficient at arc length ``s`` [m] (:func:`friction_law`)."""
        return friction_law(*self.arrays, self.default, s)


@dataclass(frozen=True)
class EndCondition:
    """A run ends at the end of the route (``route_end``) or after ``duration`` [s],
    whichever comes first."""

    route_end: bool
    duration: float | None


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}{'' if number == 1 else 's'}"


@dataclass(frozen=True)
class TrafficSummary:
    """Background traffic: explicit ``vehicles`` (vehicles and trips), ``flows``, the number of
    vehicles the flows insert (``flow_vehicles``, None if a flow has no end) and the vehicle
    type ids."""

    vehicles: int
    flows: int
    flow_vehicles: int | None
    vehicle_types: tuple[str, ...]

    def __str__(self) -> str:
        if not self.vehicles and not self.flows:
            return "none"
        parts = [_count(self.vehicles, "vehicle")] if self.vehicles else []
        if self.flows:
            inserted = "open-ended" if self.flow_vehicles is None else _count(self.flow_vehicles, "vehicle")
            parts.append(f"{_count(self.flows, 'flow')} ({inserted})")
        return ", ".join(parts)


@dataclass(frozen=True)
class Scenario:
    """A loaded ``scenario.yaml`` (see the module docstring for the meaning of each field).

    ``speed_profile`` is the mapping of the file (read-only), parsed by :meth:`speed`. The
    network, route geometry, reference path and friction profile are computed when first
    asked for and kept.
    """

    name: str
    folder: Path
    file: Path
    description: str
    net_file: Path
    sources: Sources | None
    route_files: tuple[Path, ...]
    route: tuple[str, ...]
    start_lane: int
    start_position: float
    end: EndCondition
    speed_profile: Mapping[str, Any]
    friction_default: float = 1.0
    friction_zones: tuple[FrictionZone, ...] = ()
    lateral_offset: LateralOffset | None = None
    curvature_window: float | None = None
    sumo_options: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    def _cached(self, key: str, compute):
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    def network(self):
        """The network (``sumolib.net.Net`` with internal lanes)."""
        def read():
            try:
                return read_network(self.net_file)
            except ScenarioError as error:
                raise ScenarioError(f"{self.file}: network: {error}") from None
        return self._cached("network", read)

    def route_geometry(self) -> RouteGeometry:
        """The ego route's lanes and shapes; ScenarioError if the ego's class may not use one
        of the lanes (:func:`check_lane_permissions`)."""
        def build() -> RouteGeometry:
            geometry = route_geometry(self.network(), self.route, self.start_lane, f"{self.file}: ego")
            check_lane_permissions(self.network(), [lane.lane_id for lane in geometry.lanes], f"{self.file}: ego.route")
            return geometry
        return self._cached("geometry", build)

    def lane_path(self) -> PolylinePath:
        """The reference path along the centre of the ego route's lanes (no lateral offset)."""
        def build() -> PolylinePath:
            try:
                return route_reference_path(self.route_geometry(), curvature_window=self.curvature_window)
            except ConfigError as error:
                raise ScenarioError(f"{self.file}: {error}") from None
        return self._cached("lane_path", build)

    def reference_path(self) -> PolylinePath:
        """The reference path along the ego route (lateral offset applied)."""
        def build() -> PolylinePath:
            if self.lateral_offset is None:
                return self.lane_path()
            try:
                return self.lane_path().with_offset(self.lateral_offset)
            except ConfigError as error:
                raise ScenarioError(f"{self.file}: {error}") from None
        return self._cached("path", build)

    def start_s(self) -> float:
        """Reference-path arc length [m] of the ego's start."""
        geometry = self.route_geometry()
        first = geometry.lanes[0]
        if not 0.0 <= self.start_position < first.sumo_length:
            raise ScenarioError(f"{self.file}: ego.start_position: {self.start_position} m is outside the first lane "
                                f"{first.lane_id!r} (0 to {first.sumo_length:.2f} m)")
        return float(self.reference_path().s_at_route_s(geometry.route_s_of_start(self.start_position)))

    def speed(self) -> SpeedProfile:
        """The default speed profile."""
        return _parse_speed(self.speed_profile, self.file)

    def friction_profile(self) -> FrictionProfile:
        """The friction zones on the reference path's ``s``."""
        return self._cached("friction", self._resolve_friction)

    def friction_at(self, s: float) -> float:
        """Friction coefficient at reference-path arc length ``s`` [m]."""
        return self.friction_profile().friction_at(s)

    def traffic(self) -> TrafficSummary:
        """A summary of the background traffic."""
        return self._cached("traffic", lambda: summarise_traffic(self.route_files))

    def _resolve_friction(self) -> FrictionProfile:
        geometry = self.route_geometry()
        path = self.reference_path()
        intervals = []
        for i, zone in enumerate(self.friction_zones):
            where = f"{self.file}: friction.zones[{i}]"
            if zone.edge is not None:
                spans = geometry.edge_intervals(zone.edge)
                if not spans:
                    raise ScenarioError(f"{where}.edge: {zone.edge!r} is not on the ego route; "
                                        f"route edges: {', '.join(self.route)}")
            else:
                if zone.start >= geometry.length:
                    raise ScenarioError(f"{where}.from: {zone.start} m is beyond the end of the route "
                                        f"({geometry.length:.1f} m)")
                spans = ((zone.start, zone.end),)
            for start, end in spans:
                intervals.append((float(path.s_at_route_s(start)), float(path.s_at_route_s(end)), zone.mu, i))
        intervals.sort()
        for (_, end_a, _, a), (start_b, _, _, b) in zip(intervals, intervals[1:]):
            if start_b < end_a:
                raise ScenarioError(f"{self.file}: friction.zones[{a}] and friction.zones[{b}] overlap; "
                                    f"zones must not overlap")
        zones = [(start, end, mu) for start, end, mu, _ in intervals]
        lanes = [(float(path.s_at_route_s(lane.start)), float(path.s_at_route_s(lane.start + lane.length)), mu)
                 for lane in geometry.lanes
                 if (mu := self._lane_frictions().get(lane.lane_id)) is not None]
        merged = sorted(zones + [piece for lane in lanes for piece in _outside(lane, zones)])
        return FrictionProfile(default=self.friction_default, starts=tuple(z[0] for z in merged),
                               ends=tuple(z[1] for z in merged), mu=tuple(z[2] for z in merged))

    def _lane_frictions(self) -> dict[str, float]:
        """SUMO ``friction`` attributes of the network's lanes (those that have one) [-]."""
        def read() -> dict[str, float]:
            frictions = {}
            for lane in ElementTree.parse(self.net_file).getroot().iter("lane"):
                if "friction" in lane.attrib:
                    value = float(lane.get("friction"))
                    if not 0.0 < value <= MAX_FRICTION:
                        raise ScenarioError(f"{self.net_file}: lane {lane.get('id')!r} has friction {value}; "
                                            f"allowed: (0, {MAX_FRICTION}]")
                    frictions[lane.get("id")] = value
            return frictions
        return self._cached("lane_frictions", read)


def _outside(piece: tuple[float, float, float], zones: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """The parts of ``piece`` (start, end, mu) not covered by the sorted, disjoint ``zones``:
    the scenario's own friction zones take precedence over the network's lane frictions."""
    start, end, mu = piece
    parts = []
    for zone_start, zone_end, _ in zones:
        if zone_end <= start or zone_start >= end:
            continue
        if zone_start > start:
            parts.append((start, zone_start, mu))
        start = max(start, zone_end)
    if start < end:
        parts.append((start, end, mu))
    return parts


def _parse_speed(spec: Mapping[str, Any], file: Path) -> SpeedProfile:
    try:
        return parse_speed_profile(spec, f"{file}: speed_profile")
    except ConfigError as error:
        raise ScenarioError(str(error)) from None


def summarise_traffic(route_files: Sequence[Path]) -> TrafficSummary:
    """Count the vehicles, trips, flows and vehicle types in SUMO route files."""
    vehicles = flows = 0
    flow_vehicles: int | None = 0
    types: list[str] = []
    for route_file in route_files:
        try:
            root = ElementTree.parse(route_file).getroot()
        except (ElementTree.ParseError, OSError) as error:
            raise ScenarioError(f"{route_file}: not a readable SUMO route file: {error}") from None
        for element in root.iter():
            if element.tag in ("vehicle", "trip"):
                vehicles += 1
            elif element.tag == "flow":
                flows += 1
                count = _flow_count(element, route_file)
                flow_vehicles = None if count is None or flow_vehicles is None else flow_vehicles + count
            elif element.tag == "vType":
                types.append(element.get("id", ""))
    return TrafficSummary(vehicles=vehicles, flows=flows, flow_vehicles=flow_vehicles, vehicle_types=tuple(types))


def _flow_count(flow: ElementTree.Element, route_file: Path) -> int | None:
    """Vehicles a ``<flow>`` inserts (None without an end)."""
    try:
        if flow.get("number") is not None:
            return int(flow.get("number"))
        if flow.get("end") is None:
            return None
        span = float(flow.get("end")) - float(flow.get("begin", "0"))
        if flow.get("period") is not None:
            return int(span / float(flow.get("period").removeprefix("exp(").removesuffix(")")))
        if flow.get("vehsPerHour") is not None:
            return round(span * float(flow.get("vehsPerHour")) / 3600.0)
        if flow.get("probability") is not None:
            return round(span * float(flow.get("probability")))
    except ValueError as error:
        raise ScenarioError(f"{route_file}: flow {flow.get('id')!r}: {error}") from None
    return None


# ---------------------------------------------------------------------------------------- loading


def _freeze(value: Any) -> Any:
    """Read-only copy of YAML data: mappings become mapping proxies, lists tuples."""
    if isinstance(value, dict):
        return MappingProxyType({key: _freeze(item) for key, item in value.items()})
    if isinstance(value, list):
        return tuple(_freeze(item) for item in value)
    return value


def _finite(value: Any, where: str, allowed: str) -> float:
    """``value`` (schema-valid: a number) as a float; infinities are not allowed."""
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: {value!r} is not allowed; allowed: {allowed}")
    return float(value)


def _existing_file(folder: Path, name: str, where: str) -> Path:
    path = folder / name
    if not path.is_file():
        raise ScenarioError(f"{where}: file {path} not found")
    return path


def _parse_sources(spec: Mapping[str, Any], folder: Path, where: str) -> Sources:
    kinds = [kind for kind, (required, _) in SOURCE_KINDS.items() if required & set(spec)]
    if len(kinds) != 1:
        raise ScenarioError(f"{where}: give exactly one kind of source: nodes + edges (plain XML), osm or opendrive")
    required, optional = SOURCE_KINDS[kinds[0]]
    for key in spec:
        if key not in required | optional | {"netconvert_options"}:
            raise ScenarioError(f"{where}.{key}: unknown key for {kinds[0]} sources; allowed: "
                                f"{', '.join(sorted(required | optional | {'netconvert_options'}))}")
    for key in sorted(required - set(spec)):
        raise ScenarioError(f"{where}: missing key {key!r}")
    files = tuple((role, _existing_file(folder, spec[role], f"{where}.{role}"))
                  for role in sorted(required | optional) if role in spec)
    options = tuple(str(option) for option in spec.get("netconvert_options", ()))
    return Sources(kind=kinds[0], files=files, netconvert_options=options)


def _parse_friction(spec: Mapping[str, Any], where: str) -> tuple[float, tuple[FrictionZone, ...]]:
    zones = []
    for i, zone in enumerate(spec.get("zones", ())):
        here = f"{where}.zones[{i}]"
        if "edge" in zone:
            if "from" in zone or "to" in zone:
                raise ScenarioError(f"{here}: give either 'edge' or 'from' and 'to', not both")
            zones.append(FrictionZone(mu=float(zone["mu"]), edge=zone["edge"]))
        else:
            if "from" not in zone or "to" not in zone:
                raise ScenarioError(f"{here}: needs 'edge' or both 'from' and 'to' [m]")
            start = _finite(zone["from"], f"{here}.from", "a route arc length >= 0 m")
            end = _finite(zone["to"], f"{here}.to", f"an arc length > {start} m")
            if not end > start:
                raise ScenarioError(f"{here}.to: {zone['to']!r} is not allowed; allowed: an arc length > {start} m")
            zones.append(FrictionZone(mu=float(zone["mu"]), start=start, end=end))
    return float(spec.get("default", 1.0)), tuple(zones)


def _parse_end(spec: Mapping[str, Any], where: str) -> EndCondition:
    route_end = spec.get("route_end", False)
    duration = _finite(spec["duration"], f"{where}.duration", "a time > 0 s") if "duration" in spec else None
    if not route_end and duration is None:
        raise ScenarioError(f"{where}: give route_end: true, a duration [s] or both")
    return EndCondition(route_end=route_end, duration=duration)


def _parse_lateral_offset(spec: Mapping[str, Any], where: str) -> LateralOffset:
    points = tuple((_finite(s, f"{where}.points[{i}]", "a finite number"),
                    _finite(d, f"{where}.points[{i}]", "a finite number")) for i, (s, d) in enumerate(spec["points"]))
    try:
        return LateralOffset(points=points)
    except ConfigError as error:
        raise ScenarioError(f"{where}: {error}") from None


def _parse_sumo_options(spec: Sequence[Any], where: str) -> tuple[str, ...]:
    options = tuple(str(option) for option in spec)
    for option in options:
        if option.split("=")[0] in RESERVED_SUMO_OPTIONS:
            raise ScenarioError(f"{where}: {option!r} is set by the evaluator; options not allowed here: "
                                f"{', '.join(RESERVED_SUMO_OPTIONS)}")
    return options


def _scenario_file(name_or_path: str | Path, root: Path | None, search: Sequence[str | Path]) -> Path:
    candidate = Path(name_or_path)
    if candidate.is_file():
        return candidate
    if (candidate / SCENARIO_FILE).is_file():
        return candidate / SCENARIO_FILE
    if isinstance(name_or_path, str) and "/" not in name_or_path:
        folder = Path(root) / name_or_path if root is not None else scenario_index(search).get(name_or_path)
        if folder is not None and (folder / SCENARIO_FILE).is_file():
            return folder / SCENARIO_FILE
    where = str(root) if root is not None else ", ".join(str(r) for r in scenario_roots(search))
    known = ", ".join(scenario_names(root, search)) or "none"
    raise ScenarioError(f"unknown scenario {str(name_or_path)!r}: no {SCENARIO_FILE} there; scenarios in {where}: {known}")


def load_scenario(name_or_path: str | Path, root: Path | None = None, search: Sequence[str | Path] = ()) -> Scenario:
    """Load a scenario by name (a folder under ``root``, or without it the first found on
    :func:`scenario_roots` of ``search``), by folder or by the path of its ``scenario.yaml``."""
    file = _scenario_file(name_or_path, root, search).resolve()
    folder = file.parent
    try:
        data = load_yaml(file.read_text(encoding="utf-8"))
    except yaml.YAMLError as error:
        raise ScenarioError(f"{file}: {yaml_problem(error)}") from None
    except ConfigError as error:
        raise ScenarioError(f"{file}: {error}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{file}: cannot be read: {error}") from None
    schema_violation(data, scenario_schema(), file, "scenario keys", ScenarioError)
    where = str(file)
    spec, ego = data, data["ego"]
    route = tuple(str(edge) for edge in ego["route"])
    start_lane = ego.get("start_lane", 0)
    start_position = _finite(ego.get("start_position", 0.0), f"{where}: ego.start_position", "a position >= 0 m")
    friction_default, zones = _parse_friction(spec["friction"], f"{where}: friction") if "friction" in spec else (1.0, ())
    curvature_window = float(spec["curvature_window"]) if "curvature_window" in spec else None
    traffic = spec.get("traffic", [])
    speed_profile = _freeze(spec["speed_profile"])
    _parse_speed(speed_profile, file)
    return Scenario(
        name=folder.name, folder=folder, file=file,
        description=" ".join(spec["description"].split()),
        net_file=folder / spec["network"],
        sources=_parse_sources(spec["sources"], folder, f"{where}: sources") if "sources" in spec else None,
        route_files=tuple(_existing_file(folder, f, f"{where}: traffic[{i}]") for i, f in enumerate(traffic)),
        route=route, start_lane=start_lane, start_position=start_position,
        end=_parse_end(spec["end"], f"{where}: end"), speed_profile=speed_profile,
        friction_default=friction_default, friction_zones=zones,
        lateral_offset=_parse_lateral_offset(spec["lateral_offset"], f"{where}: lateral_offset")
        if "lateral_offset" in spec else None,
        curvature_window=curvature_window,
        sumo_options=_parse_sumo_options(spec.get("sumo_options", []), f"{where}: sumo_options"),
    )
