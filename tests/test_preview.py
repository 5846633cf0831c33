"""Preview geometry against closed forms, and the preview a controller gets in the loop."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from controllers.base import SteeringCommand
from controllers.registry import register
from evaluator.errors import ConfigError
from evaluator.road.analytic import CirclePath, StraightPath
from evaluator.road.preview import preview, resolve_distances
from evaluator.road.reference_path import PolylinePath
from evaluator.standalone import run_standalone
from evaluator.vehicle.params import vehicle_preset

DISTANCES = (0.0, 2.5, 10.0, 30.0)


def _straight_closed_form(d, e, psi):
    """Issue 8: x = d cos(psi) - e sin(psi), y = -d sin(psi) - e cos(psi), heading -psi."""
    d = np.asarray(d)
    return d * math.cos(psi) - e * math.sin(psi), -d * math.sin(psi) - e * math.cos(psi)


@pytest.mark.parametrize("e, psi", [(0.4, 0.1), (-1.2, -0.3), (0.0, 0.5)])
def test_straight_road_preview_is_the_closed_form(e, psi):
    p = preview(StraightPath(), 50.0, e, psi, DISTANCES, lambda s: 20.0)
    x, y = _straight_closed_form(DISTANCES, e, psi)
    np.testing.assert_allclose(p.x, x, atol=1e-9)
    np.testing.assert_allclose(p.y, y, atol=1e-9)
    np.testing.assert_allclose(p.heading, -psi, atol=1e-12)
    np.testing.assert_array_equal(p.distance, DISTANCES)
    np.testing.assert_array_equal(p.curvature, 0.0)


def test_straight_polyline_at_an_angle_is_the_closed_form_to_a_centimetre():
    # A route's path built from points (not an analytic one), heading 30 degrees.
    angle = math.radians(30.0)
    points = [(t * math.cos(angle), t * math.sin(angle)) for t in np.linspace(0.0, 200.0, 41)]
    path = PolylinePath.from_points(points)
    e, psi = 0.35, -0.12
    p = preview(path, 60.0, e, psi, DISTANCES, lambda s: 20.0)
    x, y = _straight_closed_form(DISTANCES, e, psi)
    assert np.abs(p.x - x).max() < 0.01
    assert np.abs(p.y - y).max() < 0.01
    assert np.abs(p.heading + psi).max() < 0.01


def test_circle_preview_from_the_path_is_the_chord():
    radius = 80.0
    p = preview(CirclePath(1.0 / radius), 10.0, 0.0, 0.0, DISTANCES, lambda s: 15.0)
    angle = np.asarray(DISTANCES) / radius
    np.testing.assert_allclose(p.x, radius * np.sin(angle), atol=1e-9)
    np.testing.assert_allclose(p.y, radius * (1.0 - np.cos(angle)), atol=1e-9)
    np.testing.assert_allclose(p.heading, angle, atol=1e-12)
    np.testing.assert_allclose(p.curvature, 1.0 / radius)
    np.testing.assert_allclose(p.speed, 15.0)


def test_speed_is_the_target_at_each_point_ahead():
    p = preview(StraightPath(), 100.0, 0.0, 0.0, DISTANCES, lambda s: 0.1 * s)
    np.testing.assert_allclose(p.speed, 0.1 * (100.0 + np.asarray(DISTANCES)))


def test_bad_distances_are_config_errors_naming_the_controller():
    with pytest.raises(ConfigError, match="'mine': preview_distances must be finite and >= 0"):
        resolve_distances("mine", (5.0, -1.0), 10.0)
    with pytest.raises(ConfigError, match="'mine': preview_distances must be numbers"):
        resolve_distances("mine", ("far",), 10.0)
    np.testing.assert_array_equal(resolve_distances("mine", lambda v: (0.5 * v,), 20.0), [10.0])


@dataclass(frozen=True)
class _NoGains:
    pass


class _Recorder:
    """Steers straight and keeps what it was given."""

    diagnostic_names = ()
    seen = []

    def __init__(self, model, gains):
        pass

    def reset(self):
        pass

    def preview_distances(self, speed):
        return (0.0, speed)

    def step(self, measurement, reference, dt):
        self.seen.append((measurement, reference))
        return SteeringCommand(0.0, {})


register("test_preview_recorder", _Recorder, _NoGains)


def test_loop_preview_uses_the_sensed_pose_and_the_speed_schedule():
    _Recorder.seen.clear()
    run_standalone(controller="test_preview_recorder", vehicle=vehicle_preset("rajamani_sedan"), speed=20.0,
                   curvature=0.0, duration=0.5, sensing="noisy", seed=3)
    assert len(_Recorder.seen) == 51
    for meas, ref in _Recorder.seen:
        e, psi = meas.lateral_error, meas.heading_error
        x, y = _straight_closed_form(ref.preview.distance, e, psi)
        assert ref.preview.distance[1] == meas.vx  # the method of the measured speed
        np.testing.assert_allclose(ref.preview.x, x, atol=1e-9)
        np.testing.assert_allclose(ref.preview.y, y, atol=1e-9)
        np.testing.assert_allclose(ref.preview.heading, -psi, atol=1e-12)
