"""One libsumo simulation with an externally driven ego (the only module importing libsumo).

Facts this relies on (docs/SUMO.md, checked by tests/test_cosim.py): ``moveToXY``
takes the front bumper and compass degrees; with the ego's full route and ``keepRoute=3`` it
is mapped onto the route's lanes, junction internal lanes included, at its exact lateral
position; the new pose is visible after ``simulationStep``; SUMO's speed of the ego is the
distance moved per step, so the ego type has ``speedFactor`` 2 and large acceleration limits
and speed mode 0; collisions of a moved vehicle are only registered with
``--collision.action warn``, and with ``--collision.mingap-factor 0`` only overlapping bodies
count (SUMO's default also counts a gap below the follower's minGap). libsumo runs one simulation per process.

SUMO registers a collision some steps after the bodies overlap (0.35 s measured) and its
leader gap on junction lanes can stick; so each step the ego's body (the plant's pose) is
also checked against the bodies of the vehicles within ``BODY_RANGE`` (a context
subscription, :mod:`evaluator.cosim.bodies`): an overlap is a collision in that step, and the
gap to a leader within range is the distance between the two bodies.

``moveToXY`` with ``keepRoute`` bit0 matches the position against every lane of every edge
of the ego's SUMO route, ahead and behind (about 30 ns per shape point: 50 us a call on
highway_curves' full route, 20 us on one of its edges), so the ego's SUMO route is a window
of its full route: the edges from ``ROUTE_BEHIND`` behind its rear to the first that ends
``ROUTE_AHEAD`` ahead of its front, renewed as it drives (about twice per edge) with a new
route and ``setRouteID`` (``setRoute`` keeps the passed edges). SUMO's leader search runs
along the route, and the window always reaches beyond its range; with the ego alone in the
simulation (no neighbours are looked up) it reaches only beyond the distance the ego can drive
in a step (``ROUTE_AHEAD_ALONE``), from the start if no other vehicle is expected. After each
renewal the session keeps the lane position up to which the window cannot change, and until
the ego passes it or changes lane a sync costs one getter (``getLanePosition``) instead of
the renewal. The neighbours' context subscription
exists only once another vehicle is loaded, and a neighbour's size is read once.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Sequence

from evaluator.cosim.bodies import Body, body_from_front, distance, overlap
from evaluator.cosim.frames import cg_to_front_bumper, sumo_angle_to_yaw, yaw_to_sumo_angle
from evaluator.errors import SimulationError, one_line
from evaluator.scenario.permissions import EGO_VCLASS
from evaluator.vehicle.params import VehicleParams

EGO_ID = "ego"
EGO_TYPE = "ego_type"
EGO_ROUTE = "ego_route"
KEEP_ROUTE_EXACT = 3  # bit0: map onto the ego's route only; bit1: exact position, lateral offset included
NEIGHBOUR_RANGE = 250.0  # leader / follower search distance [m] (for the leader a minimum: SUMO may report one farther)
BODY_RANGE = 50.0  # vehicles whose front bumper is this close to the ego's are checked body to body [m]
ROUTE_AHEAD = NEIGHBOUR_RANGE + 50.0
"""The ego's SUMO route reaches at least this far ahead of its front bumper [m] (the leader
search range and more than a vehicle's length), or to the end of its full route."""
ROUTE_BEHIND = 20.0
"""... and keeps the edges that end less than this far behind its rear bumper [m], so that a
pose near a junction still matches the lanes just passed."""
EGO_MAX_SPEED = 100.0  # the ego type's maxSpeed [m/s]
ROUTE_AHEAD_ALONE = 20.0
"""With the ego alone, its SUMO route reaches this far [m] plus what it drives in a step at
EGO_MAX_SPEED ahead of its front bumper (the next edge is in the route before the ego enters it)."""


class EgoObservation(NamedTuple):
    """What SUMO reports of the ego after a step.

    x, y front bumper [m]; speed [m/s]; lane_id ('' when off the road); gap_leader, gap_follower
    bumper-to-bumper gaps [m] (nan: none found; the follower searched NEIGHBOUR_RANGE behind, the
    leader at least NEIGHBOUR_RANGE ahead: SUMO may report one farther), the leader's the distance
    between the bodies when it is within BODY_RANGE; leader_speed [m/s]; collision True if
    the ego's body overlaps another's or SUMO registered a collision involving the ego in the
    step; collision_with the other vehicle's id ('' without a collision).
    """

    x: float
    y: float
    speed: float
    lane_id: str
    gap_leader: float
    leader_speed: float
    gap_follower: float
    collision: bool
    collision_with: str


class SumoSession:
    """Starts SUMO on a network and traffic, adds the ego and moves it each step."""

    def __init__(self, net_file: Path, route_files: Sequence[Path], *, seed: int, step_length: float,
                 extra_options: Sequence[str] = (), fcd_file: Path | None = None, fcd_period: float = 0.1) -> None:
        self.args = ["sumo", "-n", str(net_file), "--step-length", repr(step_length), "--seed", str(seed),
                     "--collision.action", "warn", "--collision.check-junctions", "true",
                     "--collision.mingap-factor", "0",
                     "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
                     "--time-to-teleport", "-1"]
        if route_files:
            self.args += ["-r", ",".join(str(f) for f in route_files)]
        if fcd_file is not None:
            self.args += ["--fcd-output", str(fcd_file), "--device.fcd.period", repr(fcd_period)]
        self.args += list(extra_options)
        self.step_length = step_length
        self._sumo = None
        self._cg_to_front = 0.0
        self._ego_min_gap = 0.0
        self._ego_size = (0.0, 0.0)
        self._ego_reach = 0.0  # the ego's half diagonal and 1 m [m]
        self._alone_ahead = ROUTE_AHEAD_ALONE + EGO_MAX_SPEED * step_length  # the window's reach, the ego alone [m]
        self._ego_pose: tuple[float, float, float] | None = None
        self._route: tuple[str, ...] = ()
        self._edge_lengths: tuple[float, ...] = ()
        self._lane_lengths: dict[str, float] = {}
        self._window = (0, 0)
        self._routes = 0
        self._hold = ("", False, -math.inf)  # (lane, alone, lane position): the window holds before it
        self._subscribed = False
        self._sizes: dict[str, tuple[float, float, float]] = {}
        self._min_gaps: dict[str, float] = {}

    def start(self) -> None:
        import libsumo

        try:
            libsumo.start(self.args)
        except Exception as error:  # libsumo raises its own TraCIException or a plain error
            raise SimulationError(f"SUMO failed to start ({' '.join(self.args)}): {one_line(error)}") from None
        self._sumo = libsumo

    def add_ego(self, route_edges: Sequence[str], lane_index: int, depart_pos: float,
                vehicle: VehicleParams, speed: float) -> None:
        """Insert the ego on ``route_edges`` (its full route; SUMO gets the window of it that
        the ego needs) at ``depart_pos`` [m] on the first edge, with a type of the vehicle's size."""
        sumo = self._sumo
        sumo.vehicletype.copy("DEFAULT_VEHTYPE", EGO_TYPE)
        sumo.vehicletype.setVehicleClass(EGO_TYPE, EGO_VCLASS)
        sumo.vehicletype.setLength(EGO_TYPE, vehicle.length)
        sumo.vehicletype.setWidth(EGO_TYPE, vehicle.width)
        sumo.vehicletype.setSpeedFactor(EGO_TYPE, 2.0)
        sumo.vehicletype.setSpeedDeviation(EGO_TYPE, 0.0)
        sumo.vehicletype.setMaxSpeed(EGO_TYPE, EGO_MAX_SPEED)
        sumo.vehicletype.setAccel(EGO_TYPE, 50.0)
        sumo.vehicletype.setDecel(EGO_TYPE, 50.0)
        sumo.vehicletype.setEmergencyDecel(EGO_TYPE, 50.0)
        sumo.vehicletype.setColor(EGO_TYPE, (255, 0, 0, 255))
        # no other vehicle in the simulation or to come: the window of the ego alone from the start
        reach = self._alone_ahead if sumo.simulation.getMinExpectedNumber() == 0 else ROUTE_AHEAD
        try:
            self._route = tuple(route_edges)
            self._edge_lengths = tuple(min(sumo.lane.getLength(f"{edge}_{k}") for k in range(sumo.edge.getLaneNumber(edge)))
                                       for edge in self._route)
            self._window = (0, self._window_end(0, self._edge_lengths[0] - depart_pos, reach))
            sumo.route.add(EGO_ROUTE, list(self._route[:self._window[1] + 1]))
            sumo.vehicle.add(EGO_ID, EGO_ROUTE, EGO_TYPE, depart="now", departLane=str(lane_index),
                             departPos=repr(depart_pos), departSpeed=repr(speed))
        except Exception as error:
            raise SimulationError(f"the ego cannot be added on route {' '.join(route_edges)}: {one_line(error)}") from None
        sumo.vehicle.setSpeedMode(EGO_ID, 0)
        sumo.vehicle.setLaneChangeMode(EGO_ID, 0)
        self._cg_to_front = vehicle.cg_to_front_bumper
        self._ego_min_gap = sumo.vehicletype.getMinGap(EGO_TYPE)
        self._ego_size = (vehicle.length, vehicle.width)
        self._ego_reach = 0.5 * math.hypot(vehicle.length, vehicle.width) + 1.0

    def place_ego(self, x: float, y: float, yaw: float) -> None:
        """Move the ego so that its centre of gravity is at (x, y) [m] with yaw [rad]."""
        xf, yf = cg_to_front_bumper(x, y, yaw, self._cg_to_front)
        self._ego_pose = (xf, yf, yaw)
        try:
            self._sumo.vehicle.moveToXY(EGO_ID, "", -1, xf, yf, yaw_to_sumo_angle(yaw), KEEP_ROUTE_EXACT)
        except Exception as error:
            raise SimulationError(f"the ego cannot be placed at ({xf:.2f}, {yf:.2f}) on its route: {one_line(error)}") from None

    def advance(self) -> None:
        """Advance SUMO by one step."""
        self._sumo.simulationStep()

    def step(self, speed: float) -> EgoObservation:
        """Advance SUMO by one step, then set the ego's speed to the plant's ``speed`` [m/s],
        renew the window of its route and report the ego. SUMO derives a moved vehicle's speed
        from the distance along its lanes, which jumps for a step where the ego changes lane or
        enters a junction (a one-step spike of up to 25 m/s measured on paper_circuit);
        ``setPreviousSpeed`` replaces it with the true speed, which followers then use."""
        self.advance()
        sumo = self._sumo
        sumo.vehicle.setPreviousSpeed(EGO_ID, speed)
        lane_id = sumo.vehicle.getLaneID(EGO_ID)
        # the ego alone, none to come (ego-only runs): no neighbours to look for. (The vehicles
        # in the network and those yet to depart, a count, cheaper than getIDCount's list.)
        alone = sumo.simulation.getMinExpectedNumber() == 1
        if lane_id and len(self._route) > 1:
            self._renew_route(lane_id, alone)
        return self.observe(lane_id, alone)

    def _window_end(self, last: int, ahead: float, reach: float) -> int:
        """Index of the last route edge the window needs to reach ``reach`` [m] ahead of the
        ego when the route edge of index ``last`` ends ``ahead`` [m] ahead of it."""
        while ahead < reach and last + 1 < len(self._route):
            last += 1
            ahead += self._edge_lengths[last]
        return last

    def _renew_route(self, lane_id: str, alone: bool) -> None:
        """Move the window of the ego's SUMO route (``lane_id``: its lane after the last
        step; ``alone``: no other vehicle in the simulation or to come): add the edges of its
        full route that start less than ``ROUTE_AHEAD`` (alone: ``ROUTE_AHEAD_ALONE`` and a
        step's drive) ahead of it, drop those that end more than ``ROUTE_BEHIND`` behind it.
        Edge lengths are the shortest lane's and junction lanes count as zero, so the window
        is never short of these distances."""
        vehicle = self._sumo.vehicle
        position = vehicle.getLanePosition(EGO_ID)
        hold_lane, hold_alone, hold_position = self._hold
        if position < hold_position and lane_id == hold_lane and alone == hold_alone:
            return
        first, last = self._window
        index = first + vehicle.getRouteIndex(EGO_ID)
        length = self._lane_lengths.get(lane_id)
        if length is None:
            length = self._lane_lengths[lane_id] = self._sumo.lane.getLength(lane_id)
        reach = self._alone_ahead if alone else ROUTE_AHEAD
        last = self._window_end(last, length - position + sum(self._edge_lengths[index + 1:last + 1]), reach)
        # on a junction the route's current edge is the one before it: trim on normal lanes
        # only, and never so that the current edge would occur earlier in the window (a loop)
        trims = index > first and not lane_id.startswith(":") and self._route[index] not in self._route[first:index]
        if trims:
            behind = position - self._ego_size[0]
            first = index
            while first > self._window[0] and behind < ROUTE_BEHIND:
                first -= 1
                behind += self._edge_lengths[first]
        if (first, last) != self._window:
            self._routes += 1
            name = f"{EGO_ROUTE}_{self._routes}"
            self._sumo.route.add(name, list(self._route[first:last + 1]))
            vehicle.setRouteID(EGO_ID, name)
            self._window = (first, last)
        # The lane positions at which the window would next grow (the tests above, solved for
        # the position) and be trimmed; 1 um short of them against rounding.
        grows = length + sum(self._edge_lengths[index + 1:last + 1]) - reach if last + 1 < len(self._route) else math.inf
        trimmed = ROUTE_BEHIND + self._ego_size[0] - sum(self._edge_lengths[first + 1:index]) \
            if trims and index > first else math.inf
        self._hold = (lane_id, alone, min(grows, trimmed) - 1e-6)

    def observe(self, lane_id: str, alone: bool) -> EgoObservation:
        """The ego and its neighbours as SUMO has them after the last step, given the ego's
        lane and whether it is ``alone`` (no other vehicle in the simulation or to come)."""
        sumo = self._sumo
        vehicle = sumo.vehicle
        x, y = vehicle.getPosition(EGO_ID)
        if alone:
            return EgoObservation(x=x, y=y, speed=vehicle.getSpeed(EGO_ID), lane_id=lane_id, gap_leader=math.nan,
                                  leader_speed=math.nan, gap_follower=math.nan, collision=False, collision_with="")
        if not self._subscribed:  # the results are there at once, then after each step
            vehicle.subscribeContext(EGO_ID, sumo.CMD_GET_VEHICLE_VARIABLE, BODY_RANGE, [sumo.VAR_POSITION])
            self._subscribed = True
        # SUMO's leader and follower distances leave out the rear vehicle's minGap.
        leader = vehicle.getLeader(EGO_ID, NEIGHBOUR_RANGE)
        if leader:
            gap_leader, leader_speed = leader[1] + self._ego_min_gap, vehicle.getSpeed(leader[0])
        else:
            gap_leader = leader_speed = math.nan
        follower = vehicle.getFollower(EGO_ID, NEIGHBOUR_RANGE)
        if follower and follower[0]:
            min_gap = self._min_gaps.get(follower[0])
            if min_gap is None:
                min_gap = self._min_gaps[follower[0]] = vehicle.getMinGap(follower[0])
            gap_follower = follower[1] + min_gap
        else:
            gap_follower = math.nan
        collisions = sumo.simulation.getCollisions()
        partners = [c.victim if c.collider == EGO_ID else c.collider for c in collisions
                    if EGO_ID in (c.collider, c.victim)] if collisions else []
        nearby = vehicle.getContextSubscriptionResults(EGO_ID)
        if self._ego_pose is not None and len(nearby) > 1:
            ego = body_from_front(*self._ego_pose, *self._ego_size)
            overlapping, leader_body = self._near_bodies(ego, nearby, leader[0] if leader else "")
            partners = overlapping + partners
            if leader_body is not None:
                gap_leader = distance(ego, leader_body)
        return EgoObservation(x, y, vehicle.getSpeed(EGO_ID), lane_id, gap_leader, leader_speed, gap_follower,
                              bool(partners), partners[0] if partners else "")

    def _near_bodies(self, ego: Body, nearby: dict, leader_id: str) -> tuple[list[str], Body | None]:
        """The vehicles of ``nearby`` (the context subscription's results: the positions of
        those within BODY_RANGE) whose bodies overlap the ego's, sorted, and the body of
        ``leader_id`` if it is among them. A vehicle's centre lies within half its length of its
        front bumper, so one whose front bumper is farther from the ego's centre than the two
        half diagonals and its half length (plus 1 m against rounding) cannot overlap, and its
        body (its angle) is not asked for. The subscription holds only positions: SUMO's
        results cost about 0.3 us per vehicle and variable to read, a getter 0.2 us; a
        vehicle's length and width (its type's: runs change no type) are read once."""
        vehicle, position, sizes, ego_reach = self._sumo.vehicle, self._sumo.VAR_POSITION, self._sizes, self._ego_reach
        overlapping, leader_body = [], None
        for name, values in nearby.items():
            if name == EGO_ID:
                continue
            size = sizes.get(name)
            if size is None:
                length, width = vehicle.getLength(name), vehicle.getWidth(name)
                size = sizes[name] = (length, width, 0.5 * (math.hypot(length, width) + length))
            (x, y), (other_length, other_width, other_reach) = values[position], size
            reach = ego_reach + other_reach
            close = (x - ego.x) ** 2 + (y - ego.y) ** 2 < reach * reach
            if close or name == leader_id:
                body = body_from_front(x, y, sumo_angle_to_yaw(vehicle.getAngle(name)), other_length, other_width)
                if name == leader_id:
                    leader_body = body
                if close and overlap(ego, body):
                    overlapping.append(name)
        return sorted(overlapping), leader_body

    def close(self) -> None:
        if self._sumo is not None:
            self._sumo.close()
            self._sumo = None
