"""The compiled inner loop (evaluator.segment) against the same laws called from Python."""

import dataclasses

import numpy as np
import pytest

from controllers.base import ControllerModel, Measurement
from controllers.compiled import compiled_law
from controllers.registry import create_controller
from controllers.smc import SMCGains, SuperTwistingSMC
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.ego import EgoVehicle, InitialCondition
from evaluator.scenario import load_scenario
from evaluator.scenario.scenario import FrictionProfile
from evaluator.sensing.sensors import SensorNoise, make_sensors
from evaluator.sensing.steering import wheel_angles_since
from evaluator.speed import SpeedProfile
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")
NOMINAL = ControllerModel(SEDAN, 1.0)
TIMING = ["controller_time"]


def cosim(controller, compiled, **overrides):
    scenario = dataclasses.replace(load_scenario("paper_circuit"), route_files=())
    fields = dict(scenario=scenario, controller=controller, vehicle=SEDAN, controller_model=ControllerModel(SEDAN, 0.9),
                  sensing="estimated", duration=6.0, seed=5, initial_lateral_offset=0.2, compiled=compiled)
    fields.update(overrides)
    return run_cosim(RunConfig(**fields))


@pytest.mark.parametrize("controller", ["smc", "ii", "pbc_pi", "stanley", "lqr"])
def test_compiled_loop_and_python_loop_give_the_same_time_series(controller):
    # The paper's sensing (delay, noise, Kalman filter), the nonlinear plant at 1 kHz, the
    # controller at 100 Hz and SUMO at 10 Hz: once in one compiled call per SUMO step, once with
    # the controller's Python class called every control step (as for a plug-in).
    compiled, python = cosim(controller, True), cosim(controller, False)
    assert compiled.status == python.status == "ok", (compiled.message, python.message)
    a, b = compiled.timeseries.drop(columns=TIMING), python.timeseries.drop(columns=TIMING)
    assert list(a.columns) == list(b.columns) and len(a) == len(b) == 601
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=0.0, atol=1e-12)  # nan and inf at the same places
    assert compiled.timeseries.controller_time.isna().all()  # compiled laws are not timed per call
    assert (python.timeseries.controller_time > 0).all()


def test_built_in_laws_are_compiled_and_plug_ins_are_not():
    smc = create_controller("smc", NOMINAL, {})
    assert compiled_law(smc) == smc.law_code

    class MySMC(SuperTwistingSMC):  # a user's subclass: its step may differ, so it runs from Python
        pass

    assert compiled_law(MySMC(NOMINAL, SMCGains())) is None


def test_pre_drawn_noise_and_compiled_sensing_equal_the_per_step_sensors():
    # The compiled loop draws the whole run's noise ahead and measures from its log; the Sensors
    # class draws once per measurement and keeps its own delay buffer. Fed the truth the loop
    # logged, with the same seed, the Sensors class must give the same measurements.
    path = load_scenario("paper_circuit").reference_path()
    noise = SensorNoise(yaw_rate_bias=0.002, delay=0.03)

    actuator = ActuatorParams.for_vehicle(SEDAN)

    def sensors():
        return make_sensors("estimated", noise, np.random.default_rng(11), 0.01, NOMINAL, "nonlinear", actuator, 0.001)

    ego = EgoVehicle(vehicle=SEDAN, plant_model="nonlinear", actuator=actuator,
                     controller=create_controller("ii", NOMINAL, {}), sensors=sensors(), path=path,
                     friction=FrictionProfile(default=1.0), speed=SpeedProfile(type="constant", speed=15.0).follower(path),
                     plant_dt=0.001, control_dt=0.01, initial=InitialCondition(s=5.0, lateral_offset=0.3),
                     log_rows=301)
    assert ego.compiled
    ego.run_ticks(0, 301, 0.01, last_tick=300)
    log = {name: ego.log[:ego.rows, i] for i, name in enumerate(ego.columns)}
    reference = sensors()
    reference.reset()
    for j in range(ego.rows):
        truth = Measurement(log["t"][j], log["vx"][j], log["yaw_rate"][j], log["beta"][j], log["lateral_error"][j],
                            log["lateral_error_rate"][j], log["heading_error"][j])
        measured = reference.measure(truth, log["steer"][j], log["heading_rate_ref"][j])
        for field in ("yaw_rate", "beta", "lateral_error", "lateral_error_rate", "heading_error"):
            assert getattr(measured, field) == pytest.approx(log[f"meas_{field}"][j], abs=1e-12), (j, field)
        reference.command(log["steer_cmd"][j])


def test_a_log_that_grows_gives_the_series_of_a_preallocated_one():
    # LOG_FULL: the log (and the pre-drawn noise) doubles, the packed arguments of the compiled
    # call are renewed, and the ticks go on from where they stopped
    path = load_scenario("paper_circuit").reference_path()

    def ego(rows):
        vehicle = EgoVehicle(vehicle=SEDAN, plant_model="nonlinear", actuator=ActuatorParams.for_vehicle(SEDAN),
                             controller=create_controller("smc", NOMINAL, {}),
                             sensors=make_sensors("estimated", SensorNoise(), np.random.default_rng(3), 0.01, NOMINAL,
                                                  "nonlinear", ActuatorParams.for_vehicle(SEDAN), 0.001),
                             path=path, friction=FrictionProfile(default=1.0),
                             speed=SpeedProfile(type="constant", speed=15.0).follower(path), plant_dt=0.001,
                             control_dt=0.01, initial=InitialCondition(s=5.0, lateral_offset=0.3), log_rows=rows)
        for k in range(0, 250, 10):  # SUMO's syncs every 0.1 s
            vehicle.run_ticks(k, 10, 0.01, last_tick=240)
        return vehicle

    grown, preallocated = ego(30), ego(241)
    assert grown.rows == preallocated.rows == 241 and len(grown.log) == 480  # 30 doubled four times
    np.testing.assert_array_equal(grown.log[:grown.rows], preallocated.log[:preallocated.rows])


def test_the_wheel_angles_the_car_knows_over_the_delay_are_the_plants():
    # The filter's wheel angles over the sensing delay come from the delayed angle and the
    # commands since, through the actuator's law; with that law the plant's (a 50 ms lag and
    # a rate limit that binds), they must give the wheel angles the plant logged: the angle
    # of step j - delay + 1 + i for the i-th, the first angle held at start-up.
    path = load_scenario("paper_circuit").reference_path()
    actuator = ActuatorParams(time_constant=0.05, rate_max=0.2, angle_max=SEDAN.steer_max)
    ego = EgoVehicle(vehicle=SEDAN, plant_model="nonlinear", actuator=actuator,
                     controller=create_controller("smc", NOMINAL, {}),
                     sensors=make_sensors("estimated", SensorNoise(), np.random.default_rng(3), 0.01, NOMINAL,
                                          "nonlinear", actuator, 0.001),
                     path=path, friction=FrictionProfile(default=1.0),
                     speed=SpeedProfile(type="constant", speed=15.0).follower(path), plant_dt=0.001,
                     control_dt=0.01, initial=InitialCondition(s=5.0, lateral_offset=0.5), log_rows=201)
    ego.run_ticks(0, 201, 0.01, last_tick=200)
    steer = ego.log[:ego.rows, ego.columns.index("steer")]
    commands = ego.log[:ego.rows, ego.columns.index("steer_cmd")]
    assert np.max(np.abs(np.diff(steer))) == pytest.approx(0.2 * 0.01, rel=1e-9)  # the rate limit binds
    delay = 3
    for j in range(ego.rows):
        since = np.empty(delay)
        start = max(j - delay, 0)
        wheel_angles_since(steer[start], commands[start:j], 10, 0.001, 0.05, 0.2, SEDAN.steer_max, since)
        expected = [steer[max(j - delay + 1 + i, 0)] for i in range(delay)]
        np.testing.assert_allclose(since, expected, rtol=0.0, atol=1e-12, err_msg=str(j))
