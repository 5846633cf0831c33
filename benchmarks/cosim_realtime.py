"""Real-time factor of the co-simulation against a bare SUMO loop, in the same process.

For each case the full loop (plant, actuator, sensors, controller, SUMO placement and
read-back, logging) runs the scenario; the bare loop steps SUMO on the same network and
traffic with the same seed and only places the ego along the reference path with
``moveToXY``. Printed: simulated time, wall time and real-time factor of both, and the ratio
of their wall times. Targets: ego-only at least 500x real time on one core; with
about 100 vehicles at most 1.3x the bare loop's time.

Run: ``.venv/bin/python benchmarks/cosim_realtime.py [--duration S] [--repeat N]``
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.cosim.session import SumoSession
from evaluator.scenario import load_scenario
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset

CASES = (("paper_circuit", False), ("highway_curves", True))
"""(scenario, with its traffic)."""


def full_loop(scenario, duration: float, traffic_aware: bool) -> tuple[float, float]:
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    config = RunConfig(scenario=scenario, controller="ii", vehicle=vehicle,
                       controller_model=ControllerModel(vehicle, 1.0), duration=duration,
                       traffic_aware=traffic_aware)
    started = time.perf_counter()
    result = run_cosim(config)
    wall = time.perf_counter() - started
    if result.status not in ("ok",):
        print(f"  (full loop ended with {result.status}: {result.message})")
    return result.sim_time, wall


def bare_loop(scenario, duration: float, step: float = 0.01) -> tuple[float, float]:
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    path = scenario.reference_path()
    speed = scenario.speed().follower(path)
    s = scenario.start_s()
    vx = speed.initial_speed(s)
    started = time.perf_counter()
    session = SumoSession(scenario.net_file, scenario.route_files, seed=0, step_length=step,
                          extra_options=scenario.sumo_options)
    session.start()
    session.add_ego(scenario.route, scenario.start_lane, scenario.start_position + vehicle.cg_to_front_bumper,
                    vehicle, vx)
    end = path.length - vehicle.cg_to_front_bumper - 1.0
    steps = 0
    while steps < round(duration / step) and s < end:
        x, y, heading = path.pose_at(s)
        session.place_ego(x, y, heading)
        session.advance()
        ax = speed.acceleration(steps * step, s, vx, step)
        s += vx * step + 0.5 * ax * step**2
        vx += ax * step
        steps += 1
    session.close()
    return steps * step, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per loop; the fastest counts")
    args = parser.parse_args()
    for name, with_traffic in CASES:
        scenario = load_scenario(name)
        if not with_traffic:
            scenario = dataclasses.replace(scenario, route_files=())
        full_loop(scenario, 1.0, with_traffic)  # compile and warm the caches
        full = min((full_loop(scenario, args.duration, with_traffic) for _ in range(args.repeat)), key=lambda r: r[1])
        bare = min((bare_loop(scenario, args.duration) for _ in range(args.repeat)), key=lambda r: r[1])
        print(f"{name} ({'with traffic' if with_traffic else 'ego only'}):")
        print(f"  full loop: {full[0]:.1f} s simulated in {full[1]:.3f} s = {full[0] / full[1]:.0f}x real time")
        print(f"  bare loop: {bare[0]:.1f} s simulated in {bare[1]:.3f} s = {bare[0] / bare[1]:.0f}x real time")
        print(f"  full / bare wall time per simulated second: {(full[1] / full[0]) / (bare[1] / bare[0]):.2f}")


if __name__ == "__main__":
    main()
