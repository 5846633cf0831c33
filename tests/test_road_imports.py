"""OSM imports that say what they dropped, lane permissions checked before any run, and the
shipped OSM-style scenarios (with the geometry checks on their corners)."""

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from controllers.base import ControllerModel
from evaluator.cli import main
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.kpi import compute_kpis
from evaluator.scenario import load_scenario
from evaluator.scenario.check import check_scenario
from evaluator.scenario.scenario import catalogue_root
from evaluator.speed import SpeedProfile
from evaluator.vehicle.params import vehicle_preset

RACEWAY = catalogue_root() / "osm_raceway"
MOTORWAY = catalogue_root() / "osm_motorway"
DATA = Path(__file__).parent / "data"


def error_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def new_raceway(tmp_path, *options):
    return ["scenario", "new", "track", "--osm", str(RACEWAY / "osm_raceway.osm"), "--route", "101", "102", "103",
            "--root", str(tmp_path), *options]


def test_raceway_import_says_what_it_dropped_then_what_the_ego_may_not_use_then_works(tmp_path, capsys):
    err = error_line(capsys, new_raceway(tmp_path))
    assert "0 edges kept: 3 ways of type highway.raceway: not roads for passenger (the type allows vip)" in err
    assert "--keep-types highway.raceway" in err and not (tmp_path / "track").exists()
    err = error_line(capsys, new_raceway(tmp_path, "--keep-types", "highway.raceway"))
    assert "may not drive on lane '101_0' of edge '101'" in err and "the lane allows vip" in err
    assert main(new_raceway(tmp_path, "--keep-types", "highway.raceway", "--types",
                            str(RACEWAY / "osm_raceway.typ.xml"))) == 0
    track = load_scenario(tmp_path / "track")
    assert all(track.network().getLane(lane.lane_id).allows("passenger") for lane in track.route_geometry().lanes)
    assert check_scenario(track).network_matches_sources


def test_import_reports_the_types_it_dropped_and_takes_netconvert_options(tmp_path, capsys):
    assert main(["scenario", "new", "mw", "--osm", str(MOTORWAY / "osm_motorway.osm"), "--from", "101#0", "--to", "101#1",
                 "--netconvert-options=--geometry.remove", "--root", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "dropped: 1 way of type highway.footway: not roads for passenger (the type allows pedestrian)" in out
    scenario = load_scenario(tmp_path / "mw")
    assert "--geometry.remove" in scenario.sources.netconvert_options
    # --geometry.remove merges the motorway's two ways after the ramp into edge 101#1.
    assert scenario.route == ("101#0", "101#1") and not scenario.network().hasEdge("102")
    err = error_line(capsys, ["scenario", "new", "bad", "--osm", str(MOTORWAY / "osm_motorway.osm"), "--route", "102",
                              "--keep-vclass", "lorry", "--root", str(tmp_path)])
    assert "--keep-vclass: unknown vehicle class 'lorry'" in err and "passenger" in err


def test_check_and_campaign_loading_refuse_a_route_the_ego_may_not_use(tmp_path, capsys):
    folder = tmp_path / "vip_only"
    shutil.copytree(RACEWAY, folder)
    types = folder / "osm_raceway.typ.xml"
    types.write_text(types.read_text().replace('allow="vip passenger"', 'allow="vip"'))
    assert main(["scenario", "build", str(folder)]) == 0
    err = error_line(capsys, ["scenario", "check", str(folder), "--no-figure", "--out", str(tmp_path / "report")])
    assert "ego.route: the ego (vehicle class passenger) may not drive on lane '101_0' of edge '101'" in err
    campaign = tmp_path / "campaign.yaml"
    campaign.write_text("name: vip\nscenarios: [vip_only]\ncontrollers: [smc]\n")
    err = error_line(capsys, ["validate", str(campaign)])
    assert err.startswith(f"error: {campaign}: scenarios") and "may not drive on lane '101_0' of edge '101'" in err


def test_shipped_raceway_corners_and_motorway_curvature():
    # The hairpins are drawn with radius 15 m (a point every 20 degrees), the motorway's bends
    # with 1000 m and 800 m (a point every 50 m): the reference path's tightest radius must not
    # come out larger than the drawn one by more than 5 %, nor smaller by more than 10 %.
    track = load_scenario("osm_raceway").reference_path()
    tightest = 1.0 / np.max(np.abs(track.curvature))
    assert 0.9 * 15.0 < tightest < 1.05 * 15.0
    motorway = load_scenario("osm_motorway").reference_path()
    assert 0.9 / 800.0 < np.max(np.abs(motorway.curvature)) < 1.1 / 800.0


def test_cut_in_on_ice_brakes_at_the_friction_limit_and_blind_ego_collides():
    # The truck cuts in 40 m ahead closing at 10 m/s: a constant 1.25 m/s^2 would do, but the
    # IDM asks for 9.8 m/s^2 on a dry road (measured); on mu 0.3 it gets mu g = 2.943 m/s^2.
    scenario = dataclasses.replace(load_scenario("osm_motorway"), route_files=(DATA / "osm_motorway_cut_in.rou.xml",))
    sedan = vehicle_preset("rajamani_sedan")
    runs = {aware: run_cosim(RunConfig(scenario=scenario, controller="smc", vehicle=sedan, mu=0.3, traffic_aware=aware,
                                       speed=SpeedProfile(type="constant", speed=25.0),
                                       controller_model=ControllerModel(sedan, 1.0), duration=15.0))
            for aware in (True, False)}
    kpis = compute_kpis(runs[True].timeseries)
    assert runs[True].status == "ok", runs[True].message
    # At the limit, less the share of the small lateral acceleration on the straight.
    assert 0.3 * 9.81 * (1 - 1e-4) < kpis["max_abs_longitudinal_acceleration"] <= 0.3 * 9.81
    # The cap uses the lateral acceleration at the start of each step, the log pairs ax with ay
    # at its end: 1.0001 measured.
    assert kpis["max_friction_utilisation"] <= 1.001
    assert kpis["min_gap_to_leader"] > 5.0
    assert runs[False].status == "collision" and "with truck" in runs[False].message
