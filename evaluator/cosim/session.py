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
NEIGHBOUR_RANGE = 250.0  # leader / follower search distance [m]
BODY_RANGE = 50.0  # vehicles whose front bumper is this close to the ego's are checked body to body [m]


class EgoObservation(NamedTuple):
    """What SUMO reports of the ego after a step.

    x, y front bumper [m]; speed [m/s]; lane_id ('' when off the road); gap_leader, gap_follower
    bumper-to-bumper gaps [m] (nan: none within NEIGHBOUR_RANGE), the leader's the distance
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
        self._ego_body: Body | None = None

    def start(self) -> None:
        import libsumo

        try:
            libsumo.start(self.args)
        except Exception as error:  # libsumo raises its own TraCIException or a plain error
            raise SimulationError(f"SUMO failed to start ({' '.join(self.args)}): {one_line(error)}") from None
        self._sumo = libsumo

    def add_ego(self, route_edges: Sequence[str], lane_index: int, depart_pos: float,
                vehicle: VehicleParams, speed: float) -> None:
        """Insert the ego on ``route_edges`` (its full route) with a type of the vehicle's size."""
        sumo = self._sumo
        sumo.vehicletype.copy("DEFAULT_VEHTYPE", EGO_TYPE)
        sumo.vehicletype.setVehicleClass(EGO_TYPE, EGO_VCLASS)
        sumo.vehicletype.setLength(EGO_TYPE, vehicle.length)
        sumo.vehicletype.setWidth(EGO_TYPE, vehicle.width)
        sumo.vehicletype.setSpeedFactor(EGO_TYPE, 2.0)
        sumo.vehicletype.setSpeedDeviation(EGO_TYPE, 0.0)
        sumo.vehicletype.setMaxSpeed(EGO_TYPE, 100.0)
        sumo.vehicletype.setAccel(EGO_TYPE, 50.0)
        sumo.vehicletype.setDecel(EGO_TYPE, 50.0)
        sumo.vehicletype.setEmergencyDecel(EGO_TYPE, 50.0)
        sumo.vehicletype.setColor(EGO_TYPE, (255, 0, 0, 255))
        try:
            sumo.route.add(EGO_ROUTE, list(route_edges))
            sumo.vehicle.add(EGO_ID, EGO_ROUTE, EGO_TYPE, depart="now", departLane=str(lane_index),
                             departPos=repr(depart_pos), departSpeed=repr(speed))
        except Exception as error:
            raise SimulationError(f"the ego cannot be added on route {' '.join(route_edges)}: {one_line(error)}") from None
        sumo.vehicle.setSpeedMode(EGO_ID, 0)
        sumo.vehicle.setLaneChangeMode(EGO_ID, 0)
        self._cg_to_front = vehicle.cg_to_front_bumper
        self._ego_min_gap = sumo.vehicletype.getMinGap(EGO_TYPE)
        self._ego_size = (vehicle.length, vehicle.width)
        sumo.vehicle.subscribeContext(EGO_ID, sumo.CMD_GET_VEHICLE_VARIABLE, BODY_RANGE,
                                      [sumo.VAR_POSITION, sumo.VAR_ANGLE, sumo.VAR_LENGTH, sumo.VAR_WIDTH])

    def place_ego(self, x: float, y: float, yaw: float) -> None:
        """Move the ego so that its centre of gravity is at (x, y) [m] with yaw [rad]."""
        xf, yf = cg_to_front_bumper(x, y, yaw, self._cg_to_front)
        self._ego_body = body_from_front(xf, yf, yaw, *self._ego_size)
        try:
            self._sumo.vehicle.moveToXY(EGO_ID, "", -1, xf, yf, yaw_to_sumo_angle(yaw), KEEP_ROUTE_EXACT)
        except Exception as error:
            raise SimulationError(f"the ego cannot be placed at ({xf:.2f}, {yf:.2f}) on its route: {one_line(error)}") from None

    def advance(self) -> None:
        """Advance SUMO by one step."""
        self._sumo.simulationStep()

    def step(self, speed: float) -> EgoObservation:
        """Advance SUMO by one step, then set the ego's speed to the plant's ``speed`` [m/s]
        and report the ego. SUMO derives a moved vehicle's speed from the distance along its
        lanes, which jumps for a step where the ego changes lane or enters a junction (a
        one-step spike of up to 25 m/s measured on paper_circuit); ``setPreviousSpeed``
        replaces it with the true speed, which followers then use."""
        self.advance()
        self._sumo.vehicle.setPreviousSpeed(EGO_ID, speed)
        return self.observe()

    def observe(self) -> EgoObservation:
        """The ego and its neighbours as SUMO has them after the last step."""
        sumo = self._sumo
        vehicle = sumo.vehicle
        x, y = vehicle.getPosition(EGO_ID)
        lane_id = vehicle.getLaneID(EGO_ID)
        if vehicle.getIDCount() == 1:  # the ego alone: no neighbours to look for (ego-only runs)
            return EgoObservation(x=x, y=y, speed=vehicle.getSpeed(EGO_ID), lane_id=lane_id, gap_leader=math.nan,
                                  leader_speed=math.nan, gap_follower=math.nan, collision=False, collision_with="")
        # SUMO's leader and follower distances leave out the rear vehicle's minGap.
        leader = vehicle.getLeader(EGO_ID, NEIGHBOUR_RANGE)
        if leader:
            gap_leader, leader_speed = leader[1] + self._ego_min_gap, vehicle.getSpeed(leader[0])
        else:
            gap_leader = leader_speed = math.nan
        follower = vehicle.getFollower(EGO_ID, NEIGHBOUR_RANGE)
        gap_follower = follower[1] + vehicle.getMinGap(follower[0]) if follower and follower[0] else math.nan
        partners = [c.victim if c.collider == EGO_ID else c.collider for c in sumo.simulation.getCollisions()
                    if EGO_ID in (c.collider, c.victim)]
        bodies = self._neighbour_bodies()
        if self._ego_body is not None:
            partners = sorted(name for name, body in bodies.items() if overlap(self._ego_body, body)) + partners
            if leader and leader[0] in bodies:
                gap_leader = distance(self._ego_body, bodies[leader[0]])
        return EgoObservation(
            x=x, y=y, speed=vehicle.getSpeed(EGO_ID), lane_id=lane_id, gap_leader=gap_leader, leader_speed=leader_speed, gap_follower=gap_follower, collision=bool(partners),
            collision_with=partners[0] if partners else "")

    def _neighbour_bodies(self) -> dict[str, Body]:
        """The bodies of the vehicles within BODY_RANGE of the ego after the last step."""
        position, angle, length, width = (self._sumo.VAR_POSITION, self._sumo.VAR_ANGLE, self._sumo.VAR_LENGTH,
                                          self._sumo.VAR_WIDTH)
        return {name: body_from_front(*values[position], sumo_angle_to_yaw(values[angle]), values[length], values[width])
                for name, values in self._sumo.vehicle.getContextSubscriptionResults(EGO_ID).items() if name != EGO_ID}

    def close(self) -> None:
        if self._sumo is not None:
            self._sumo.close()
            self._sumo = None
