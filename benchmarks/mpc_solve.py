"""Cost of one MPC step at horizon 20 against one LQR step, in the same process.

Drives both controllers with the measurements of a SUMO-free run (20 m/s on a 100 m radius
curve, 0.3 m off the path, estimated sensing) recorded once, each measurement with the preview
the MPC asks for. Printed: median wall time of OSQP's solve alone (``info.solve_time``), of the
whole MPC step (discretisation, update, solve) and of the LQR step, and their ratio. Target:
one solve at horizon 20 at most 1 ms.

Run: ``.venv/bin/python benchmarks/mpc_solve.py [--steps N]``
"""

from __future__ import annotations

import argparse
import statistics
import time

from controllers.base import ControllerModel, Measurement, PathReference
from controllers.registry import create_controller
from evaluator.ego import InitialCondition
from evaluator.road.analytic import CirclePath
from evaluator.road.preview import preview
from evaluator.standalone import run_standalone
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset

SPEED, CURVATURE = 20.0, 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="control steps timed (default %(default)s)")
    args = parser.parse_args()
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    model = ControllerModel(vehicle, 1.0)
    series = run_standalone(controller="mpc", vehicle=vehicle, speed=SPEED, curvature=CURVATURE,
                            duration=args.steps * 0.01, sensing="estimated", initial=InitialCondition(lateral_offset=0.3))
    mpc, lqr = create_controller("mpc", model), create_controller("lqr", model)
    path = CirclePath(CURVATURE)
    inputs = []
    for row in series.itertuples():
        measurement = Measurement(row.t, row.vx, row.meas_yaw_rate, row.meas_beta, row.meas_lateral_error,
                                  row.meas_lateral_error_rate, row.meas_heading_error)
        inputs.append((measurement, PathReference(row.s, CURVATURE, preview(
            path, row.s, row.meas_lateral_error, row.meas_heading_error, mpc.preview_distances(row.vx),
            lambda s: SPEED))))
    mpc_times, solve_times, lqr_times = [], [], []
    for measurement, reference in inputs:
        started = time.perf_counter()
        mpc.step(measurement, reference, 0.01)
        mpc_times.append(time.perf_counter() - started)
        solve_times.append(mpc.last_solve_time)
        started = time.perf_counter()
        lqr.step(measurement, reference, 0.01)
        lqr_times.append(time.perf_counter() - started)
    solve, step, base = (statistics.median(t) * 1e3 for t in (solve_times, mpc_times, lqr_times))
    print(f"horizon {mpc.n}, {len(inputs)} steps: OSQP solve {solve:.3f} ms (target <= 1 ms), "
          f"MPC step {step:.3f} ms, LQR step {base:.4f} ms, MPC/LQR {step / base:.0f}x")


if __name__ == "__main__":
    main()
