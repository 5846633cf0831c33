"""``evaluate demo``: the three paper controllers on a SUMO-free road, with a KPI table.

A quick check that needs no network: a constant-curvature road (default 0.01 1/m, a 100 m
radius) at constant speed, starting 0.3 m off the path.
"""

from __future__ import annotations

import argparse

from typing import TYPE_CHECKING

from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset

if TYPE_CHECKING:
    import pandas as pd

DEMO_KPIS = ("max_abs_lateral_error", "rms_lateral_error", "max_abs_heading_error",
             "max_abs_steer", "rms_steer_rate", "steer_chattering_index")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demo", help="run the paper's three controllers on a SUMO-free curve")
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, help="vehicle preset (default %(default)s)")
    parser.add_argument("--plant", default="nonlinear", choices=("linear", "nonlinear"))
    parser.add_argument("--speed", type=float, default=20.0, help="speed [m/s] (default %(default)s)")
    parser.add_argument("--curvature", type=float, default=0.01, help="road curvature [1/m] (default %(default)s)")
    parser.add_argument("--mu", type=float, default=1.0, help="road friction (default %(default)s)")
    parser.add_argument("--duration", type=float, default=20.0, help="[s] (default %(default)s)")
    parser.set_defaults(handler=run_demo)


def demo_table(vehicle_name: str, plant: str, speed: float, curvature: float, mu: float,
               duration: float) -> pd.DataFrame:
    """One KPI row per registered controller."""
    import pandas as pd

    from controllers.registry import controller_names
    from evaluator.ego import InitialCondition
    from evaluator.kpi import compute_kpis
    from evaluator.standalone import run_standalone

    vehicle = vehicle_preset(vehicle_name)
    rows = {}
    for name in controller_names():
        series = run_standalone(controller=name, vehicle=vehicle, plant=plant, speed=speed,
                                curvature=curvature, mu=mu, duration=duration,
                                initial=InitialCondition(lateral_offset=0.3))
        kpis = compute_kpis(series)
        rows[name] = {key: kpis[key] for key in DEMO_KPIS}
    return pd.DataFrame.from_dict(rows, orient="index")


def run_demo(args: argparse.Namespace) -> int:
    table = demo_table(args.vehicle, args.plant, args.speed, args.curvature, args.mu, args.duration)
    print(f"vehicle {args.vehicle}, {args.plant} plant, {args.speed} m/s, curvature {args.curvature} 1/m, "
          f"mu {args.mu}, {args.duration} s from 0.3 m off the path")
    print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    return 0
