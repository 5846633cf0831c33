"""Cost of saving a run's time series: this tree's Parquet writer, its parts, and the former one.

A 90 s ``paper_circuit`` run (``ii``, default rates) is simulated once; its series is then
written ``--repeat`` times, each way in turn, into a temporary folder (``--dir``: the folder
to write in, since the cost of ``fsync`` depends on the file system). Printed: the median
wall and CPU time of

- ``write_timeseries``: the whole writer (encode, SHA-256, atomic write with ``fsync``);
- its parts: ``encode`` (the Parquet bytes), ``sha256``, ``write+fsync`` (``write_atomic``:
  temporary file, ``fsync``, rename) and, for comparison only, the same bytes written
  without ``fsync`` (the writer always syncs: a record's digest must name a file that
  survives a crash);
- ``former``: the former writer (``pyarrow.Table.from_pandas``, dictionary encoding and
  statistics on, zstd), encode + SHA-256 + the same atomic write.

Target: at most 20 ms for the whole writer on a 90 s run.

Run: ``.venv/bin/python benchmarks/timeseries_write.py [--repeat N] [--dir DIR]``
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import tempfile
import time
from pathlib import Path

from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.files import write_atomic
from evaluator.scenario import load_scenario
from evaluator.trajectory import (SCHEMA_KEY, TIMESERIES_SCHEMA_VERSION, read_timeseries,
                                  timeseries_bytes, write_timeseries)
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset


def former_bytes(frame) -> bytes:
    """The former encoding: a pandas-converted table, dictionaries and statistics on."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           SCHEMA_KEY: str(TIMESERIES_SCHEMA_VERSION).encode()})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    return sink.getvalue().to_pybytes()


def former_write(frame, path: Path) -> str:
    data = former_bytes(frame)
    write_atomic(path, data)
    return hashlib.sha256(data).hexdigest()


def plain_write(path: Path, data: bytes) -> None:
    with open(path, "wb") as stream:
        stream.write(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--dir", type=Path, default=None, help="folder to write in (default: a temporary folder)")
    args = parser.parse_args()
    vehicle = vehicle_preset(DEFAULT_VEHICLE)
    result = run_cosim(RunConfig(scenario=load_scenario("paper_circuit"), controller="ii", vehicle=vehicle,
                                 controller_model=ControllerModel(vehicle, 1.0), duration=90.0))
    frame = result.timeseries
    print(f"series: {result.status}, {result.sim_time:.1f} s simulated, {frame.shape[0]} rows x {frame.shape[1]} columns")
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        target, former, plain = Path(folder) / "run.parquet", Path(folder) / "former.parquet", Path(folder) / "plain"
        data = timeseries_bytes(frame)
        steps = {"write_timeseries": lambda: write_timeseries(frame, target),
                 "  encode": lambda: timeseries_bytes(frame),
                 "  sha256": lambda: hashlib.sha256(data).hexdigest(),
                 "  write+fsync": lambda: write_atomic(target, data),
                 "  (write without fsync)": lambda: plain_write(plain, data),
                 "former writer": lambda: former_write(frame, former)}
        wall: dict[str, list[float]] = {name: [] for name in steps}
        cpu: dict[str, list[float]] = {name: [] for name in steps}
        for _ in range(args.repeat):
            for name, step in steps.items():
                started, started_cpu = time.perf_counter(), time.process_time()
                step()
                wall[name].append(time.perf_counter() - started)
                cpu[name].append(time.process_time() - started_cpu)
        write_timeseries(frame, target)
        assert read_timeseries(target).equals(frame) and read_timeseries(former).equals(frame)
        sizes = {"write_timeseries": target.stat().st_size, "former writer": former.stat().st_size}
    for name in steps:
        size = f", {sizes[name] / 1024:.0f} kB" if name in sizes else ""
        print(f"{name:24s} median {1e3 * statistics.median(wall[name]):6.1f} ms wall, "
              f"{1e3 * statistics.median(cpu[name]):6.1f} ms CPU{size}")
    print(f"former / this writer, wall: {statistics.median(wall['former writer']) / statistics.median(wall['write_timeseries']):.1f}x")


if __name__ == "__main__":
    main()
