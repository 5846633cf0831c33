"""Campaign throughput: the same campaign with ``--jobs 1`` and ``--jobs 2``, in one script.

The campaign is a small paper comparison: the three controllers on the full lap of
``paper_circuit`` with the paper's sensing and ``--seeds`` seeds of the sensor noise. Both
executions go through :func:`evaluator.campaign.runner.run_campaign` (``--jobs 1`` runs in
this process, ``--jobs 2`` on a pool of two worker processes, their start-up
included), each into a fresh output directory; the report is not built. Printed: the wall
time of each, the throughput in runs per minute and the ratio (target: at least 1.8
on 2 cores); with ``--dask`` also the same campaign on a Dask ``LocalCluster`` of two
workers (``execution: {mode: dask}``, the cluster's start included). The ``kpis.csv`` files
are also compared without their timing columns.
The ratio needs otherwise idle cores: the load average before each execution is printed.

Run: ``.venv/bin/python benchmarks/campaign_throughput.py [--seeds N] [--dask]``
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from evaluator.campaign.expand import expand
from evaluator.campaign.runner import run_campaign
from evaluator.campaign.schema import load_campaign
from evaluator.campaign.store import KPIS_FILE, TIMING_COLUMNS

CAMPAIGN = """\
name: throughput
scenarios: [paper_circuit]
controllers: [smc, ii, pbc_pi]
sensing: [estimated]
seeds: [{seeds}]
"""


def timed_run(file: Path, out_dir: Path, jobs: int) -> tuple[float, int]:
    """Wall time [s] of the campaign in ``file`` with ``jobs`` workers, and its run count."""
    campaign = load_campaign(file)
    specs = expand(campaign)
    started = time.perf_counter()
    outcome = run_campaign(campaign, specs, out_dir, jobs=jobs, progress=False)
    wall = time.perf_counter() - started
    if outcome.remaining or outcome.failed:
        raise SystemExit(f"--jobs {jobs}: {outcome.remaining} runs missing, {len(outcome.failed)} errors")
    return wall, outcome.total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per controller (default %(default)s)")
    parser.add_argument("--dask", action="store_true", help="also run on a Dask LocalCluster of 2 workers")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="lateval_throughput_") as folder:
        root = Path(folder)
        file = root / "throughput.yaml"
        file.write_text(CAMPAIGN.format(seeds=", ".join(str(seed) for seed in range(args.seeds))))
        walls = {}
        for jobs in (1, 2):
            print(f"load average before --jobs {jobs}: {os.getloadavg()[0]:.2f}")
            walls[jobs], runs = timed_run(file, root / f"jobs{jobs}", jobs)
            print(f"--jobs {jobs}: {runs} runs in {walls[jobs]:.1f} s ({60.0 * runs / walls[jobs]:.1f} runs/min)")
        print(f"throughput ratio jobs 2 / jobs 1: {walls[1] / walls[2]:.2f} (target >= 1.8 on 2 cores)")
        outputs = ["jobs2"]
        if args.dask:
            dask_file = root / "throughput_dask.yaml"
            dask_file.write_text(file.read_text() + "execution: {mode: dask}\n")
            print(f"load average before Dask: {os.getloadavg()[0]:.2f}")
            wall, runs = timed_run(dask_file, root / "dask", 2)
            print(f"Dask LocalCluster of 2 workers: {runs} runs in {wall:.1f} s; ratio to --jobs 1: {walls[1] / wall:.2f}")
            outputs.append("dask")
        reference = pd.read_csv(root / "jobs1" / KPIS_FILE).drop(columns=list(TIMING_COLUMNS))
        same = all(reference.equals(pd.read_csv(root / name / KPIS_FILE).drop(columns=list(TIMING_COLUMNS)))
                   for name in outputs)
        print(f"kpis.csv identical apart from timing columns: {same}")


if __name__ == "__main__":
    main()
