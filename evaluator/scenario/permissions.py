"""Lane permissions: the ego's vehicle class must be allowed on every lane of its route.

SUMO refuses to insert a vehicle on a lane its class may not use ("Invalid departLane
definition") and routes it around lanes it may not use; the ego is placed along its route
regardless, so a forbidden lane anywhere on the route is an input error, found when the
route's geometry is built (``scenario new``, ``scenario check``, campaign loading and every
run) rather than in SUMO.
"""

from __future__ import annotations

from typing import Sequence

import sumolib

from evaluator.errors import ScenarioError

EGO_VCLASS = "passenger"
"""The ego's SUMO vehicle class (its vehicle type in the co-simulation has it)."""
LISTED_CLASSES = 6
"""How many allowed classes a message names at most."""


def check_lane_permissions(net: sumolib.net.Net, lane_ids: Sequence[str], where: str,
                           vclass: str = EGO_VCLASS) -> None:
    """ScenarioError naming the first lane of ``lane_ids`` (and its edge) that ``vclass``
    may not use, with the classes it allows and how many route lanes are forbidden."""
    forbidden = [lane_id for lane_id in lane_ids if not net.getLane(lane_id).allows(vclass)]
    if not forbidden:
        return
    lane = net.getLane(forbidden[0])
    allowed = sorted(lane.getPermissions())
    shown = ", ".join(allowed[:LISTED_CLASSES]) + (f", ... ({len(allowed)} classes)" if len(allowed) > LISTED_CLASSES
                                                   else "") if allowed else "no class"
    others = f" ({len(forbidden)} of the route's {len(lane_ids)} lanes are)" if len(forbidden) > 1 else ""
    raise ScenarioError(f"{where}: the ego (vehicle class {vclass}) may not drive on lane {lane.getID()!r} of edge "
                        f"{lane.getEdge().getID()!r}{others}; the lane allows {shown}; rebuild the network with "
                        f"lanes that allow {vclass} (for an import: --types FILE with allow=\"{vclass}\" on the "
                        f"road type) or choose another route")
