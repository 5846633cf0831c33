"""Cost of saving a run's time series: Parquet (the format) against the former gzip CSV.

A 90 s ``paper_circuit`` run (``ii``, default rates) is simulated once; its series is then
written ``--repeat`` times in each way, alternating, into a temporary folder, and the median
wall time of each is printed with their ratio and the file sizes. Target: at most
20 ms for the Parquet file of a 90 s run.

Run: ``.venv/bin/python benchmarks/timeseries_write.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import gzip
import statistics
import tempfile
import time
from pathlib import Path

from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.scenario import load_scenario
from evaluator.trajectory import read_timeseries, write_timeseries
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset


def gzip_csv(frame, path: Path) -> None:
    """The former format: level-1 gzip CSV, 17 significant digits."""
    with gzip.open(path, "wt", encoding="utf-8", newline="", compresslevel=1) as stream:
        frame.to_csv(stream, index=False, float_format="%.17g")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    result = run_cosim(RunConfig(scenario=load_scenario("paper_circuit"), controller="ii", vehicle=vehicle,
                                 controller_model=ControllerModel(vehicle, 1.0), duration=90.0))
    frame = result.timeseries
    print(f"series: {result.status}, {result.sim_time:.1f} s simulated, {frame.shape[0]} rows x {frame.shape[1]} columns")
    times: dict[str, list[float]] = {"parquet": [], "csv.gz": []}
    with tempfile.TemporaryDirectory() as folder:
        parquet, csv = Path(folder) / "run.parquet", Path(folder) / "run.csv.gz"
        for _ in range(args.repeat):
            started = time.perf_counter()
            write_timeseries(frame, parquet)
            times["parquet"].append(time.perf_counter() - started)
            started = time.perf_counter()
            gzip_csv(frame, csv)
            times["csv.gz"].append(time.perf_counter() - started)
        assert read_timeseries(parquet).equals(frame)
        sizes = {"parquet": parquet.stat().st_size, "csv.gz": csv.stat().st_size}
    for name, values in times.items():
        print(f"{name:8s} median {1e3 * statistics.median(values):6.1f} ms, min {1e3 * min(values):6.1f} ms, "
              f"{sizes[name] / 1024:.0f} kB")
    print(f"csv.gz / parquet write time: {statistics.median(times['csv.gz']) / statistics.median(times['parquet']):.1f}x")


if __name__ == "__main__":
    main()
