"""Performance of runs and commands, before (a git revision) and after (this tree).

Every figure is measured for both trees in the same invocation, alternating, each tree in
its own processes (two versions of the package cannot share one), so both see the same
machine load; the load average is printed with the figures. Figures:

- ``ego``: paper_circuit without traffic, the paper's estimated sensing, nonlinear plant at
  1 kHz, controller at 100 Hz: the real-time factor of the simulated seconds of a whole
  ``evaluate run`` process, ``(sim(90 s run) - sim(10 s run)) / (wall(90 s) - wall(10 s))``,
  per built-in controller and for a plain-Python plug-in (``tests/plugins/proportional_plugin.py``);
  the same from the processes' CPU time, which the other users of the machine disturb less.
- ``traffic``: highway_curves (about 100 vehicles) for 60 s, ``ii`` with ideal sensing,
  traffic-aware (with the paper's sensing the ego meets the traffic before 60 s): one process
  times the evaluator's run and SUMO alone on the same network, traffic, step and seed
  without the ego.
- ``fixed``: the cost of a run that does not depend on its length, after a first run in the
  same process: ``T(1 s) - (T(11 s) - T(1 s)) / 10`` with T the run, its KPIs and the writing
  of its time series (medians of 3).
- ``help``: ``evaluate --help`` and ``evaluate run --help`` (best of 5 processes).
- ``jobs``: ``benchmarks/campaign_throughput.py`` (30 runs, ``--jobs 2`` against ``--jobs 1``;
  for this tree also on a Dask ``LocalCluster`` of two workers).

Run: ``.venv/bin/python benchmarks/performance.py --before REV [--only ego,traffic,...]``
(without ``--before``: this tree only).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TREE = Path(__file__).resolve().parents[1]
EGO_CASES = (("smc", ()), ("ii", ()), ("pbc_pi", ()), ("stanley", ()), ("pure_pursuit", ()), ("lqr", ()),
             ("test_proportional", ("--plugin", "proportional_plugin")))
"""(controller, extra `evaluate run` options); a controller the tree does not register is skipped."""
SIMULATED = re.compile(r"([0-9.]+) s simulated")
FIGURES = ("ego", "traffic", "fixed", "help", "jobs")


def environment(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": f"{tree}{os.pathsep}{tree / 'tests' / 'plugins'}"}


def timed(command: list[str], tree: Path, cwd: Path) -> tuple[float, float, str]:
    """(wall [s], CPU [s], standard output) of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=environment(tree), capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(command)} in {tree}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return wall, cpu, done.stdout


def evaluate_run(tree: Path, work: Path, controller: str, extra: tuple[str, ...], duration: float):
    """(wall [s], CPU [s], simulated [s], status line) of `evaluate run` on paper_circuit without traffic."""
    command = [sys.executable, "-m", "evaluator.cli", "run", "paper_circuit", "--controller", controller, *extra,
               "--sensing", "estimated", "--duration", str(duration), "--out", str(work / "run")]
    wall, cpu, out = timed(command, tree, work)
    line = out.strip().splitlines()[-1]
    return wall, cpu, float(SIMULATED.search(line).group(1)), line


def registered(tree: Path, work: Path) -> set[str]:
    _, _, out = timed([sys.executable, "-m", "evaluator.cli", "controllers", "--plugin", "proportional_plugin"],
                      tree, work)
    return {match.group(1) for match in re.finditer(r"^([A-Za-z0-9_]+)", out, re.MULTILINE)}


def ego_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    names = {label: registered(tree, work) for label, tree in trees.items()}
    for tree in trees.values():
        evaluate_run(tree, work, "smc", (), 1.0)  # fill the numba cache
    rows: dict[str, dict[str, str]] = {}
    for controller, extra in EGO_CASES:
        for label, tree in trees.items():
            if controller not in names[label]:
                rows.setdefault(controller, {})[label] = "not registered"
                continue
            short = evaluate_run(tree, work, controller, extra, 10.0)
            long = evaluate_run(tree, work, controller, extra, 90.0)
            simulated = long[2] - short[2]
            if simulated < 10.0:
                rows.setdefault(controller, {})[label] = f"n/a: {long[3].split(':', 1)[1].split(';')[0].strip()}"
                continue
            rows.setdefault(controller, {})[label] = (f"{simulated / (long[0] - short[0]):.0f}x wall, "
                                                      f"{simulated / (long[1] - short[1]):.0f}x CPU")
    return rows


MEASURE_TRAFFIC = """
import dataclasses, json, time
from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.cosim.session import SumoSession
from evaluator.scenario import load_scenario
from evaluator.vehicle.params import vehicle_preset
vehicle = vehicle_preset("rajamani_sedan")
scenario = load_scenario("highway_curves")
def config(duration):
    return RunConfig(scenario=scenario, controller="ii", vehicle=vehicle, traffic_aware=True,
                     controller_model=ControllerModel(vehicle, 1.0), duration=duration)
step = config(1.0).sumo_dt
def evaluator_run(duration):
    started = time.perf_counter()
    result = run_cosim(config(duration))
    return time.perf_counter() - started, result.status
def sumo_alone(duration):
    started = time.perf_counter()
    session = SumoSession(scenario.net_file, scenario.route_files, seed=0, step_length=step,
                          extra_options=scenario.sumo_options)
    session.start()
    for _ in range(round(duration / step)):
        session.advance()
    session.close()
    return time.perf_counter() - started
evaluator_run(1.0)
runs, alone = [], []
for _ in range(2):
    runs.append(evaluator_run(60.0)); alone.append(sumo_alone(60.0))
print(json.dumps({"step": step, "evaluator": min(r[0] for r in runs), "status": runs[0][1], "sumo": min(alone)}))
"""

MEASURE_FIXED = """
import dataclasses, json, statistics, tempfile, time
from pathlib import Path
from controllers.base import ControllerModel
from evaluator.cosim.loop import RunConfig, run_cosim
from evaluator.kpi import compute_kpis
from evaluator.scenario import load_scenario
from evaluator.trajectory import write_timeseries
from evaluator.vehicle.params import vehicle_preset
vehicle = vehicle_preset("rajamani_sedan")
scenario = dataclasses.replace(load_scenario("paper_circuit"), route_files=())
folder = Path(tempfile.mkdtemp())
def run(duration):
    started = time.perf_counter()
    result = run_cosim(RunConfig(scenario=scenario, controller="smc", vehicle=vehicle, sensing="estimated",
                                 controller_model=ControllerModel(vehicle, 1.0), duration=duration))
    compute_kpis(result.timeseries)
    write_timeseries(result.timeseries, folder / "series.csv.gz")
    return time.perf_counter() - started
run(1.0)
short, long = [], []
for _ in range(3):
    short.append(run(1.0)); long.append(run(11.0))
t1, t11 = statistics.median(short), statistics.median(long)
print(json.dumps({"fixed": t1 - (t11 - t1) / 10.0, "t1": t1, "t11": t11}))
"""


def measure(tree: Path, work: Path, code: str) -> dict:
    _, _, out = timed([sys.executable, "-c", code], tree, work)
    return json.loads(out.strip().splitlines()[-1])


def traffic_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    row = {}
    for label, tree in trees.items():
        m = measure(tree, work, MEASURE_TRAFFIC)
        row[label] = (f"{m['evaluator'] / m['sumo']:.2f}x SUMO alone ({m['evaluator']:.2f} s against "
                      f"{m['sumo']:.2f} s at a {m['step']} s step, {m['status']})")
    return {"highway_curves 60 s, evaluator / SUMO alone": row}


def fixed_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    row = {}
    for label, tree in trees.items():
        m = measure(tree, work, MEASURE_FIXED)
        row[label] = f"{1000 * m['fixed']:.0f} ms (1 s run {1000 * m['t1']:.0f} ms, 11 s run {1000 * m['t11']:.0f} ms)"
    return {"per-run fixed cost after the first run": row}


def help_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    rows: dict[str, dict[str, str]] = {}
    for argv in (["--help"], ["run", "--help"]):
        for label, tree in trees.items():
            best = min(timed([sys.executable, "-m", "evaluator.cli", *argv], tree, work)[0] for _ in range(5))
            rows.setdefault(f"evaluate {' '.join(argv)}", {})[label] = f"{best:.2f} s"
    return rows


def jobs_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    row = {}
    for label, tree in trees.items():
        script = tree / "benchmarks" / "campaign_throughput.py"
        _, _, out = timed([sys.executable, str(script), "--seeds", "10", *(["--dask"] if tree == TREE else [])],
                          tree, work)
        ratio = re.search(r"jobs 2 / jobs 1: ([0-9.]+)", out)
        walls = re.findall(r"--jobs (\d): (\d+) runs in ([0-9.]+) s", out)
        dask = re.search(r"Dask LocalCluster of 2 workers: (\d+) runs in ([0-9.]+) s; ratio to --jobs 1: ([0-9.]+)", out)
        row[label] = (f"{ratio.group(1)}x (" + ", ".join(f"--jobs {j}: {n} runs in {w} s" for j, n, w in walls)
                      + (f"; Dask LocalCluster of 2: {dask.group(2)} s, {dask.group(3)}x" if dask else "") + ")"
                      if ratio else "failed: " + out.strip()[-200:])
    return {"campaign --jobs 2 / --jobs 1": row}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", metavar="REV", help="git revision to compare against (default: none)")
    parser.add_argument("--only", default=",".join(FIGURES), help=f"comma-separated subset of {', '.join(FIGURES)}")
    args = parser.parse_args()
    wanted = args.only.split(",")
    with tempfile.TemporaryDirectory(prefix="lateval_perf_") as folder:
        work = Path(folder)
        trees = {}
        if args.before:
            before = work / "before"
            before.mkdir()
            archive = subprocess.run(["git", "-C", str(TREE), "archive", args.before], capture_output=True, check=True)
            subprocess.run(["tar", "-x", "-C", str(before)], input=archive.stdout, check=True)
            trees[f"before ({args.before})"] = before
        trees["after"] = TREE
        print(f"load average at the start: {os.getloadavg()[0]:.2f} (2 cores; others use the machine)")
        table: dict[str, dict[str, str]] = {}
        functions = {"ego": ego_figures, "traffic": traffic_figures, "fixed": fixed_figures, "help": help_figures,
                     "jobs": jobs_figures}
        for name in FIGURES:
            if name in wanted:
                table.update(functions[name](trees, work))
                print(f"{name} done, load average {os.getloadavg()[0]:.2f}", flush=True)
        labels = list(trees)
        print("\n| figure | " + " | ".join(labels) + " |\n| --- |" + " --- |" * len(labels))
        for figure, row in table.items():
            print(f"| {figure} | " + " | ".join(row.get(label, "") for label in labels) + " |")
        print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
