"""Body overlap and distance against hand-computed cases and shapely (an independent library),
and the co-simulation reporting a collision in the step the bodies first overlap."""

import dataclasses
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as st

from controllers.base import ControllerModel
from evaluator.cosim.bodies import Body, body_from_front, corners, distance, overlap
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.scenario import load_scenario
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")


def polygon(body):
    return shapely.Polygon(corners(body))


def test_hand_computed_cases():
    ego = Body(0.0, 0.0, 0.0, 4.0, 2.0)  # x in [-2, 2], y in [-1, 1]
    ahead = Body(7.0, 0.0, 0.0, 4.0, 2.0)  # x in [5, 9]: 3 m bumper to bumper
    assert not overlap(ego, ahead) and distance(ego, ahead) == pytest.approx(3.0)
    nose_in = Body(3.9, 0.5, 0.0, 4.0, 2.0)  # rear at 1.9 < 2: 0.1 m into the ego
    assert overlap(ego, nose_in) and distance(ego, nose_in) == 0.0
    touching = Body(4.0, 0.0, 0.0, 4.0, 2.0)
    assert not overlap(ego, touching) and distance(ego, touching) == pytest.approx(0.0, abs=1e-12)
    # A 2 x 2 square turned by 45 degrees (half diagonal sqrt(2)) right of the ego's front
    # face: its corner 0.25 m from x = 2.
    diamond = Body(2.0 + math.sqrt(2.0) + 0.25, 0.0, math.pi / 4, 2.0, 2.0)
    assert not overlap(ego, diamond) and distance(ego, diamond) == pytest.approx(0.25)
    # The same square at (3, 2): the projections on both ego axes overlap, only the square's
    # own axes separate; the ego's corner (2, 1) is (5 - sqrt(2) - 3) / sqrt(2) = sqrt(2) - 1
    # from the square's edge x + y = 5 - sqrt(2).
    corner_gap = Body(3.0, 2.0, math.pi / 4, 2.0, 2.0)
    assert not overlap(ego, corner_gap) and distance(ego, corner_gap) == pytest.approx(math.sqrt(2.0) - 1.0)


def test_front_bumper_to_centre():
    body = body_from_front(10.0, 5.0, math.pi / 2, 4.0, 1.8)
    assert (body.x, body.y) == pytest.approx((10.0, 3.0))


bodies = st.builds(Body, st.floats(-6, 6), st.floats(-6, 6), st.floats(-math.pi, math.pi),
                   st.floats(1.0, 12.0), st.floats(0.5, 3.0))


@settings(max_examples=400, deadline=None)
@given(a=bodies, b=bodies)
def test_overlap_and_distance_agree_with_shapely(a, b):
    pa, pb = polygon(a), polygon(b)
    area = pa.intersection(pb).area
    if area > 1e-9:
        assert overlap(a, b)
        assert distance(a, b) == 0.0
    elif not pa.intersects(pb):
        assert not overlap(a, b)
        assert distance(a, b) == pytest.approx(pa.distance(pb), abs=1e-9)


def parked_car_scenario(tmp_path, position):
    """The straight scenario with a 4.5 m car parked on the ego's lane, front bumper at ``position`` [m]."""
    routes = tmp_path / "traffic.rou.xml"
    routes.write_text(f"""<routes><vType id="car" length="4.5" minGap="2.5" sigma="0"/>
        <vehicle id="parked" type="car" depart="0" departPos="{position}" departLane="0" departSpeed="0">
            <route edges="st1"/><stop lane="st1_0" endPos="{position}" duration="1000"/></vehicle></routes>""")
    return dataclasses.replace(load_scenario("straight"), route_files=(routes,))


@pytest.mark.parametrize("sumo_dt", [0.01, 0.1])
def test_collision_is_reported_in_the_sync_step_the_bodies_first_overlap(tmp_path, sumo_dt):
    # The ego drives at 20 m/s into a car parked with its front bumper at 300 m on the same
    # lane of a straight road: its rear bumper is at 295.5 m, so the bodies first overlap at
    # the first SUMO sync (every sumo_dt) at which the ego's front bumper (centre of gravity +
    # Lf + front overhang) is past it; rows between syncs carry the last sync's columns.
    scenario = parked_car_scenario(tmp_path, 300.0)
    result = run_cosim(RunConfig(scenario=scenario, controller="ii", vehicle=SEDAN, sumo_dt=sumo_dt,
                                 controller_model=ControllerModel(SEDAN, 1.0), duration=30.0))
    ts = result.timeseries
    front = ts.s.to_numpy() + SEDAN.cg_to_front_bumper
    step = np.rint(ts.t.to_numpy() / sumo_dt)
    sync = np.isclose(ts.t.to_numpy(), step * sumo_dt, atol=1e-9)
    first = int(np.argmax(sync & (front > 295.5)))
    assert result.status == "collision" and "with parked" in result.message
    assert len(ts) == first + 1 and ts.collision.iloc[-1] == 1.0 and ts.collision.iloc[:-1].sum() == 0
    assert ts.gap_leader[sync].iloc[:-1].to_numpy() == pytest.approx(295.5 - front[sync][:-1], abs=1e-6)
    assert ts.gap_leader.iloc[-1] == 0.0
