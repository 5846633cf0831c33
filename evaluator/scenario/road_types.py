"""What an OpenStreetMap import keeps and what it drops, by road type.

netconvert turns each OSM way into edges of type ``highway.<value>`` with the lanes and
permissions of that type in its type map (SUMO's ``data/typemap/osmNetconvert.typ.xml``,
then any ``--type-files`` loaded after it, later definitions replacing earlier ones). An
import keeps the edges that allow one of the kept vehicle classes
(``--keep-edges.by-vclass``) and, if given, only the kept types (``--keep-edges.by-type``).
:func:`dropped_road_types` compares the ways of the OSM file with the edge types of the built
network and says for each type that left nothing why it went and how to keep it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from sumolib.net.lane import SUMO_VEHICLE_CLASSES, get_allowed

from evaluator.errors import ScenarioError


def osm_way_types(osm_file: Path) -> Counter:
    """Number of ways per road type ``highway.<value>`` in ``osm_file``."""
    counts: Counter = Counter()
    try:
        for _, element in ElementTree.iterparse(osm_file):
            if element.tag == "way":
                for tag in element.iter("tag"):
                    if tag.get("k") == "highway":
                        counts[f"highway.{tag.get('v')}"] += 1
                element.clear()
    except ElementTree.ParseError as error:
        raise ScenarioError(f"{osm_file}: not readable OpenStreetMap XML: {error}") from None
    return counts


def type_permissions(type_files: Sequence[Path]) -> dict[str, set[str]]:
    """Allowed vehicle classes per edge type in ``type_files`` (later files replace earlier
    definitions; a type with neither ``allow`` nor ``disallow`` allows every class)."""
    permissions: dict[str, set[str]] = {}
    for path in type_files:
        try:
            root = ElementTree.parse(path).getroot()
        except (ElementTree.ParseError, OSError) as error:
            raise ScenarioError(f"{path}: not a readable SUMO type file: {error}") from None
        for element in root.iter("type"):
            permissions[element.get("id")] = get_allowed(element.get("allow"), element.get("disallow"))
    return permissions


def network_edge_types(net) -> Counter:
    """Number of (non-internal) edges per type in the network ``net``."""
    return Counter(edge.getType() for edge in net.getEdges(withInternal=False))


@dataclass(frozen=True)
class DroppedType:
    """``ways`` OSM ways of road ``type`` left no edge; ``reason`` says why, ``remedy`` how
    to keep them."""

    type: str
    ways: int
    reason: str
    remedy: str

    def __str__(self) -> str:
        return f"{self.ways} way{'s' if self.ways != 1 else ''} of type {self.type}: {self.reason}; {self.remedy}"


def dropped_road_types(way_types: Counter, kept: Counter, permissions: dict[str, set[str]],
                       keep_vclasses: Sequence[str], keep_types: Sequence[str],
                       warnings: Sequence[str] = ()) -> list[DroppedType]:
    """The road types of ``way_types`` without an edge in ``kept``, most ways first;
    netconvert's ``warnings`` about removed roads explain types no filter dropped."""
    removals = "; ".join(line for line in warnings if "Removed" in line or "removed" in line)
    dropped = []
    for road_type, ways in sorted(way_types.items(), key=lambda item: (-item[1], item[0])):
        if kept.get(road_type):
            continue
        if road_type not in permissions:
            reason, remedy = "not in the type map", "define the type in a --types FILE"
        elif keep_types and road_type not in keep_types:
            reason, remedy = "not among --keep-types", f"add it: --keep-types {' '.join(keep_types)} {road_type}"
        elif keep_vclasses and not permissions[road_type] & set(keep_vclasses):
            allowed = " ".join(sorted(permissions[road_type])) or "no class"
            reason = f"not roads for {' or '.join(keep_vclasses)} (the type allows {allowed})"
            remedy = (f"keep them with --keep-types {road_type} and let the ego drive them with --types FILE "
                      f"giving {road_type} allow=\"passenger\"")
        else:
            reason = f"netconvert left no edge of them ({removals or 'no warning says why'})"
            remedy = ("connect them to another road (netconvert removes roads without junctions)"
                      if "without junctions" in removals else "see netconvert's warnings")
        dropped.append(DroppedType(road_type, ways, reason, remedy))
    return dropped


def check_vclasses(classes: Sequence[str], where: str) -> tuple[str, ...]:
    """``classes`` if all are SUMO vehicle classes, else ScenarioError naming the allowed ones."""
    unknown = [name for name in classes if name not in SUMO_VEHICLE_CLASSES]
    if unknown:
        raise ScenarioError(f"{where}: unknown vehicle class {unknown[0]!r}; SUMO's classes are: "
                            f"{', '.join(sorted(SUMO_VEHICLE_CLASSES))}")
    return tuple(classes)
