"""Quality checks of a scenario (``evaluate scenario check NAME``).

What is checked, and when it is an error (the check fails) or a warning:

- the route: known, connected edges and a start lane and position on the first edge (an
  error here is a :class:`ScenarioError`: there is no path to check);
- the network is what the sources build (error otherwise: rebuild it);
- the joins between consecutive lanes: the gap between one shape's end and the next one's
  start and the heading kink there (warning above 0.05 m or 5 degrees, error above 0.5 m or
  20 degrees);
- the curvature noise estimate of the reference path (warning above 1e-4 1/m);
- the reference path against the lane points (:mod:`evaluator.road.fidelity`): how far it
  lies from the lane polyline and the lane points from it (warning when a lane point is more
  than POINT_TOLERANCE away), and every corner's radius against a circle fitted to the lane
  points around its apex (warning when the path's radius is more than CORNER_TOLERANCE above
  the fit: the smoothing flattened the corner); each corner's advised speed
  ``sqrt(a_lim / kappa)`` uses the larger of the two curvatures (warning when the profile is
  faster there);
- the speed profile against a lateral-acceleration limit ``a_lim(s) = min(a_max,
  friction_utilisation mu(s) g)``: the profile's speed along ``s`` (as the speed follower
  drives it, without traffic) must stay below ``sqrt(a_lim / |curvature|)`` (error);
- a run that ends by duration must not reach the end of the route first unless the scenario
  also ends at the route end (error);
- the shape points of the route's edges: libsumo's ``moveToXY``, which places the ego in
  SUMO every SUMO step, matches its position against every lane point of the ego's current
  edge (:func:`move_cost`); the report gives the costliest edge and its estimated cost, and
  warns above MOVE_COST_WARNING when the traffic is light (at most LIGHT_TRAFFIC vehicles):
  split the edge (docs/SUMO.md). With heavy traffic splitting made SUMO's own step dearer
  than it saved (highway_curves: the run 204 -> 233 ms per 60 s), so no warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evaluator.errors import ConfigError
from evaluator.road.fidelity import Corner, PolylineDistance, corners, polyline_distance
from evaluator.road.reference_path import CORNER_TOLERANCE, MIN_CURVATURE_WINDOW, POINT_TOLERANCE
from evaluator.vehicle.params import GRAVITY
from evaluator.scenario.build import network_matches_sources
from evaluator.scenario.scenario import Scenario

"""[m/s^2]"""
MAX_LATERAL_ACCELERATION = 4.0
"""Default a_max [m/s^2], about 0.4 g: comfortable and well inside dry-road grip."""
FRICTION_UTILISATION = 0.8
"""Default share of the friction limit mu g a profile may use."""
NOISE_WARNING = 1e-4
"""Curvature noise [1/m] above which the check warns."""
GAP_WARNING, GAP_ERROR = 0.05, 0.5
"""Gaps between consecutive lane shapes [m]."""
KINK_WARNING, KINK_ERROR = math.radians(5.0), math.radians(20.0)
"""Heading kinks between consecutive lane shapes [rad]."""
GRID_STEP = 0.5
"""Arc-length step of the speed check [m]."""
MOVE_COST_BASE, MOVE_COST_PER_POINT, MOVE_COST_PER_LANE_POINT = 3.0, 0.04, 0.1
"""``moveToXY`` with ``keepRoute`` 3 costs about MOVE_COST_BASE [us a call], MOVE_COST_PER_POINT
[us] per shape point of all lanes of the ego's current edge and MOVE_COST_PER_LANE_POINT [us]
per shape point of the ego's lane (a fit within 2.3 us over the edges of the unsplit
paper_circuit, one lane of 35-176 points, and highway_curves, three lanes of 56-197 points,
the ego alone; docs/SUMO.md)."""
MOVE_COST_WARNING = 15.0
"""Estimated ``moveToXY`` cost [us a call] on one route edge above which the check warns
(0.15 ms per simulated second at the 0.1 s SUMO step, a seventh of an ego-only run)."""
LIGHT_TRAFFIC = 10
"""At most this many background vehicles: splitting pays. Each extra edge made SUMO's step
0.16 us dearer with icy_patch's 3 vehicles and 8 us with highway_curves' 100 (docs/SUMO.md)."""
SPLIT_POINTS = 20
"""Shape points per edge the check advises (paper_circuit and icy_patch are split so)."""


@dataclass(frozen=True)
class Finding:
    """One result of a check: ``level`` "error" or "warning", the ``check`` it comes from."""

    level: str
    check: str
    message: str


@dataclass(frozen=True, eq=False)
class SpeedCheck:
    """The speed check along ``s`` [m]: profile ``speed`` [m/s], ``curvature`` [1/m],
    ``lateral_acceleration`` v^2 |curvature| [m/s^2], its ``limit`` a_lim [m/s^2], the
    ``allowed_speed`` sqrt(a_lim / |curvature|) [m/s] (inf on straights), the friction ``mu``
    and the ``time`` [s] at which the follower passes each ``s``."""

    s: np.ndarray
    speed: np.ndarray
    curvature: np.ndarray
    lateral_acceleration: np.ndarray
    limit: np.ndarray
    allowed_speed: np.ndarray
    mu: np.ndarray
    time: np.ndarray


@dataclass(frozen=True)
class CheckReport:
    """What ``evaluate scenario check`` measured. Lengths [m], curvature [1/m], angles [rad],
    accelerations [m/s^2], times [s]; ``network_matches_sources`` is None when not compared
    (no sources, or ``compare_sources=False``); ``costliest_edge`` is the route edge where
    placing the ego costs most (``costliest_edge_points`` shape points on
    ``costliest_edge_lanes`` lanes, ``move_cost`` [us] by :func:`move_cost`); ``corner_speeds`` holds, per corner, the
    advised speed and the profile's speed at the apex [m/s] (nan beyond the run)."""

    scenario: str
    file: Path
    length: float
    lanes: int
    internal_lanes: int
    curvature_min: float
    curvature_max: float
    curvature_window: float
    curvature_noise: float
    largest_gap: float
    largest_kink: float
    max_lateral_acceleration: float
    max_lateral_acceleration_at: float
    lateral_acceleration_limit: float
    speed_min: float
    speed_max: float
    start_s: float
    end_s: float
    expected_duration: float
    traffic: str
    network_matches_sources: bool | None
    costliest_edge: str
    costliest_edge_points: int
    costliest_edge_lanes: int
    move_cost: float
    polyline: PolylineDistance
    corners: tuple[Corner, ...]
    corner_speeds: tuple[tuple[float, float], ...]
    findings: tuple[Finding, ...]
    speed: SpeedCheck = field(repr=False, compare=False)

    @property
    def passed(self) -> bool:
        """True without errors (warnings allowed)."""
        return not any(f.level == "error" for f in self.findings)

    def to_markdown(self, figure: str | None = None) -> str:
        """The report as Markdown; ``figure`` names a PNG to show."""
        match = {None: "not compared", True: "yes", False: "NO"}[self.network_matches_sources]
        rows = [
            ("route length", f"{self.length:.1f} m ({self.lanes} lanes, {self.internal_lanes} of them junction-internal)"),
            ("curvature", f"{self.curvature_min:+.5f} to {self.curvature_max:+.5f} 1/m "
                          f"(window {self.curvature_window:.1f} m, noise estimate {self.curvature_noise:.1e} 1/m)"),
            ("lane joins", f"largest gap {self.largest_gap:.3f} m, largest kink {math.degrees(self.largest_kink):.2f} deg"),
            ("reference vs lane polyline", f"path up to {self.polyline.path_max:.3f} m from the polyline (s = "
                                           f"{self.polyline.path_at:.1f} m); lane points up to "
                                           f"{self.polyline.points_max:.3f} m from the path (s = "
                                           f"{self.polyline.points_at:.1f} m)"),
            ("speed", f"{self.speed_min:.1f} to {self.speed_max:.1f} m/s"),
            ("lateral acceleration", f"max {self.max_lateral_acceleration:.2f} m/s^2 at s = "
                                     f"{self.max_lateral_acceleration_at:.1f} m "
                                     f"(limit {self.lateral_acceleration_limit:.2f} m/s^2 and friction)"),
            ("run", f"s = {self.start_s:.1f} to {self.end_s:.1f} m in {self.expected_duration:.1f} s (without traffic)"),
            ("traffic", self.traffic),
            ("network matches sources", match),
            ("costliest route edge", f"{self.costliest_edge}: {self.costliest_edge_points} shape points on "
                                     f"{self.costliest_edge_lanes} lane{'s' if self.costliest_edge_lanes > 1 else ''}, "
                                     f"placing the ego there (moveToXY) about {self.move_cost:.0f} us a SUMO step"),
        ]
        lines = [f"# Scenario check: {self.scenario}", "", f"Result: **{'passed' if self.passed else 'FAILED'}**",
                 "", "| quantity | value |", "| --- | --- |"]
        lines += [f"| {name} | {value} |" for name, value in rows]
        if self.corners:
            lines += ["", "## Corners", "",
                      "Radius of the reference path at the apex and of a circle fitted to the lane points there; the "
                      "advised speed uses the smaller radius.", "",
                      "| s [m] | turn | radius [m] | circle fit [m] | path vs fit | advised speed [m/s] | profile [m/s] |",
                      "| --- | --- | --- | --- | --- | --- | --- |"]
            for corner, (advised, profile) in zip(self.corners, self.corner_speeds):
                share = corner.radius / corner.fit_radius - 1.0 if math.isfinite(corner.fit_radius) else math.nan
                lines.append(f"| {corner.start:.0f}-{corner.end:.0f} (apex {corner.apex:.0f}) | "
                             f"{'left' if corner.direction > 0 else 'right'} | {corner.radius:.1f} | "
                             f"{corner.fit_radius:.1f} | {share:+.1%} | {advised:.1f} | {profile:.1f} |")
        lines += ["", "## Findings", ""]
        lines += [f"- {f.level}: {f.check}: {f.message}" for f in self.findings] or ["- none"]
        if figure:
            lines += ["", f"![path, curvature and speed]({figure})"]
        return "\n".join(lines) + "\n"


def _speed_check(scenario: Scenario, max_lateral_acceleration: float, friction_utilisation: float,
                 findings: list[Finding]) -> SpeedCheck:
    path = scenario.reference_path()
    start = scenario.start_s()
    s = np.arange(start, path.length, GRID_STEP)
    try:
        speed = scenario.speed().speed_along(s, path)
    except ConfigError as error:
        findings.append(Finding("error", "speed profile", str(error)))
        speed = np.full_like(s, np.nan)
    step_time = 2.0 * np.diff(s) / (speed[1:] + speed[:-1])
    time = np.concatenate(([0.0], np.cumsum(step_time)))
    end = scenario.end
    if end.duration is not None and np.isfinite(time[-1]):
        if time[-1] > end.duration:
            keep = time <= end.duration
            s, speed, time = s[keep], speed[keep], time[keep]
        elif not end.route_end:
            findings.append(Finding("error", "end", f"the route ends after {time[-1]:.1f} s, before the duration "
                                                    f"{end.duration:g} s; set end.route_end: true or shorten it"))
    curvature = np.interp(s, path.s, path.curvature)
    mu = np.array([scenario.friction_at(float(v)) for v in s])
    limit = np.minimum(max_lateral_acceleration, friction_utilisation * mu * GRAVITY)
    lateral = speed ** 2 * np.abs(curvature)
    with np.errstate(divide="ignore"):
        allowed = np.sqrt(limit / np.abs(curvature))
    over = lateral > limit * (1.0 + 1e-9)
    if over.any():
        first = int(np.argmax(over))
        worst = int(np.nanargmax(lateral / limit))
        findings.append(Finding("error", "lateral acceleration",
                                f"the speed profile exceeds the lateral-acceleration limit from s = {s[first]:.1f} m; "
                                f"worst at s = {s[worst]:.1f} m: {speed[worst]:.1f} m/s needs {lateral[worst]:.2f} m/s^2, "
                                f"allowed {limit[worst]:.2f} m/s^2 ({allowed[worst]:.1f} m/s)"))
    return SpeedCheck(s=s, speed=speed, curvature=curvature, lateral_acceleration=lateral, limit=limit,
                      allowed_speed=allowed, mu=mu, time=time)


def check_scenario(scenario: Scenario, *, max_lateral_acceleration: float = MAX_LATERAL_ACCELERATION,
                   friction_utilisation: float = FRICTION_UTILISATION, compare_sources: bool = True) -> CheckReport:
    """Run every check on ``scenario``; ``compare_sources`` rebuilds the network into a
    temporary folder to compare it with the shipped one."""
    if not (max_lateral_acceleration > 0 and 0 < friction_utilisation <= 1):
        raise ConfigError(f"scenario check: max_lateral_acceleration must be > 0 and friction_utilisation in (0, 1], "
                          f"got {max_lateral_acceleration!r} and {friction_utilisation!r}")
    findings: list[Finding] = []
    geometry = scenario.route_geometry()
    path = scenario.reference_path()
    matches = None
    if compare_sources and scenario.sources is not None:
        matches = network_matches_sources(scenario)
        if not matches:
            findings.append(Finding("error", "network", f"{scenario.net_file.name} is not what the sources build; "
                                                        f"run `evaluate scenario build {scenario.name}`"))
    for join in geometry.joins:
        for value, warn, fail, what in ((join.gap, GAP_WARNING, GAP_ERROR, f"gap {join.gap:.3f} m"),
                                        (abs(join.kink), KINK_WARNING, KINK_ERROR,
                                         f"heading kink {math.degrees(join.kink):.1f} deg")):
            if value > warn:
                findings.append(Finding("error" if value > fail else "warning", "lane join",
                                        f"{what} from {join.from_lane} to {join.to_lane} at s = {join.s:.1f} m"))
    if path.curvature_noise > NOISE_WARNING:
        findings.append(Finding("warning", "curvature noise",
                                f"estimated {path.curvature_noise:.1e} 1/m (above {NOISE_WARNING:.0e}) with the "
                                f"{path.curvature_window:.1f} m window; the shape points scatter sideways: give the "
                                f"source coordinates more digits (the build writes --precision 4) or smooth them at "
                                f"the source; a wider curvature_window lowers the noise but flattens tight corners"))
    lane_path = scenario.lane_path()
    points = np.array(geometry.points)
    distance = polyline_distance(lane_path, points)
    found = tuple(corners(lane_path, points))
    if distance.points_max > POINT_TOLERANCE:
        findings.append(Finding("warning", "reference path",
                                f"a lane point is {distance.points_max:.3f} m from the reference path at s = "
                                f"{distance.points_at:.1f} m (above {POINT_TOLERANCE} m): the points turn faster there "
                                f"than the {lane_path.curvature_window:.1f} m curvature window follows; "
                                + _narrower(lane_path.curvature_window, scenario.curvature_window is None)))
    for corner in found:
        if math.isfinite(corner.fit_radius) and corner.radius > (1.0 + CORNER_TOLERANCE) * corner.fit_radius:
            findings.append(Finding("warning", "corner radius",
                                    f"at s = {corner.apex:.1f} m the path's radius {corner.radius:.1f} m is "
                                    f"{corner.radius / corner.fit_radius - 1.0:.0%} above the circle fit "
                                    f"{corner.fit_radius:.1f} m on the lane points: the {lane_path.curvature_window:.1f} m "
                                    f"window flattens the corner; " + _narrower(lane_path.curvature_window, scenario.curvature_window is None)))
    cost, edge, points, lanes = _costliest_edge(scenario)
    traffic = scenario.traffic()
    light = traffic.flow_vehicles is not None and traffic.vehicles + traffic.flow_vehicles <= LIGHT_TRAFFIC
    if cost > MOVE_COST_WARNING and light:
        findings.append(Finding("warning", "edge shape points", _split_advice(scenario, edge, points, cost)))
    speed = _speed_check(scenario, max_lateral_acceleration, friction_utilisation, findings)
    corner_speeds = tuple(_corner_speed(corner, scenario, path, speed, max_lateral_acceleration, friction_utilisation,
                                        findings) for corner in found)
    worst = int(np.nanargmax(speed.lateral_acceleration)) if np.isfinite(speed.lateral_acceleration).any() else 0
    return CheckReport(
        scenario=scenario.name, file=scenario.file, length=path.length, lanes=len(geometry.lanes),
        internal_lanes=sum(lane.internal for lane in geometry.lanes),
        curvature_min=float(path.curvature.min()), curvature_max=float(path.curvature.max()),
        curvature_window=path.curvature_window, curvature_noise=path.curvature_noise,
        largest_gap=max((j.gap for j in geometry.joins), default=0.0),
        largest_kink=max((abs(j.kink) for j in geometry.joins), default=0.0),
        max_lateral_acceleration=float(speed.lateral_acceleration[worst]),
        max_lateral_acceleration_at=float(speed.s[worst]), lateral_acceleration_limit=max_lateral_acceleration,
        speed_min=float(np.nanmin(speed.speed)), speed_max=float(np.nanmax(speed.speed)),
        start_s=float(speed.s[0]), end_s=float(speed.s[-1]), expected_duration=float(speed.time[-1]),
        traffic=str(traffic), network_matches_sources=matches, costliest_edge=edge, costliest_edge_points=points,
        costliest_edge_lanes=lanes, move_cost=cost, polyline=distance, corners=found,
        corner_speeds=corner_speeds, findings=tuple(findings), speed=speed)


def move_cost(points: int, lane_points: int) -> float:
    """Estimated cost [us] of one ``moveToXY`` on an edge whose lanes hold ``points`` shape
    points, ``lane_points`` of them on the ego's lane."""
    return MOVE_COST_BASE + MOVE_COST_PER_POINT * points + MOVE_COST_PER_LANE_POINT * lane_points


def _costliest_edge(scenario: Scenario) -> tuple[float, str, int, int]:
    """(estimated moveToXY cost [us], id, shape points of all its lanes, lane count) of the
    route edge where placing the ego costs most (on its lane with the most points)."""
    net = scenario.network()
    costs = []
    for edge_id in dict.fromkeys(scenario.route):
        counts = [len(lane.getShape()) for lane in net.getEdge(edge_id).getLanes()]
        costs.append((move_cost(sum(counts), max(counts)), edge_id, sum(counts), len(counts)))
    return max(costs, key=lambda c: c[0])


def _split_advice(scenario: Scenario, edge: str, points: int, cost: float) -> str:
    """The warning for a route edge with many shape points: what it costs and how to split it."""
    where = "its .edg.xml" if scenario.sources is not None and scenario.sources.kind == "plain" else \
        "the plain XML of the network (netconvert -s NET --plain-output-prefix NAME, then build from those sources)"
    return (f"edge {edge} has {points} shape points on its lanes: placing the ego in SUMO (moveToXY, every SUMO "
            f"step) costs about {MOVE_COST_PER_POINT} us per shape point of the lanes of the ego's current edge and "
            f"{MOVE_COST_PER_LANE_POINT} us per point of its lane, {cost:.0f} us a step here against "
            f"{move_cost(SPLIT_POINTS, SPLIT_POINTS):.0f} us on a lane of {SPLIT_POINTS}; split it into edges of about {SPLIT_POINTS} points per lane with "
            f"<split pos=\"METRES\" id=\"NODE\" idBefore=\"EDGE\" idAfter=\"NEXT\"/> elements in {where}, each "
            f"inside a straight segment between two shape points (the road keeps its shape; a split at a shape "
            f"point cuts the corner), name the new edges in ego.route, in the traffic's routes and departures and in "
            f"friction.zones[].edge (a zone on a split edge covers only its first piece), and run `evaluate scenario "
            f"build` (as sumo_nets/paper_circuit does; its --precision 4 keeps the split points within 0.1 mm of the "
            f"road, where the route drops them: a network written with fewer decimals keeps them as vertices of the "
            f"reference path)")


def _narrower(window: float, automatic: bool) -> str:
    """The remedy for a path that does not follow its lane points."""
    if window > MIN_CURVATURE_WINDOW and not automatic:
        return f"leave curvature_window out of scenario.yaml (the automatic choice narrows it down to " \
               f"{MIN_CURVATURE_WINDOW:g} m until the path follows the lane points)"
    return "add shape points on the curve (they are too sparse for its radius)"


def _corner_speed(corner: Corner, scenario: Scenario, path, speed: SpeedCheck, max_lateral_acceleration: float,
                  friction_utilisation: float, findings: list[Finding]) -> tuple[float, float]:
    """(advised speed, profile speed) [m/s] at the corner's apex: sqrt(a_lim / kappa) with the
    conservative (smaller) radius; a warning when the profile is faster."""
    apex = float(path.s_at_route_s(corner.apex))
    limit = min(max_lateral_acceleration, friction_utilisation * scenario.friction_at(apex) * GRAVITY)
    advised = math.sqrt(limit * corner.conservative_radius)
    profile = float(np.interp(apex, speed.s, speed.speed)) if speed.s[0] <= apex <= speed.s[-1] else math.nan
    if profile > advised * (1.0 + 1e-9):
        findings.append(Finding("warning", "corner speed",
                                f"the profile drives {profile:.1f} m/s at the apex of the corner at s = {corner.apex:.1f} m; the "
                                f"advice for radius {corner.conservative_radius:.1f} m (the smaller of path and circle "
                                f"fit) is at most {advised:.1f} m/s"))
    return advised, profile

