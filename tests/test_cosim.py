"""The co-simulation with libsumo on the shipped scenarios."""

import dataclasses
import math
import xml.etree.ElementTree as ElementTree

import numpy as np
import pandas as pd
import pytest
import sumolib

from controllers.base import ControllerModel
from evaluator import defaults
from evaluator.cli import main
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.ego import InitialCondition
from evaluator.errors import EvaluatorError
from evaluator.scenario import load_scenario
from evaluator.sensing.sensors import SensorNoise
from evaluator.speed import parse_speed_profile
from evaluator.standalone import run_standalone
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import vehicle_preset

from conftest import CATALOGUE

SEDAN = vehicle_preset("rajamani_sedan")
NOMINAL = ControllerModel(SEDAN, 1.0)
TIMING = ["controller_time"]


def run(scenario, controller="ii", **overrides):
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    fields = {"scenario": scenario, "controller": controller, "vehicle": SEDAN, "controller_model": NOMINAL}
    fields.update(overrides)
    return run_cosim(RunConfig(**fields))


def with_traffic(tmp_path, scenario_name, xml_body, **changes):
    """The scenario with its traffic replaced by ``xml_body`` (vTypes and vehicles)."""
    routes = tmp_path / "traffic.rou.xml"
    routes.write_text(f"<routes>{xml_body}</routes>")
    return dataclasses.replace(load_scenario(scenario_name), route_files=(routes,), **changes)


@pytest.mark.parametrize("name", CATALOGUE)
def test_ego_is_where_the_plant_says_on_every_scenario(name):
    scenario = load_scenario(name)
    duration = 20.0 if name == "highway_curves" else None
    result = run(scenario, duration=duration)
    assert result.status == "ok", result.message
    ts = result.timeseries
    assert len(ts) > 500
    assert ts.sumo_residual.max() < 0.01
    assert ts.sumo_speed_residual.abs().max() < 1e-6


def test_follower_brakes_for_the_ego_and_keeps_its_min_gap(tmp_path):
    # A car 40 m behind the ego wanting the same 20 m/s and not overtaking; the ego brakes to
    # 5 m/s after 4 s.
    scenario = with_traffic(tmp_path, "straight", """
        <vType id="car" length="4.5" minGap="2.5" sigma="0" speedDev="0" decel="4.5" maxSpeed="20"
               lcSpeedGain="0" lcKeepRight="0"/>
        <vehicle id="follower" type="car" depart="0" departPos="75" departLane="0" departSpeed="20">
            <route edges="st1"/></vehicle>""", start_position=120.0)
    speed = parse_speed_profile({"type": "time", "points": [[0, 20], [4, 20], [9, 5], [30, 5]],
                                 "max_deceleration": 3.0}, "test")
    result = run(scenario, speed=speed, duration=25.0)
    ts = result.timeseries
    assert result.status == "ok", result.message
    assert ts.vx.iloc[-1] == pytest.approx(5.0)
    gaps = ts.gap_follower.to_numpy()
    assert np.all(np.isfinite(gaps))  # the follower stays behind the ego all along
    assert gaps.min() >= 2.5 - 1e-6  # and never closer than its minGap
    # Had it not braked, at 20 m/s it would have closed the initial gap within 5 s of braking.
    assert gaps[-1] < gaps[0]


def test_cross_traffic_yields_at_urban_junction(tmp_path):
    fcd = tmp_path / "fcd.xml"
    scenario = load_scenario("urban_junction")
    result = run(scenario, fcd_file=fcd)
    assert result.status == "ok", result.message
    assert result.timeseries.collision.sum() == 0
    net = sumolib.net.readNet(str(scenario.net_file))
    cx, cy = net.getEdge(scenario.route[0]).getToNode().getCoord()
    ego_near, others = set(), []
    for step in ElementTree.parse(fcd).getroot().iter("timestep"):
        t = float(step.get("time"))
        for v in step.iter("vehicle"):
            near = math.hypot(float(v.get("x")) - cx, float(v.get("y")) - cy) < 35.0
            if v.get("id") == "ego":
                if near:
                    ego_near.add(t)
            elif near:
                others.append((t, float(v.get("speed"))))
    waiting = [speed for t, speed in others if t in ego_near and speed < 0.5]
    assert ego_near and waiting  # some cross traffic stood still near the junction while the ego passed


def test_forced_collision_ends_the_run_and_a_traffic_aware_ego_stops(tmp_path):
    scenario = with_traffic(tmp_path, "straight", """
        <vType id="car" length="4.5" minGap="2.5" sigma="0"/>
        <vehicle id="parked" type="car" depart="0" departPos="300" departLane="0" departSpeed="0">
            <route edges="st1"/><stop lane="st1_0" endPos="300" duration="1000"/></vehicle>""")
    crash = run(scenario, duration=30.0)
    assert crash.status == "collision", crash.message
    # Bumper to bumper: the parked car's rear at 300 - 4.5 m, the ego's front bumper at its
    # centre of gravity's lane position plus Lf and the front overhang.
    first = crash.timeseries.iloc[0]
    assert first.gap_leader == pytest.approx(295.5 - (first.s + SEDAN.cg_to_front_bumper), abs=1e-6)
    assert crash.timeseries.collision.iloc[-1] == 1.0
    careful = run(scenario, duration=30.0, traffic_aware=True)
    assert careful.status == "ok", careful.message
    assert careful.timeseries.vx.iloc[-1] < 0.1
    assert np.nanmin(careful.timeseries.gap_leader) > 1.0


def test_same_seed_same_numbers_other_seed_other_traffic():
    first = run("highway_curves", duration=8.0, seed=3).timeseries.drop(columns=TIMING)
    again = run("highway_curves", duration=8.0, seed=3).timeseries.drop(columns=TIMING)
    other = run("highway_curves", duration=8.0, seed=4).timeseries.drop(columns=TIMING)
    pd.testing.assert_frame_equal(first, again, check_exact=True)
    assert not np.array_equal(first.gap_leader.to_numpy(), other.gap_leader.to_numpy(), equal_nan=True)


@pytest.mark.parametrize("name, duration, first_windows", [
    ("highway_curves", 15.0, [("hw1", "hw2"), ("hw2",)]),  # hw1 is 380.7 m: the ego departs 318 m before its end
    ("urban_junction", None, None),  # cross traffic only (no leader), a junction on the route
    # the ego alone, from the start: c1.1 joins 30 m before the end of c1 (179.5 m), not 300 m
    ("paper_circuit", 40.0, [("c1", "c1.1"), ("c1.1",)])])
def test_the_route_window_gives_the_series_of_the_whole_route(name, duration, first_windows, monkeypatch):
    """SUMO has a window of the ego's route (moveToXY's matching scans every lane of it): the
    gaps, collisions, lanes and residuals are those of a run with the whole route. Between two
    moves of the window most syncs read only the ego's lane position."""
    import libsumo

    from evaluator.cosim import session

    windows, renewals = [], []
    set_route, route_index = libsumo.vehicle.setRouteID, libsumo.vehicle.getRouteIndex
    monkeypatch.setattr(libsumo.vehicle, "setRouteID", lambda vehicle, route: (
        windows.append(tuple(libsumo.route.getEdges(route))), set_route(vehicle, route)))
    monkeypatch.setattr(libsumo.vehicle, "getRouteIndex", lambda vehicle: renewals.append(1) or route_index(vehicle))
    windowed = run(name, duration=duration, traffic_aware=True)
    moves, evaluated, syncs = len(windows), len(renewals), round(windowed.sim_time / defaults.SUMO_DT)
    for bound in ("ROUTE_AHEAD", "ROUTE_AHEAD_ALONE", "ROUTE_BEHIND"):
        monkeypatch.setattr(session, bound, math.inf)
    whole = run(name, duration=duration, traffic_aware=True)
    assert windowed.status == whole.status == "ok", (windowed.message, whole.message)
    assert moves > 0 and len(windows) == moves  # the window moved; the whole route never did
    assert evaluated < syncs / 10  # measured: 4 evaluations in 150, 331 and 400 syncs
    if first_windows:
        assert windows[:len(first_windows)] == first_windows
    if name == "highway_curves":
        assert np.isfinite(windowed.timeseries.gap_leader).any() and np.isfinite(windowed.timeseries.gap_follower).any()
    pd.testing.assert_frame_equal(windowed.timeseries.drop(columns=TIMING), whole.timeseries.drop(columns=TIMING),
                                  check_exact=True)


@pytest.mark.parametrize("name", ["paper_circuit", "icy_patch"])
def test_on_split_edges_sumo_puts_the_ego_on_the_route_lane_at_its_front_bumper(name):
    """The edges of these scenarios are split (moveToXY costs per shape point of the ego's
    edge), joined by junction lanes of zero shape: placed every 2 m along the route 0.5 m left
    of the lane centre, the ego is on the lane that the route geometry has at its front
    bumper (never on a junction lane), and SUMO reports the pose it was given."""
    from evaluator.cosim.frames import cg_to_front_bumper
    from evaluator.cosim.session import SumoSession

    scenario = load_scenario(name)
    path, geometry = scenario.lane_path(), scenario.route_geometry()
    session = SumoSession(scenario.net_file, (), seed=0, step_length=defaults.SUMO_DT)
    session.start()
    seen, s = [], scenario.start_s()
    try:
        session.add_ego(scenario.route, scenario.start_lane, scenario.start_position + SEDAN.cg_to_front_bumper,
                        SEDAN, 20.0)
        while s < path.length - 10.0:
            x, y, yaw = path.pose_at(s, 0.5)
            session.place_ego(x, y, yaw)
            observation = session.step(20.0)
            front = path.project(observation.x, observation.y, yaw, s)
            lane = geometry.lane_at(float(path.route_s_at(front.s)))
            near_join = min(abs(front.s - lane.start), abs(front.s - lane.start - lane.length)) < 0.01
            assert observation.lane_id == lane.lane_id or near_join, (s, observation.lane_id, lane.lane_id)
            assert math.dist((observation.x, observation.y), cg_to_front_bumper(x, y, yaw, SEDAN.cg_to_front_bumper)) < 1e-6
            seen.append(observation.lane_id)
            s += 2.0
    finally:
        session.close()
    normal = [lane.lane_id for lane in geometry.lanes if not lane.internal]
    assert list(dict.fromkeys(seen)) == normal and len(normal) == len(scenario.route) > 2


def test_linear_plant_on_straight_equals_the_sumo_free_runner():
    actuator = ActuatorParams.ideal()
    cosim = run("straight", plant="linear", actuator=actuator, duration=10.0, initial_lateral_offset=0.3)
    assert cosim.status == "ok", cosim.message
    alone = run_standalone(controller="ii", vehicle=SEDAN, plant="linear", actuator=actuator, speed=20.0,
                           duration=10.0, initial=InitialCondition(lateral_offset=0.3))
    a, b = cosim.timeseries, alone
    assert len(a) == len(b)
    for column in ("lateral_error", "lateral_error_rate", "heading_error", "steer", "yaw_rate"):
        assert np.max(np.abs(a[column].to_numpy() - b[column].to_numpy())) < 1e-9, column


@pytest.mark.parametrize("controller", ["smc", "ii"])
def test_kalman_estimate_tracks_the_sideslip_on_paper_circuit(controller, record_property):
    result = run("paper_circuit", controller=controller, sensing="estimated")
    assert result.status == "ok", result.message
    ts = result.timeseries
    rms = float(np.sqrt(np.mean((ts.meas_beta - ts.beta) ** 2)))
    record_property("beta_rms_error_rad", rms)
    # The true sideslip reaches about 0.03 rad in the turns; the filter is within 0.004 rad RMS.
    assert ts.beta.abs().max() > 0.02
    assert rms < 0.004
    assert ts.lateral_error.abs().max() < 0.25


def test_pbc_pi_with_estimation_leaves_the_road_on_paper_circuit():
    """Finding: even with ke fixed at 1 and the gains that finish with ideal sensing, PBC-PI
    amplifies the sensors' 2 cm lateral-error noise by kP lam = 2.4 rad/m, so the steering
    rate saturates at the actuator's 0.8 rad/s and the car leaves the road; SMC and I&I,
    whose gain on e is about 0.16 rad/m, finish (test above)."""
    gains = {"k0": 0.0, "kP": 0.3, "kI": 0.3}
    assert run("paper_circuit", controller="pbc_pi", gains=gains).status == "ok"
    estimated = run("paper_circuit", controller="pbc_pi", gains=gains, sensing="estimated")
    assert estimated.status in ("left_road", "diverged")


def band_amplitude(s, e, shortest, longest, step=0.05):
    """Largest |value| [m] of the part of e(s) at wavelengths ``shortest`` to ``longest`` [m]
    (e resampled every ``step`` metres, band-passed by FFT)."""
    grid = np.arange(s[0], s[-1], step)
    values = np.interp(grid, s, e)
    frequencies = np.fft.rfftfreq(len(values), step)
    keep = (frequencies >= 1.0 / longest) & (frequencies <= 1.0 / shortest)
    return float(np.abs(np.fft.irfft(np.fft.rfft(values - values.mean()) * keep, len(values))).max())


def test_paper_controllers_on_paper_circuit_nominal_dry(record_property):
    """Our numbers (not the paper's simulator): SMC and I&I finish under 10 cm; PBC-PI with
    the paper's gains leaves the road, since its loop linearised at e = 0 is unstable
    (tests/test_analysis.py) and the ke schedule with the actuator's rate limit does not hold
    it; with ke fixed at 1 (k0 = 0) and kP = kI = 0.3 it finishes."""
    errors = {}
    for controller, gains in (("smc", {}), ("ii", {}), ("pbc_pi", {}), ("pbc_pi", {"k0": 0.0, "kP": 0.3, "kI": 0.3})):
        result = run("paper_circuit", controller=controller, gains=gains)
        label = controller + ("_ke1" if gains else "")
        errors[label] = (result.status, float(result.timeseries.lateral_error.abs().max()))
        record_property(f"{label}_max_abs_lateral_error_m", errors[label][1])
        if controller in ("smc", "ii"):  # to the route's end within 5 cm: no lane departure
            assert result.timeseries.lane_departure.max() == 0.0, label
        if label == "smc":
            # No chord ripple: against the lane polyline (3 m points) e(s) held 11.7 mm at 1-4 m wavelengths.
            ripple = band_amplitude(result.timeseries.s.to_numpy(), result.timeseries.lateral_error.to_numpy(), 1.0, 4.0)
            record_property("smc_lateral_error_1_to_4_m_wavelengths_m", ripple)
            assert ripple < 0.0015
    assert errors["smc"][0] == "ok" and errors["smc"][1] < 0.10
    assert errors["ii"][0] == "ok" and errors["ii"][1] < 0.10
    assert errors["pbc_pi"][0] in ("left_road", "diverged") and errors["pbc_pi"][1] > 0.25
    assert errors["pbc_pi_ke1"][0] == "ok" and errors["pbc_pi_ke1"][1] < 0.10


def test_icy_patch_too_fast_leaves_the_lane_and_is_reported():
    speed = parse_speed_profile({"type": "constant", "speed": 22.0}, "test")
    statuses = {c: run("icy_patch", controller=c, speed=speed) for c in ("smc", "ii")}
    for result in statuses.values():
        assert result.status in ("left_road", "diverged"), result.message
        assert len(result.timeseries) > 100
        assert result.timeseries.lane_departure.max() == 1.0
        assert result.timeseries.mu.min() == pytest.approx(0.2)
    slow = run("icy_patch", controller="ii")
    assert slow.status == "ok", slow.message


def test_rates_that_are_not_whole_multiples_are_reported():
    result = run("straight", duration=1.0, control_dt=0.015)
    assert result.status == "error" and "not a whole multiple" in result.message
    with pytest.raises(EvaluatorError, match="not a whole multiple"):
        run_cosim(RunConfig(scenario=load_scenario("straight"), controller="ii", vehicle=SEDAN,
                            controller_model=NOMINAL, plant_dt=0.003), raise_user_errors=True)


def test_sumo_failing_to_start_and_unplaceable_ego_are_one_line_errors():
    broken = dataclasses.replace(load_scenario("straight"), sumo_options=("--no-such-option",))
    with pytest.raises(EvaluatorError, match="SUMO failed to start"):
        run_cosim(RunConfig(scenario=broken, controller="ii", vehicle=SEDAN, controller_model=NOMINAL),
                  raise_user_errors=True)
    off_network = dataclasses.replace(load_scenario("straight"), route=("st1", "no_such_edge"))
    result = run(off_network, duration=1.0)
    assert result.status == "error" and "no_such_edge" in result.message
    # Placed 500 m off the road, the ego is on no lane from the start: a finding, not an error.
    far = run("straight", duration=1.0, initial_lateral_offset=500.0)
    assert far.status == "left_road" and len(far.timeseries) == 1


@pytest.mark.parametrize("argv, needle", [
    (["run", "no_such_road", "--controller", "ii"], "no_such_road"),
    (["run", "straight", "--controller", "ii", "--control-dt", "0.015"], "not a whole multiple"),
    (["run", "straight", "--controller", "ii", "--mu", "2"], "--mu must be in (0, 1.5]"),
    (["run", "straight", "--controller", "lqg"], "unknown controller 'lqg'"),
])
def test_cli_bad_run_input_is_one_line_and_exit_2(argv, needle, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_cli_run_writes_the_time_series_and_a_kpi_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "straight", "--controller", "smc", "--duration", "5", "--offset", "0.2",
                 "--out", str(out), "--fcd"]) == 0
    line = capsys.readouterr().out
    assert "straight smc seed 0: ok" in line and "max |e| 0.200 m" in line
    assert (out / "timeseries.parquet").is_file() and (out / "fcd.xml").is_file()
    assert main(["replay", str(out)]) == 0
    assert "--device.fcd-replay.files" in capsys.readouterr().out


def test_actuator_lag_with_sensing_delay_destabilises_the_paper_gains_at_30_mps():
    """Finding: on highway_curves (ego only) at 30 m/s with a 20 ms measurement delay, I&I with
    the paper's gains diverges behind the default 50 ms steering lag and finishes behind a
    20 ms lag (max |e| about 6 mm): the shipped friction_speed campaign's failures at 30 m/s
    come from this, on every friction."""
    scenario = dataclasses.replace(load_scenario("highway_curves"), route_files=())
    delay = SensorNoise(yaw_rate_std=0.0, lateral_error_std=0.0, heading_error_std=0.0, speed_std=0.0, delay=0.02)
    default = run(scenario, sensing="noisy", noise=delay, duration=40.0)
    assert default.status == "diverged", default.message
    quick = run(scenario, sensing="noisy", noise=delay, duration=40.0,
                actuator=ActuatorParams(0.02, SEDAN.steer_rate_max, SEDAN.steer_max))
    assert quick.status == "ok", quick.message
    assert quick.timeseries.lateral_error.abs().max() < 0.02
