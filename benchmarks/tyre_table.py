"""Cost of a nonlinear plant step with the Magic Formula shape from its table and from the law.

The plant's packed parameters (``pack_params``) carry the shape tables of both axles
(:mod:`evaluator.vehicle.tyre_table`); with their piece counts set to 0 the same compiled
``advance`` evaluates the law itself (``sin(C atan(x - E (x - atan x)))``, as before the
tables). Both are timed in this process, alternating block by block, on two manoeuvres of the
default vehicle with its actuator, the command renewed every 10 plant steps (a 100 Hz
controller) inside a compiled loop: ``driving`` (20 m/s on mu 1, a 0.5 Hz sine steering
command of 0.03 rad: slips in the linear range, as on paper_circuit) and ``spinning`` (20 m/s
on mu 0.3, a 0.3 Hz sine of 0.08 rad: the car spins, both axles' slips pass the force peak and
the table's end, where the law is evaluated). Printed per manoeuvre: CPU ns per RK4 step (the
actuator's step included, as in a run), the median and the fastest of ``--blocks`` blocks of
one simulated second (1000 steps at 1 kHz) each way, the ratio of the medians, and the
largest difference of the two paths' states over the blocks relative to max(|state|, 1).

Run: ``.venv/bin/python benchmarks/tyre_table.py [--blocks N]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
from numba import njit

from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.integrators import advance
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset
from evaluator.vehicle.plants import NONLINEAR, P_PIECES_F, P_PIECES_R, STATE_SIZE, VY, pack_params

PLANT_DT = 1e-3
STEPS = 1000
CALL_STEPS = 10
"""Plant steps per ``advance`` call (a 100 Hz controller's tick at 1 kHz)."""

MANOEUVRES = {
    # name: (speed [m/s], friction [-], steering amplitude [rad], frequency [Hz])
    "driving": (20.0, 1.0, 0.03, 0.5),
    "spinning": (20.0, 0.3, 0.08, 0.3),
}


@njit
def one_second(x: np.ndarray, delta: float, t0: float, p: np.ndarray, vx: float, mu: float, amplitude: float,
               frequency: float, time_constant: float, rate_max: float, angle_max: float) -> float:
    """One simulated second from ``t0`` [s] in place on ``x``, the command renewed every
    ``CALL_STEPS`` plant steps (compiled: no Python call in the timed loop); the wheel angle
    at its end."""
    for call in range(STEPS // CALL_STEPS):
        command = amplitude * math.sin(2.0 * math.pi * frequency * (t0 + call * CALL_STEPS * PLANT_DT))
        delta, _ = advance(NONLINEAR, x, delta, command, vx, 0.0, mu, p, time_constant, rate_max, angle_max, PLANT_DT,
                           CALL_STEPS)
    return delta


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--blocks", type=int, default=40, help="simulated seconds timed each way (default 40)")
    args = parser.parse_args()
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    actuator = ActuatorParams.for_vehicle(vehicle)
    limits = (actuator.time_constant, actuator.rate_max, actuator.angle_max)
    tabled = pack_params(vehicle)
    law = tabled.copy()
    law[P_PIECES_F] = law[P_PIECES_R] = 0.0
    print(f"{vehicle.name}, {STEPS} RK4 steps of {PLANT_DT * 1e3:g} ms a block, {args.blocks} blocks each way, "
          f"CPU time; load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    for name, manoeuvre in MANOEUVRES.items():
        states = {"law": np.zeros(STATE_SIZE), "table": np.zeros(STATE_SIZE)}
        deltas = {"law": 0.0, "table": 0.0}
        times: dict[str, list[float]] = {"law": [], "table": []}
        worst = 0.0
        for p in (law, tabled):  # compile and warm up
            one_second(np.zeros(STATE_SIZE), 0.0, 0.0, p, *manoeuvre, *limits)
        for block in range(args.blocks):
            order = (("law", law), ("table", tabled)) if block % 2 == 0 else (("table", tabled), ("law", law))
            for key, p in order:
                start = time.process_time_ns()
                deltas[key] = one_second(states[key], deltas[key], float(block), p, *manoeuvre, *limits)
                times[key].append((time.process_time_ns() - start) / STEPS)
            scale = np.maximum(np.abs(states["law"]), 1.0)
            worst = max(worst, float(np.max(np.abs(states["table"] - states["law"]) / scale)))
        law_ns, table_ns = statistics.median(times["law"]), statistics.median(times["table"])
        print(f"{name:8s} (final vy {states['law'][VY]:+.3f} m/s): law {law_ns:6.1f} ns a step "
              f"(fastest {min(times['law']):6.1f}), table {table_ns:6.1f} ns (fastest {min(times['table']):6.1f}); "
              f"table / law {table_ns / law_ns:.3f}; largest state difference {worst:.1e}")


if __name__ == "__main__":
    main()
