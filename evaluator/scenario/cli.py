"""``evaluate scenario build|check|new`` and ``evaluate scenarios``."""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

from evaluator.errors import ScenarioError

CHECK_OUT = Path("results") / "scenario_check"
"""Default folder of check reports (one sub-folder per scenario)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    listing = subparsers.add_parser("scenarios", help="list the scenario catalogue (length, curvature, traffic)")
    listing.add_argument("--root", type=Path, help="scenario folder to list (default: every folder searched: "
                                                  "LATEVAL_SCENARIOS, ./sumo_nets, the shipped catalogue)")
    listing.set_defaults(handler=run_list)

    scenario = subparsers.add_parser("scenario", help="build, check or add road scenarios")
    actions = scenario.add_subparsers(dest="scenario_command", metavar="ACTION", required=True)
    root_help = "folder holding the scenarios (default: LATEVAL_SCENARIOS, ./sumo_nets, the shipped catalogue)"

    build = actions.add_parser("build", help="rebuild a scenario's network from its sources with netconvert")
    build.add_argument("name", help="scenario name, folder or scenario.yaml")
    build.add_argument("--root", type=Path, help=root_help)
    build.set_defaults(handler=run_build)

    check = actions.add_parser("check", help="check a scenario: route, network, curvature, speed; writes a report")
    check.add_argument("name", help="scenario name, folder or scenario.yaml")
    check.add_argument("--root", type=Path, help=root_help)
    check.add_argument("--out", type=Path, help=f"report folder (default {CHECK_OUT}/NAME)")
    check.add_argument("--max-lateral-acceleration", type=float, default=None,
                       help="lateral-acceleration limit a_max [m/s^2] (default 4.0)")
    check.add_argument("--friction-utilisation", type=float, default=None,
                       help="share of mu g the speed profile may use (default 0.8)")
    check.add_argument("--no-figure", action="store_true", help="do not draw check.png")
    check.set_defaults(handler=run_check)

    new = actions.add_parser("new", help="add a scenario from a SUMO network, plain XML, OpenStreetMap or OpenDRIVE")
    new.add_argument("name", help="name of the new scenario (its folder)")
    road = new.add_argument_group("road (exactly one)")
    road.add_argument("--net", type=Path, help="a SUMO network (.net.xml), used as given")
    road.add_argument("--nodes", type=Path, help="plain-XML nodes (.nod.xml), with --edges")
    road.add_argument("--edges", type=Path, help="plain-XML edges (.edg.xml)")
    road.add_argument("--connections", type=Path, help="plain-XML connections (.con.xml), optional")
    road.add_argument("--osm", type=Path, help="an OpenStreetMap extract (.osm)")
    road.add_argument("--opendrive", type=Path, help="an OpenDRIVE file (.xodr)")
    imports = new.add_argument_group("what an import keeps (--osm, --opendrive; --types and --netconvert-options "
                                     "also for plain XML)")
    imports.add_argument("--keep-vclass", nargs="+", metavar="CLASS",
                         help="keep the edges that allow one of these SUMO vehicle classes (OSM default: passenger)")
    imports.add_argument("--keep-types", nargs="+", metavar="TYPE", default=[],
                         help="keep only edges of these types, e.g. highway.raceway (then no class filter "
                              "unless --keep-vclass is given)")
    imports.add_argument("--types", type=Path, metavar="FILE",
                         help="a SUMO type file (.typ.xml) loaded after SUMO's own type map, e.g. to let the ego "
                              "(passenger) use a road type")
    imports.add_argument("--netconvert-options", metavar="OPTIONS", default="",
                         help='extra netconvert options as one string, e.g. --netconvert-options="--geometry.remove"')
    route = new.add_argument_group("ego route (--route, or --from and --to)")
    route.add_argument("--route", nargs="+", metavar="EDGE", default=[], help="the route's edges in driving order")
    route.add_argument("--from", dest="from_edge", metavar="EDGE", help="first edge of the shortest route")
    route.add_argument("--to", dest="to_edge", metavar="EDGE", help="last edge of the shortest route")
    new.add_argument("--start-lane", type=int, default=0, help="lane index on the first edge (default 0)")
    new.add_argument("--start-position", type=float, default=0.0, help="[m] along the first lane (default 0)")
    new.add_argument("--speed", type=float, help="constant speed [m/s] (default: curvature-limited profile)")
    new.add_argument("--duration", type=float, help="run duration [s] (default: until the end of the route)")
    new.add_argument("--traffic", nargs="+", type=Path, default=[], metavar="ROU", help="SUMO route files to copy")
    new.add_argument("--description", help="one or more sentences for scenario.yaml")
    new.add_argument("--dest", "--root", dest="dest", type=Path, default=None,
                     help="folder to create the scenario in (default: ./sumo_nets of the working directory)")
    new.set_defaults(handler=run_new)


def run_list(args: argparse.Namespace) -> int:
    from evaluator.scenario.scenario import load_scenario, scenario_index, scenario_names, scenario_roots

    roots = (args.root,) if args.root is not None else scenario_roots()
    index = {name: args.root / name for name in scenario_names(args.root)} if args.root is not None \
        else scenario_index()
    if not index:
        raise ScenarioError(f"no scenarios in {', '.join(str(root) for root in roots)} (folders with a scenario.yaml)")
    rows = [("name", "length [m]", "curvature [1/m]", "traffic", "description")]
    broken = 0
    for name, folder in index.items():
        try:
            scenario = load_scenario(folder)
            path = scenario.reference_path()
            rows.append((name, f"{path.length:.0f}", f"{path.curvature.min():+.4f} .. {path.curvature.max():+.4f}",
                         str(scenario.traffic()), _first_sentence(scenario.description)))
        except ScenarioError as error:
            broken += 1
            rows.append((name, "-", "-", "-", f"error: {error}"))
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    for row in rows:
        print("  ".join(cell.ljust(width) for cell, width in zip(row, widths)) + "  " + row[4])
    print(f"searched: {', '.join(str(root) for root in roots)}")
    return 1 if broken else 0


def _first_sentence(text: str, limit: int = 70) -> str:
    sentence = re.split(r"\.\s+(?=[A-Z])", text)[0].rstrip(".")
    return sentence if len(sentence) <= limit else sentence[: limit - 3] + "..."


def run_build(args: argparse.Namespace) -> int:
    from evaluator.scenario.build import build_network
    from evaluator.scenario.scenario import load_scenario

    scenario = load_scenario(args.name, args.root)
    net_file = build_network(scenario)
    print(f"built {net_file}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    from evaluator.scenario.check import FRICTION_UTILISATION, MAX_LATERAL_ACCELERATION, check_scenario
    from evaluator.scenario.check_report import write_check_report
    from evaluator.scenario.scenario import load_scenario

    scenario = load_scenario(args.name, args.root)
    report = check_scenario(
        scenario,
        max_lateral_acceleration=MAX_LATERAL_ACCELERATION if args.max_lateral_acceleration is None
        else args.max_lateral_acceleration,
        friction_utilisation=FRICTION_UTILISATION if args.friction_utilisation is None else args.friction_utilisation)
    out = args.out if args.out is not None else CHECK_OUT / scenario.name
    written = write_check_report(scenario, report, out, figure=not args.no_figure)
    print(report.to_markdown(), end="")
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0 if report.passed else 1


def run_new(args: argparse.Namespace) -> int:
    from evaluator.scenario.new import EgoInput, ImportOptions, RoadInput, new_scenario

    road = RoadInput(net=args.net, nodes=args.nodes, edges=args.edges, connections=args.connections, osm=args.osm,
                     opendrive=args.opendrive)
    ego = EgoInput(route=tuple(args.route), from_edge=args.from_edge, to_edge=args.to_edge,
                   start_lane=args.start_lane, start_position=args.start_position, speed=args.speed,
                   duration=args.duration)
    from evaluator.scenario.scenario import USER_FOLDER

    dest = args.dest if args.dest is not None else USER_FOLDER
    try:
        extra = tuple(shlex.split(args.netconvert_options))
    except ValueError as error:
        raise ScenarioError(f"scenario new: --netconvert-options: {error}") from None
    imports = ImportOptions(keep_vclasses=tuple(args.keep_vclass) if args.keep_vclass else None,
                            keep_types=tuple(args.keep_types), types=args.types, netconvert_options=extra)
    scenario, report, dropped = new_scenario(args.name, road, ego, root=dest, traffic=tuple(args.traffic),
                                             description=args.description, imports=imports)
    for item in dropped:
        print(f"dropped: {item}")
    print(report.to_markdown(), end="")
    print(f"created {scenario.folder} (scenario.yaml, {scenario.net_file.name}, check.md, check.png)")
    return 0 if report.passed else 1
