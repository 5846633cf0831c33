"""Performance of runs and commands, before (a git revision) and after (this tree).

Every figure is measured for both trees in the same invocation, alternating, each tree in
its own processes (two versions of the package cannot share one), so both see the same
machine load; the load average is printed with the figures. Figures:

- ``ego``: paper_circuit without traffic, the paper's estimated sensing, nonlinear plant at
  1 kHz, controller at 100 Hz, per built-in controller (``pbc_pi`` also with the shipped stable gains, ``pbc_pi_margin``) and for a plain-Python plug-in
  (``tests/plugins/proportional_plugin.py``): the real-time factor of the simulated seconds,
  ``(sim(90 s run) - sim(10 s run)) / (T(90 s) - T(10 s))``, measured three ways:

  - *process*: ``T`` is a whole ``evaluate run`` process (start-up, imports, run, KPIs,
    Parquet file, run record). The 80 simulated seconds cost about 0.08 s, less than the
    start-up jitter of a 2 s process, so ``--pairs`` (default 7) pairs of processes are run,
    interleaved with the other tree's, the order within a pair alternating; the figure is
    the median over the pairs of the difference, with the factors of the differences'
    quartiles (the middle half of the pairs) and the number of pairs; from wall time and from
    the processes' CPU time (``getrusage(RUSAGE_CHILDREN)``: user + system, which the other
    users of the machine disturb less);
  - *in-process*: ``T`` is one call of the tree's own ``evaluate run`` entry point
    (``evaluator.cli.main``: the run, its KPIs, the Parquet file and the run record) after a
    warm-up run, ``--repeats`` (default 5) pairs split over three processes per tree, the
    trees alternating; median of the pairs' differences and the range of their factors;
  - *run only*: the same calls' own run time (the ``wall_time`` KPI of the run record, the
    co-simulation loop without the KPIs and the files), median and range.

  The CPU time of the 10 s processes themselves (median and range) is printed too: the
  start-up, imports and numba cache loading, that the process figure subtracts.

  Each figure also comes "by minima": the fastest long sample minus the fastest short one.
  Other users of the machine only add time, so under load that estimate is the steadier one
  (it assumes the least disturbed samples are about as undisturbed); on a quiet machine the
  two agree.
- ``traffic``: highway_curves (about 100 vehicles) for 60 s, ``ii`` with ideal sensing,
  traffic-aware (with the paper's sensing the ego meets the traffic before 60 s): a process
  times the evaluator's run (``run_cosim``) and SUMO alone on the same network, traffic, step
  and seed without the ego, in interleaved pairs (the order alternating) after a warm-up of
  each; two such processes per tree, the trees alternating, 8 pairs per tree in all. Printed:
  the median of the pairs' ratios with their range, the medians of the two times, and the
  ego's own cost (the difference of the medians) as a fraction of SUMO's, from wall time and
  from the process's CPU time; then where the run's CPU time goes (medians of 6 more runs per
  tree with SUMO's steps, ``moveToXY`` and the ticks between syncs timed: SUMO's steps against
  SUMO alone's, ``moveToXY``, the ticks, and the rest: per-sync queries, checks and the loop).
- ``fixed``: the cost of a run that does not depend on its length, after a first run in the
  same process: ``T(1 s) - (T(11 s) - T(1 s)) / 10`` with T the run, its KPIs and the writing
  of its time series (medians of 3).
- ``help``: ``evaluate --help`` and ``evaluate run --help`` (best of 5 processes).
- ``jobs``: ``benchmarks/campaign_throughput.py`` (30 runs, ``--jobs 2`` against ``--jobs 1``;
  for this tree also on a Dask ``LocalCluster`` of two workers).

Run: ``.venv/bin/python benchmarks/performance.py --before REV [--only ego,traffic,...]
[--controllers smc,ii,...] [--pairs 7] [--repeats 5]`` (without ``--before``: this tree only).
The ego figures take about 40 s per controller and tree with the defaults.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TREE = Path(__file__).resolve().parents[1]
EGO_CASES = (("smc", "smc", ()), ("ii", "ii", ()), ("pbc_pi", "pbc_pi", ()),
             ("pbc_pi_margin", "pbc_pi", ("--gain", "lam=0.5", "--gain", "kP=0.34", "--gain", "kI=0.34")),
             ("stanley", "stanley", ()), ("pure_pursuit", "pure_pursuit", ()), ("lqr", "lqr", ()),
             ("plug-in", "test_proportional", ("--plugin", "proportional_plugin")))
"""(label, controller, extra `evaluate run` options): pbc_pi_margin is the shipped stable variant
(controllers/pbc_pi.py MARGIN_GAINS), the plug-in tests/plugins/proportional_plugin.py. A case
whose controller or options the tree does not know is skipped."""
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


def run_argv(controller: str, extra: tuple[str, ...], duration: float, out: Path) -> list[str]:
    """`evaluate run` arguments of the ego-only case (paper_circuit, estimated sensing)."""
    return ["run", "paper_circuit", "--controller", controller, *extra, "--sensing", "estimated",
            "--duration", str(duration), "--out", str(out)]


def evaluate_run(tree: Path, work: Path, controller: str, extra: tuple[str, ...], duration: float):
    """(wall [s], CPU [s], simulated [s], status line) of one `evaluate run` process."""
    command = [sys.executable, "-m", "evaluator.cli", *run_argv(controller, extra, duration, work / "run")]
    wall, cpu, out = timed(command, tree, work)
    line = out.strip().splitlines()[-1]
    return wall, cpu, float(SIMULATED.search(line).group(1)), line


def registered(tree: Path, work: Path) -> set[str]:
    _, _, out = timed([sys.executable, "-m", "evaluator.cli", "controllers", "--plugin", "proportional_plugin"],
                      tree, work)
    return {match.group(1) for match in re.finditer(r"^([A-Za-z0-9_]+)", out, re.MULTILINE)}


MEASURE_IN_PROCESS = """
import contextlib, io, json, statistics, sys, time
from pathlib import Path
from evaluator.cli import main
argv = json.loads(sys.argv[1])
repeats = int(sys.argv[2])
def call(duration):
    args = [duration if a == "DURATION" else a for a in argv]
    wall, cpu = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        main(args)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    record = json.loads((Path(args[args.index("--out") + 1]) / "run.json").read_text())
    return wall, cpu, record["kpis"]["wall_time"], record["sim_time"], record["status"], record["message"]
call("1")
pairs = [(call("10"), call("90")) for _ in range(repeats)]
print(json.dumps(pairs))
"""


def _factor(simulated: float, costs: list[float]) -> str:
    """Real-time factor of the median cost, with the range of the samples' factors."""
    median = statistics.median(costs)
    if median <= 0:
        return "negative (noise)"
    factors = sorted(simulated / cost if cost > 0 else math.inf for cost in costs)
    return f"{simulated / median:.0f}x ({factors[0]:.0f}-{factors[-1]:.0f})"


def _minima_factor(simulated: float, shorts: list[float], longs: list[float]) -> str:
    """Real-time factor of the difference of the fastest long and the fastest short sample:
    the load of the machine only adds time, so each minimum is the least disturbed sample."""
    cost = min(longs) - min(shorts)
    return f"{simulated / cost:.0f}x by minima" if cost > 0 else "negative by minima (noise)"


def _paired_factor(simulated: float, costs: list[float]) -> str:
    """Real-time factor of the median of the pairs' cost differences, with the factors of
    their lower and upper quartiles (the middle half of the pairs; a difference at or below
    zero, a pair whose short process was the slower, gives "inf") and the number of pairs."""
    median = statistics.median(costs)
    if median <= 0:
        return f"negative (noise, {len(costs)} pairs)"
    low, _, high = statistics.quantiles(costs, n=4, method="inclusive") if len(costs) > 1 else (median,) * 3
    quartile = [f"{simulated / cost:.0f}" if cost > 0 else "inf" for cost in (high, low)]
    return f"{simulated / median:.0f}x (quartiles {quartile[0]}-{quartile[1]}, {len(costs)} pairs)"


def _failed(line: str) -> str:
    return f"n/a: {line.split(':', 1)[1].split(';')[0].strip()}"


def ego_figures(trees: dict[str, Path], work: Path, controllers: list[str], pairs: int,
                repeats: int) -> dict[str, dict[str, str]]:
    names = {label: registered(tree, work) for label, tree in trees.items()}
    options = {label: timed([sys.executable, "-m", "evaluator.cli", "run", "--help"], tree, work)[2]
               for label, tree in trees.items()}
    for tree in trees.values():
        evaluate_run(tree, work, "smc", (), 1.0)  # fill the numba cache
    rows: dict[str, dict[str, str]] = {}
    for case, controller, extra in EGO_CASES:
        if case not in controllers:
            continue
        label_of = case
        present = [label for label in trees if controller in names[label] and all(
            option in options[label] for option in extra if option.startswith("--"))]
        for label in trees:
            if label not in present:
                for kind in ("process", "in-process", "run only"):
                    rows.setdefault(f"ego {kind}: {label_of}", {})[label] = "not in this tree"
        samples: dict[str, list] = {label: [] for label in present}
        for pair in range(pairs):
            for label in present:
                # the order within a pair alternates, so that a drift of the load does not
                # always fall on the same side of the difference
                order = (10.0, 90.0) if pair % 2 == 0 else (90.0, 10.0)
                runs = {duration: evaluate_run(trees[label], work, controller, extra, duration) for duration in order}
                samples[label].append((runs[10.0], runs[90.0]))
        simulated_of = {}
        for label in present:
            short, long = samples[label][0]
            simulated = long[2] - short[2]
            if simulated < 10.0:
                for kind in ("process", "in-process", "run only"):
                    rows.setdefault(f"ego {kind}: {label_of}", {})[label] = _failed(long[3])
                continue
            simulated_of[label] = simulated
            figures = []
            for clock, name in ((1, "CPU"), (0, "wall")):
                shorts, longs = [a[clock] for a, _ in samples[label]], [b[clock] for _, b in samples[label]]
                figures.append(f"{name}: {_minima_factor(simulated, shorts, longs)}, "
                               f"{_paired_factor(simulated, [b - a for a, b in zip(shorts, longs)])}")
            rows.setdefault(f"ego process: {label_of}", {})[label] = "; ".join(figures)
            starts = [a[1] for a, _ in samples[label]]
            rows.setdefault(f"10 s process, CPU: {label_of}", {})[label] = (
                f"{statistics.median(starts):.2f} s ({min(starts):.2f}-{max(starts):.2f})")
        argv = run_argv(controller, extra, 0.0, work / "inproc")
        argv[argv.index("--duration") + 1] = "DURATION"
        calls: dict[str, list] = {label: [] for label in present}
        for share in (repeats // IN_PROCESS_ROUNDS + (i < repeats % IN_PROCESS_ROUNDS) for i in range(IN_PROCESS_ROUNDS)):
            for label in (label for label in present if share and label in simulated_of):
                _, _, out = timed([sys.executable, "-c", MEASURE_IN_PROCESS, json.dumps(argv), str(share)],
                                  trees[label], work)
                calls[label] += json.loads(out.strip().splitlines()[-1])
        for label in (label for label in present if label in simulated_of):
            pairs_of = calls[label]
            simulated = pairs_of[0][1][3] - pairs_of[0][0][3]
            figures = []
            for clock, name in ((1, "CPU"), (0, "wall")):
                shorts, longs = [a[clock] for a, _ in pairs_of], [b[clock] for _, b in pairs_of]
                figures.append(f"{name}: {_minima_factor(simulated, shorts, longs)}, "
                               f"{_factor(simulated, [b - a for a, b in zip(shorts, longs)])} median")
            rows.setdefault(f"ego in-process: {label_of}", {})[label] = "; ".join(figures)
            shorts, longs = [a[2] for a, _ in pairs_of], [b[2] for _, b in pairs_of]
            rows.setdefault(f"ego run only: {label_of}", {})[label] = (
                f"wall: {_minima_factor(simulated, shorts, longs)}, "
                f"{_factor(simulated, [b - a for a, b in zip(shorts, longs)])} median")
    return rows


IN_PROCESS_ROUNDS = 3
"""The in-process pairs of a tree (``--repeats``) are split over this many processes, the trees
alternating, so that both trees see the same load."""


TRAFFIC_REPEATS, TRAFFIC_ROUNDS = 4, 2
"""The traffic figure: TRAFFIC_ROUNDS processes per tree, the trees alternating, each timing
TRAFFIC_REPEATS interleaved pairs (evaluator run, SUMO alone; the order alternating), then 3
runs of each with SUMO's steps, moveToXY and the ticks between syncs timed (the parts; the
timing's own cost, about 1 us a call, stays out of the pairs)."""
MEASURE_TRAFFIC = """
import json, statistics, sys, time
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
step, seed = config(1.0).sumo_dt, config(1.0).seed
statuses = []
def evaluator_run():
    statuses.append(run_cosim(config(60.0)).status)
def sumo_alone():
    session = SumoSession(scenario.net_file, scenario.route_files, seed=seed, step_length=step,
                          extra_options=scenario.sumo_options)
    session.start()
    for _ in range(round(60.0 / step)):
        session.advance()
    session.close()
def timed(function):
    wall, cpu = time.perf_counter(), time.process_time()
    function()
    return time.perf_counter() - wall, time.process_time() - cpu
run_cosim(config(1.0)); sumo_alone()
pairs = []
for k in range(int(sys.argv[1])):
    if k % 2:
        alone = timed(sumo_alone); run = timed(evaluator_run)
    else:
        run = timed(evaluator_run); alone = timed(sumo_alone)
    pairs.append((run, alone))
import libsumo
from evaluator import ego
spent = {}
def timing(owner, name, label):
    function = getattr(owner, name, None)
    if function is None:  # a tree without it (run_synced came with the compiled loop)
        return
    def timed_call(*args):
        started = time.process_time()
        try:
            return function(*args)
        finally:
            spent[label] = spent.get(label, 0.0) + time.process_time() - started
    setattr(owner, name, timed_call)
timing(libsumo, "simulationStep", "steps")
timing(libsumo.vehicle, "moveToXY", "moveToXY")
timing(getattr(ego, "EgoVehicle", None), "run_synced", "ticks")
parts = []
for _ in range(3):
    spent.clear(); run = timed(evaluator_run)[1]; run_parts = dict(spent)
    spent.clear(); alone = timed(sumo_alone)[1]
    parts.append({"run": run, "alone": alone, "alone steps": spent.get("steps", 0.0), **run_parts})
print(json.dumps({"step": step, "status": sorted(set(statuses)), "pairs": pairs, "parts": parts}))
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


def traffic_parts(parts: list[dict[str, float]]) -> str:
    """Where the evaluator's run spends its CPU time beyond SUMO alone [ms per 60 s], medians
    of the timed runs: SUMO's steps (and alone), moveToXY, the ticks between syncs (the
    compiled segment and its call), the rest (SUMO's start and close as alone, per-sync
    queries, checks, the loop)."""
    def median(key: str) -> float:
        return 1000.0 * statistics.median(part.get(key, math.nan) for part in parts)
    run, alone, steps, alone_steps = median("run"), median("alone"), median("steps"), median("alone steps")
    if not steps:
        return "n/a"
    moved, ticks = median("moveToXY"), median("ticks")
    rest = run - steps - moved - (ticks if math.isfinite(ticks) else 0.0) - (alone - alone_steps)
    return (f"run {run:.0f} ms, alone {alone:.0f} ms: SUMO steps {steps:.0f} (alone {alone_steps:.0f}), moveToXY "
            f"{moved:.0f}, ticks between syncs " + (f"{ticks:.0f}" if math.isfinite(ticks) else "n/a")
            + f", queries, checks and loop {rest:.0f}")


def traffic_figures(trees: dict[str, Path], work: Path) -> dict[str, dict[str, str]]:
    pairs: dict[str, list] = {label: [] for label in trees}
    parts: dict[str, list] = {label: [] for label in trees}
    facts: dict[str, tuple] = {}
    for _ in range(TRAFFIC_ROUNDS):
        for label, tree in trees.items():
            _, _, out = timed([sys.executable, "-c", MEASURE_TRAFFIC, str(TRAFFIC_REPEATS)], tree, work)
            m = json.loads(out.strip().splitlines()[-1])
            pairs[label] += m["pairs"]
            parts[label] += m["parts"]
            facts[label] = (m["step"], "/".join(m["status"]))
    rows: dict[str, dict[str, str]] = {}
    for label in trees:
        for clock, name in ((0, "wall"), (1, "CPU")):
            runs = [run[clock] for run, _ in pairs[label]]
            alone = [sumo[clock] for _, sumo in pairs[label]]
            ratios = [run[clock] / sumo[clock] for run, sumo in pairs[label]]
            own = statistics.median(runs) - statistics.median(alone)
            rows.setdefault(f"highway_curves 60 s, evaluator / SUMO alone ({name})", {})[label] = (
                f"{statistics.median(ratios):.2f}x ({min(ratios):.2f}-{max(ratios):.2f}; {statistics.median(runs):.3f} s "
                f"against {statistics.median(alone):.3f} s at a {facts[label][0]} s step, {facts[label][1]}); "
                f"the ego's own cost {own / statistics.median(alone):.2f} of SUMO's")
        rows.setdefault("highway_curves 60 s, CPU per part (timed runs)", {})[label] = traffic_parts(parts[label])
    return rows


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
    parser.add_argument("--controllers", default=",".join(case[0] for case in EGO_CASES),
                        help="comma-separated ego cases (default: all)")
    parser.add_argument("--pairs", type=int, default=7, help="pairs of ego processes per tree (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=5,
                        help="pairs of in-process ego runs per tree (default %(default)s)")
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
        functions = {"ego": lambda t, w: ego_figures(t, w, args.controllers.split(","), args.pairs, args.repeats),
                     "traffic": traffic_figures, "fixed": fixed_figures, "help": help_figures, "jobs": jobs_figures}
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
