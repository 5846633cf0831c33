"""Pure pursuit, LQR and MPC baselines against independent solutions."""

import dataclasses
import math

import control
import numpy as np
import pytest

from controllers.base import ControllerModel, Measurement, PathReference
from controllers.lqr import SPEED_GRID, LQRGains, gain_schedule
from controllers.registry import create_controller
from evaluator.ego import InitialCondition
from evaluator.road.analytic import CirclePath, StraightPath
from evaluator.road.preview import preview
from evaluator.standalone import run_standalone
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")
MODEL = ControllerModel(SEDAN, 1.0)


def _reference(controller, path, s, e, psi, vx):
    distances = controller.preview_distances(vx)
    return PathReference(s, path.curvature_at(s), preview(path, s, e, psi, distances, lambda s_ahead: vx))


@pytest.mark.parametrize("curvature", [0.02, -0.01, 0.005])
@pytest.mark.parametrize("vx", [5.0, 20.0])
def test_pure_pursuit_kinematic_steady_state_has_the_rear_axle_on_the_circle(curvature, vx):
    # Rear axle on the circle, heading tangent there: the kinematic bicycle holds the circle with
    # delta = atan(L / R) (signed), so pure pursuit must command exactly that.
    controller = create_controller("pure_pursuit", MODEL)
    path = CirclePath(curvature)
    angle = 0.3  # swept from the start [rad]
    rear_x, rear_y, heading = path.pose_at(angle / abs(curvature))
    x, y = rear_x + SEDAN.Lr * math.cos(heading), rear_y + SEDAN.Lr * math.sin(heading)
    point = path.project(x, y, heading)
    reference = _reference(controller, path, point.s, point.lateral_error, point.heading_error, vx)
    measurement = Measurement(0.0, vx, vx * curvature, 0.0, point.lateral_error, 0.0, point.heading_error)
    steer = controller.step(measurement, reference, 0.01).steer
    assert steer == pytest.approx(math.atan(SEDAN.wheelbase * curvature), abs=1e-9)
    # The rear axle 0.2 m outside the circle: the steer turns it back in.
    outward = -math.copysign(0.2, curvature)
    x2, y2 = x - outward * math.sin(heading), y + outward * math.cos(heading)
    point = path.project(x2, y2, heading)
    reference = _reference(controller, path, point.s, point.lateral_error, point.heading_error, vx)
    steer2 = controller.step(measurement._replace(lateral_error=point.lateral_error), reference, 0.01).steer
    assert abs(steer2) > abs(steer)


def _rajamani_model(vx):
    """Rajamani (2012) eq. (2.45) for the sedan, written out from the book's symbols."""
    m, iz, lf, lr = 1573.0, 2873.0, 1.1, 1.58
    caf = car = 80000.0  # per tyre
    a = np.array([[0, 1, 0, 0],
                  [0, -(2 * caf + 2 * car) / (m * vx), (2 * caf + 2 * car) / m, (-2 * caf * lf + 2 * car * lr) / (m * vx)],
                  [0, 0, 0, 1],
                  [0, -(2 * caf * lf - 2 * car * lr) / (iz * vx), (2 * caf * lf - 2 * car * lr) / iz,
                   -(2 * caf * lf**2 + 2 * car * lr**2) / (iz * vx)]])
    b = np.array([[0], [2 * caf / m], [0], [2 * caf * lf / iz]])
    return a, b


@pytest.mark.parametrize("vx", [5.0, 20.0, 30.0])
def test_lqr_closed_loop_poles_are_python_controls(vx):
    gains = LQRGains()
    k = gain_schedule(MODEL, gains)[list(SPEED_GRID).index(vx)]
    a, b = _rajamani_model(vx)
    q, r = gains.weights()
    _, _, expected = control.lqr(a, b, q, r)
    poles = np.linalg.eigvals(a - b @ k.reshape(1, 4))
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected), rtol=1e-8)


def test_lqr_steady_state_on_a_circle_is_the_feed_forward_result():
    # Rajamani (3.15): with the feed-forward, e -> 0 and psi_e -> -lr rho + lf m vx^2 rho / (Cr L)
    # (Cr the axle stiffness), on the linear plant with the controller's exact model.
    vx, rho = 20.0, 0.01
    series = run_standalone(controller="lqr", vehicle=SEDAN, plant="linear", actuator=ActuatorParams.ideal(),
                            speed=vx, curvature=rho, duration=15.0, initial=InitialCondition(lateral_offset=0.3))
    last = series.iloc[-1]
    expected_heading = -SEDAN.Lr * rho + SEDAN.Lf * SEDAN.m * vx**2 * rho / (SEDAN.Cr * SEDAN.wheelbase)
    assert abs(last.lateral_error) < 1e-4
    assert last.heading_error == pytest.approx(expected_heading, abs=1e-5)


def test_mpc_without_active_constraints_and_a_long_horizon_moves_as_the_lqr():
    vx, rho = 20.0, 0.01
    measurement = Measurement(0.0, vx, vx * rho + 0.02, 0.0, 0.1, 0.05, 0.01)
    lqr = create_controller("lqr", MODEL)
    expected = lqr.step(measurement, PathReference(0.0, rho), 0.01).steer
    # No rate limit in the controller's model, so no constraint is active; 1 s ahead (five times the
    # slowest closed-loop time constant, 0.2 s) in 1 ms steps
    # (the sampled cost differs from the LQR's integral by O(step)).
    free = ControllerModel(dataclasses.replace(SEDAN, steer_rate_max=1e3), 1.0)
    mpc = create_controller("mpc", free, {"horizon": 1000, "step": 0.001})
    reference = _reference(mpc, CirclePath(rho), 0.0, 0.1, 0.01, vx)
    command = mpc.step(measurement, reference, 0.01)
    assert abs(command.steer) < SEDAN.steer_max
    assert command.steer == pytest.approx(expected, abs=1e-3)


def test_mpc_never_exceeds_the_rate_limit_when_it_is_active():
    series = run_standalone(controller="mpc", vehicle=SEDAN, speed=20.0, curvature=0.0, duration=3.0,
                            initial=InitialCondition(lateral_offset=1.5))
    rate = np.abs(np.diff(series.steer_cmd.to_numpy())) / 0.01
    assert rate.max() == pytest.approx(SEDAN.steer_rate_max, rel=1e-3)  # active
    assert rate.max() <= SEDAN.steer_rate_max * (1 + 1e-6)
