"""The scenario catalogue, scenario.yaml, build, check and new (OSM, OpenDRIVE, plain XML, net)."""

import math
import re
import shutil
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
import yaml

from evaluator.cli import main
from evaluator.errors import ScenarioError
from evaluator.scenario import load_scenario, scenario_names
from evaluator.scenario.build import build_network, network_matches_sources
from evaluator.scenario.check import MOVE_COST_WARNING, check_scenario
from evaluator.scenario.scenario import catalogue_root

from conftest import CATALOGUE, without_splits

DATA = Path(__file__).parent / "data"
G = 9.81


def test_the_catalogue_holds_the_shipped_scenarios():
    # a subset: scenarios a user adds to a checkout's sumo_nets/ do not break this test
    assert set(CATALOGUE) <= set(scenario_names(catalogue_root()))


@pytest.mark.parametrize("name", CATALOGUE)
def test_every_shipped_scenario_passes_check_and_matches_its_sources(name):
    scenario = load_scenario(name)
    report = check_scenario(scenario)
    assert report.passed, report.findings
    assert report.network_matches_sources is True
    assert not report.findings
    assert report.curvature_noise < 1e-4
    assert report.largest_gap < 1e-6 and report.largest_kink < math.radians(2.0)


def speed_and_time(scenario):
    report = check_scenario(scenario, compare_sources=False)
    return report, report.speed


def test_paper_circuit_replicates_the_papers_high_speed_test():
    scenario = load_scenario("paper_circuit")
    path = scenario.reference_path()
    report, speed = speed_and_time(scenario)
    assert 1000.0 < path.length < 1800.0
    assert -0.0201 < path.curvature.min() < -0.0195 and 0.0195 < path.curvature.max() < 0.0201
    assert math.dist(path.pose_at(0.0)[:2], path.pose_at(path.length)[:2]) < 0.5  # a closed lap
    assert 5.0 <= speed.speed.min() < 6.0 and 27.0 < speed.speed.max() <= 30.0
    assert 60.0 < report.expected_duration < 95.0
    assert report.max_lateral_acceleration < 0.4 * G
    # the large turn: the longest stretch of |curvature| > 0.004 1/m, taken above 20 m/s around t = 25 s
    turning = np.abs(speed.curvature) > 0.004
    edges = np.flatnonzero(np.diff(turning.astype(int)))
    stretches = list(zip(edges[::2] + 1, edges[1::2] + 1))
    first, last = max(stretches, key=lambda pair: speed.s[pair[1]] - speed.s[pair[0]])
    assert speed.s[last] - speed.s[first] > 300.0
    assert speed.speed[first:last].min() > 20.0
    assert 20.0 < 0.5 * (speed.time[first] + speed.time[last]) < 30.0


def test_highway_curves_has_three_lanes_large_radii_and_dense_traffic():
    scenario = load_scenario("highway_curves")
    net = scenario.network()
    assert all(net.getEdge(edge).getLaneNumber() == 3 for edge in scenario.route)
    path = scenario.reference_path()
    curved = np.abs(path.curvature) > 1e-4
    radii = 1.0 / np.abs(path.curvature[curved])
    assert radii.min() > 400.0 - 3.0 and np.percentile(radii, 5) < 420.0 and np.percentile(radii, 95) > 950.0
    assert scenario.speed().speed == 30.0 and scenario.start_lane == 1
    traffic = scenario.traffic()
    assert traffic.vehicles + traffic.flow_vehicles >= 100


def test_double_lane_change_moves_the_reference_into_the_other_lane_at_20_m_s():
    scenario = load_scenario("double_lane_change")
    path = scenario.reference_path()
    assert scenario.network().getEdge("dlc").getLaneNumber() == 2 and scenario.start_lane == 0
    lanes = scenario.network().getEdge("dlc").getLanes()
    lane_gap = math.dist(lanes[0].getShape()[0], lanes[1].getShape()[0])
    offsets = [point[1] for point in scenario.lateral_offset.points]
    assert max(offsets) == pytest.approx(lane_gap)
    assert path.y.max() - path.y.min() == pytest.approx(lane_gap, abs=1e-6)
    assert scenario.speed().speed == 20.0
    report, _ = speed_and_time(scenario)
    assert 2.0 < report.max_lateral_acceleration < 4.0
    root = ElementTree.parse(scenario.route_files[0]).getroot()
    assert sum(v.get("departLane") == "1" for v in root.iter("vehicle")) >= 3


def test_urban_junction_turns_through_an_internal_lane_of_radius_10_to_20_m():
    scenario = load_scenario("urban_junction")
    geometry = scenario.route_geometry()
    internal = [lane for lane in geometry.lanes if lane.internal]
    assert len(internal) == 1
    path = scenario.reference_path()
    on_junction = (path.s > internal[0].start) & (path.s < internal[0].start + internal[0].length)
    assert 10.0 < 1.0 / path.curvature[on_junction].max() < 20.0
    assert scenario.network().getNode("C").getType() == "priority"
    traffic = scenario.traffic()
    assert traffic.flows >= 3 and traffic.flow_vehicles > 10


def test_icy_patch_puts_a_low_friction_zone_inside_the_curve():
    scenario = load_scenario("icy_patch")
    path = scenario.reference_path()
    mu = np.array([scenario.friction_at(s) for s in path.s])
    icy = mu < 0.3
    assert 0.1 <= mu.min() <= 0.3 and icy.sum() * path.spacing > 100.0
    assert np.allclose(path.curvature[icy], 1.0 / 200.0, rtol=0.02)
    assert scenario.friction_at(path.length - 1.0) == 0.6 and scenario.friction_at(5.0) == 1.0


def test_check_writes_the_report_and_figure(tmp_path):
    assert main(["scenario", "check", "icy_patch", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "check.png").stat().st_size > 10_000
    text = (tmp_path / "check.md").read_text()
    assert "Result: **passed**" in text and "network matches sources | yes" in text


def test_scenarios_lists_the_catalogue(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in CATALOGUE:
        assert name in out
    assert "99 vehicles, 1 flow (24 vehicles)" in out


# ------------------------------------------------------------------------------- user errors


def copied(tmp_path, name="icy_patch"):
    folder = tmp_path / name
    shutil.copytree(catalogue_root() / name, folder)
    return folder


def edit(folder, change):
    file = folder / "scenario.yaml"
    data = yaml.safe_load(file.read_text())
    change(data)
    file.write_text(yaml.safe_dump(data, sort_keys=False))
    return file


def one_line_error(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def set_in(*keys_and_value):
    *keys, value = keys_and_value

    def change(data):
        target = data
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value
    return change


@pytest.mark.parametrize("change, expected", [
    (set_in("ego", "route", ["approach", "nowhere"]), r"ego.route: unknown edge 'nowhere' at position 1; the network's edges are: approach, approach.1, approach.2, approach.3, approach.4, approach.5, exit"),
    (set_in("ego", "route", ["exit", "approach"]), r"ego.route: edge 'approach' does not follow 'exit'; from 'exit' the network leads to: none"),
    (set_in("ego", "start_lane", 3), r"ego.start_lane: 3 is out of range; edge 'approach' has lanes 0..0"),
    (set_in("ego", "start_lane", -1), r"ego.start_lane: -1 is not allowed; allowed: an integer >= 0"),
    (set_in("ego", "start_position", 5000.0), r"ego.start_position: 5000.0 m is outside the first lane 'approach_0'"),
    (set_in("friction", "zones", 0, "mu", 2.0), r"friction.zones\[0\].mu: 2.0 is not allowed; allowed: a number > 0 and <= 1.5"),
    (set_in("friction", "zones", 0, "mu", 0.0), r"friction.zones\[0\].mu: 0.0 is not allowed; allowed: a number > 0 and <= 1.5"),
    (set_in("friction", "default", -0.5), r"friction.default: -0.5 is not allowed; allowed: a number > 0 and <= 1.5"),
    (set_in("friction", "zones", 1, "edge", "elsewhere"), r"friction.zones\[1\].edge: 'elsewhere' is not on the ego route; route edges: approach, approach.1, approach.2, approach.3, approach.4, approach.5, exit"),
    (set_in("friction", "zones", 1, {"from": 300.0, "to": 400.0, "mu": 0.5}), r"friction.zones\[0\] and friction.zones\[1\] overlap"),
    (set_in("colour", "red"), r"scenario.yaml: colour: unknown key; allowed: curvature_window, description, ego, end"),
    (set_in("ego", "speed", 3.0), r"ego.speed: unknown key; allowed: route, start_lane, start_position"),
    (set_in("friction", "zones", 0, "width", 3.0), r"friction.zones\[0\].width: unknown key; allowed: edge, from, mu, to"),
    (set_in("speed_profile", {"type": "warp"}), r"speed_profile.type: 'warp' is not allowed; allowed: constant, time, distance, curvature_limited"),
    (set_in("end", {}), r"end: give route_end: true, a duration \[s\] or both"),
    (set_in("sumo_options", ["--seed", "3"]), r"sumo_options: '--seed' is set by the evaluator"),
    (set_in("lateral_offset", {"points": [[10.0, 0.0], [5.0, 1.0]]}), r"lateral_offset: lateral offset: point 1: positions must increase strictly"),
])
def test_bad_scenario_files_are_one_line_errors_with_exit_code_2(tmp_path, capsys, change, expected):
    file = edit(copied(tmp_path), change)
    err = one_line_error(capsys, ["scenario", "check", str(file.parent), "--no-figure", "--out", str(tmp_path / "o")])
    assert str(file) in err
    assert re.search(expected, err), err


@pytest.mark.parametrize("damage, expected", [
    (lambda net: net.unlink(), "network file not found"),
    (lambda net: net.write_text("<net><edge id="), "not a readable SUMO network"),
])
def test_missing_or_corrupt_networks_are_one_line_errors(tmp_path, capsys, damage, expected):
    folder = copied(tmp_path)
    damage(folder / "icy_patch.net.xml")
    err = one_line_error(capsys, ["scenario", "check", str(folder), "--no-figure", "--out", str(tmp_path / "o")])
    assert str(folder / "scenario.yaml") in err and str(folder / "icy_patch.net.xml") in err and expected in err


def test_invalid_yaml_and_unknown_scenarios_are_one_line_errors(tmp_path, capsys):
    folder = copied(tmp_path)
    (folder / "scenario.yaml").write_text("ego: [unclosed\n")
    assert "not valid YAML at line 2" in one_line_error(capsys, ["scenario", "check", str(folder)])
    err = one_line_error(capsys, ["scenario", "build", "no_such_road"])
    assert "unknown scenario 'no_such_road'" in err and "paper_circuit" in err


def test_build_rebuilds_the_network_and_check_sees_stale_networks(tmp_path, capsys):
    folder = copied(tmp_path)
    (folder / "icy_patch.net.xml").unlink()
    assert main(["scenario", "build", str(folder)]) == 0
    scenario = load_scenario(folder)
    assert network_matches_sources(scenario)
    shipped = (catalogue_root() / "icy_patch" / "icy_patch.net.xml").read_bytes()
    assert (folder / "icy_patch.net.xml").read_bytes() == shipped
    edges = folder / "icy_patch.edg.xml"
    edges.write_text(edges.read_text().replace('speed="25"', 'speed="20"', 1))
    assert not network_matches_sources(load_scenario(folder))
    assert main(["scenario", "check", str(folder), "--no-figure", "--out", str(tmp_path / "o")]) == 1
    assert "run `evaluate scenario build icy_patch`" in capsys.readouterr().out
    build_network(load_scenario(folder))
    assert network_matches_sources(load_scenario(folder))


def test_a_speed_beyond_the_friction_limit_fails_the_check(tmp_path):
    file = edit(copied(tmp_path), set_in("speed_profile", {"type": "constant", "speed": 20.0}))
    report = check_scenario(load_scenario(file), compare_sources=False)
    assert not report.passed
    (finding,) = report.findings
    assert finding.check == "lateral acceleration" and "allowed 1.57 m/s^2" in finding.message


def test_an_edge_with_many_shape_points_is_a_warning_without_heavy_traffic(tmp_path):
    """The lap as one edge per quarter (c1: 176 points on one lane): placing the ego there costs
    about 3 + (0.04 + 0.1) 176 = 27.6 us a step (measured in a run: 26 us, docs/SUMO.md; the
    estimate must stay within the fit's stated 2.3 us of that), split it. The
    shipped, split lap has no warning (test above); nor has highway_curves, whose 100 vehicles
    make every extra edge cost SUMO's step as much as the split saves."""
    folder = copied(tmp_path, "paper_circuit")
    edges = folder / "paper_circuit.edg.xml"
    edges.write_text(without_splits(edges.read_text(encoding="utf-8")), encoding="utf-8")
    scenario = load_scenario(edit(folder, set_in("ego", "route", ["c1", "c2", "c3", "c4"])))
    build_network(scenario)
    report = check_scenario(scenario, compare_sources=False)
    assert report.passed and (report.costliest_edge, report.costliest_edge_points) == ("c1", 176)
    assert abs(report.move_cost - 26.0) < 2.3  # measured in a run: 26 us a call; the fit's stated error 2.3 us
    (finding,) = report.findings
    assert finding.level == "warning" and finding.check == "edge shape points"
    assert "edge c1 has 176 shape points" in finding.message and "<split pos=" in finding.message
    assert "friction.zones[].edge" in finding.message and "--precision 4" in finding.message
    highway = check_scenario(load_scenario("highway_curves"), compare_sources=False)
    assert highway.move_cost > MOVE_COST_WARNING and not highway.findings


def test_a_time_profile_and_a_duration_are_checked_along_the_drive(tmp_path):
    file = edit(copied(tmp_path), lambda data: data.update(
        speed_profile={"type": "time", "points": [[0.0, 10.0], [20.0, 14.0]]}, end={"duration": 30.0}))
    report = check_scenario(load_scenario(file), compare_sources=False)
    assert report.passed and report.expected_duration == pytest.approx(30.0, abs=0.1)
    # 20 s from 10 to 14 m/s, then 10 s at 14 m/s, from s = 10 m (within the follower's lag)
    assert report.end_s == pytest.approx(10.0 + 20 * 12.0 + 10 * 14.0, abs=15.0)
    file = edit(file.parent, set_in("end", {"duration": 100.0}))
    findings = check_scenario(load_scenario(file), compare_sources=False).findings
    assert [f.check for f in findings] == ["end"]


# ------------------------------------------------------------------------------- new scenarios


def test_osm_import_gives_a_scenario_that_check_accepts(tmp_path):
    assert main(["scenario", "new", "osm_curve", "--osm", str(DATA / "small_curve.osm"), "--from", "100#0",
                 "--to", "100#1", "--root", str(tmp_path)]) == 0
    folder = tmp_path / "osm_curve"
    assert {p.name for p in folder.iterdir()} >= {"scenario.yaml", "osm_curve.osm", "osm_curve.net.xml", "check.md",
                                                   "check.png"}
    scenario = load_scenario(folder)
    assert scenario.route == ("100#0", "100#1") and scenario.sources.kind == "osm"
    assert check_scenario(scenario).passed
    path = scenario.reference_path()
    assert 0.0095 < path.curvature.max() < 0.0110  # the R 100 m curve, mapped every 10 m


def test_opendrive_import_gives_a_scenario_that_check_accepts(tmp_path):
    assert main(["scenario", "new", "xodr_curve", "--opendrive", str(DATA / "small_curve.xodr"), "--from=-1",
                 "--to=-2", "--speed", "12", "--root", str(tmp_path)]) == 0
    scenario = load_scenario(tmp_path / "xodr_curve")
    report = check_scenario(scenario)
    assert report.passed and report.network_matches_sources
    path = scenario.reference_path()
    arc_start = 100.0
    inside = (path.s > arc_start + 10.0) & (path.s < arc_start + 101.75 * math.pi / 2 - 10.0)
    assert np.allclose(path.curvature[inside], 1.0 / 101.75, rtol=0.02)  # lane centre 1.75 m outside
    assert scenario.speed().speed == 12.0


def test_new_from_plain_xml_and_from_a_network(tmp_path, capsys):
    urban = catalogue_root() / "urban_junction"
    assert main(["scenario", "new", "turn", "--nodes", str(urban / "urban_junction.nod.xml"), "--edges",
                 str(urban / "urban_junction.edg.xml"), "--route", "south_in", "west_out", "--speed", "6",
                 "--traffic", str(urban / "urban_junction.rou.xml"), "--root", str(tmp_path)]) == 0
    turn = load_scenario(tmp_path / "turn")
    assert turn.traffic().flows == 4 and network_matches_sources(turn)
    circuit = catalogue_root() / "paper_circuit" / "paper_circuit.net.xml"
    assert main(["scenario", "new", "lap", "--net", str(circuit), "--from", "c1", "--to", "c4.4", "--duration", "80",
                 "--root", str(tmp_path)]) == 0
    lap = load_scenario(tmp_path / "lap")  # the lap: c1 to c4 split into edges of at most 20 shape points
    assert lap.route == load_scenario("paper_circuit").route and lap.sources is None and lap.end.duration == 80.0
    assert dict(lap.speed_profile) == {"type": "curvature_limited", "max_lateral_acceleration": 3.0,
                                       "min_speed": 5.0, "max_speed": 30.0}
    err = one_line_error(capsys, ["scenario", "build", str(tmp_path / "lap")])
    assert "has no sources" in err


def test_new_refuses_bad_input_and_leaves_nothing_behind(tmp_path, capsys):
    circuit = catalogue_root() / "paper_circuit" / "paper_circuit.net.xml"
    err = one_line_error(capsys, ["scenario", "new", "bad", "--net", str(circuit), "--route", "c1", "c3",
                                  "--root", str(tmp_path)])
    assert "ego.route: edge 'c3' does not follow 'c1'" in err and not (tmp_path / "bad").exists()
    err = one_line_error(capsys, ["scenario", "new", "bad", "--osm", str(DATA / "small_curve.osm"), "--route",
                                  "100#0", "--start-lane", "4", "--root", str(tmp_path)])
    assert "ego.start_lane: 4 is out of range" in err and not (tmp_path / "bad").exists()
    assert "give exactly one road" in one_line_error(capsys, ["scenario", "new", "bad", "--route", "c1",
                                                              "--root", str(tmp_path)])
    assert "--route EDGE" in one_line_error(capsys, ["scenario", "new", "bad", "--net", str(circuit),
                                                     "--root", str(tmp_path)])
    (tmp_path / "taken").mkdir()
    assert "already exists" in one_line_error(capsys, ["scenario", "new", "taken", "--net", str(circuit), "--route",
                                                       "c1", "--root", str(tmp_path)])
    broken = tmp_path / "broken.xodr"
    broken.write_text("<OpenDRIVE><road")
    err = one_line_error(capsys, ["scenario", "new", "bad", "--opendrive", str(broken), "--route", "x",
                                  "--root", str(tmp_path)])
    assert "netconvert failed" in err and not (tmp_path / "bad").exists()


def test_loaded_scenarios_keep_the_file_mappings_read_only():
    scenario = load_scenario("paper_circuit")
    with pytest.raises(TypeError):
        scenario.speed_profile["type"] = "constant"
    assert scenario.reference_path() is scenario.reference_path()
    with pytest.raises(ScenarioError, match="no scenario.yaml"):
        load_scenario("paper_circuit/..")
