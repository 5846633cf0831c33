"""Fault injection on the campaign runner at random times (too long for the test suite).

    python benchmarks/campaign_faults.py [--trials 10] [--seed 0] [--tmpfs]

A 12-run campaign (``straight``, three controllers x four seeds of sensor noise, 2 s each,
``--jobs 2``) is run once uninterrupted as the reference. Then, ``--trials`` times each:

- **parent SIGKILL**: ``evaluate`` is killed at a random time while it runs (after a random
  number of records, 0 to 8 of 12, plus a random 0-0.5 s); the script checks that no process
  of its session is left 10 s later, resumes the campaign and compares;
- **worker SIGKILL**: a random worker process is killed at such a random time; the campaign
  must finish by itself with exit 0.

After each trial: every run recorded exactly once (``kpis.csv`` lists each run id once, in
expansion order, one record per run) and ``kpis.csv`` equal to the reference apart from the
timing columns. With ``--tmpfs`` (root only) a campaign also runs into a 256 kB tmpfs, which
fills up: one line on stderr and exit code 4 are expected. Prints the counts.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from evaluator.campaign.expand import expand  # noqa: E402
from evaluator.campaign.schema import load_campaign  # noqa: E402
from evaluator.campaign.store import KPIS_FILE, RUNS_DIR, TIMING_COLUMNS  # noqa: E402
from evaluator.exit_codes import ExitCode  # noqa: E402

CAMPAIGN = """\
name: faults_benchmark
scenarios: [straight]
controllers: [smc, ii, pbc_pi]
sensing: [noisy]
seeds: [0, 1, 2, 3]
duration: 2.0
"""


def evaluate(file: Path, out: Path, log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    return subprocess.Popen([sys.executable, "-m", "evaluator.cli", str(file), "--out", str(out), "--no-report",
                             "--jobs", "2"], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=open(log, "w"), env=env)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()


def session_processes(session: int) -> list[int]:
    return [int(n) for n in os.listdir("/proc") if n.isdigit() and (f := _stat(int(n))) is not None
            and int(f[3]) == session and f[0] != "Z"]


def workers(parent: int) -> list[int]:
    live = [pid for pid in session_processes(parent) if pid != parent]
    servers = [pid for pid in live if (f := _stat(pid)) and int(f[1]) == parent
               and b"forkserver" in Path(f"/proc/{pid}/cmdline").read_bytes()]
    return [pid for pid in live if (f := _stat(pid)) and int(f[1]) in servers]


def left_after(session: int, seconds: float) -> int:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and session_processes(session):
        time.sleep(0.1)
    return len(session_processes(session))


def random_moment(process: subprocess.Popen, out: Path, rng: random.Random, runs: int) -> bool:
    """Wait until ``out`` holds a random number of records (0 to ``runs`` - 4, so that runs
    are still in flight), then a random 0-0.5 s; False when the campaign ended first."""
    wanted = rng.randint(0, runs - 4)
    while process.poll() is None:
        folder = out / RUNS_DIR
        if (len(list(folder.glob("*.json"))) if folder.is_dir() else 0) >= wanted and workers(process.pid):
            time.sleep(rng.uniform(0.0, 0.5))
            return process.poll() is None
        time.sleep(0.02)
    return False


def same_results(out: Path, reference: pd.DataFrame, run_ids: list[str]) -> tuple[bool, bool]:
    """(every run exactly once, results equal to the reference apart from timing)."""
    kpis = pd.read_csv(out / KPIS_FILE)
    records = sorted(p.stem for p in (out / RUNS_DIR).iterdir() if p.suffix == ".json")
    once = list(kpis["run_id"]) == run_ids and records == sorted(run_ids)
    try:
        pd.testing.assert_frame_equal(kpis.drop(columns=list(TIMING_COLUMNS)), reference)
        equal = True
    except AssertionError:
        equal = False
    return once, equal


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tmpfs", action="store_true")
    parser.add_argument("--kill", choices=("parent", "worker", "both"), default="both", help="which kills to try")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    work = Path(tempfile.mkdtemp(prefix="lateval_faults_"))
    file = work / "campaign.yaml"
    file.write_text(CAMPAIGN)
    run_ids = [spec.run_id for spec in expand(load_campaign(file))]

    started = time.monotonic()
    process = evaluate(file, work / "reference", work / "reference.log")
    assert process.wait() == 0, (work / "reference.log").read_text()
    length = time.monotonic() - started
    reference = pd.read_csv(work / "reference" / KPIS_FILE).drop(columns=list(TIMING_COLUMNS))
    print(f"reference: {len(run_ids)} runs in {length:.1f} s (a shared, loaded machine)")

    counts = {"parent": [0, 0, 0, 0], "worker": [0, 0, 0, 0]}  # trials, exactly once, identical, no process left
    for trial in range(args.trials):
        if args.kill != "worker":
            parent_trial(file, work, trial, rng, reference, run_ids, counts)
        if args.kill != "parent":
            worker_trial(file, work, trial, rng, reference, run_ids, counts)
    for kind, (trials, once, equal, clean) in counts.items():
        print(f"{kind} SIGKILL: {trials} trials, every run exactly once in {once}, identical results in {equal}, "
              f"no process left in {clean}")
    if args.tmpfs:
        disk_full(file, work)


def parent_trial(file: Path, work: Path, trial: int, rng: random.Random, reference: pd.DataFrame,
                 run_ids: list[str], counts: dict[str, list[int]]) -> None:
    """Kill ``evaluate`` at a random moment, check for orphans, resume and compare."""
    out = work / f"parent_{trial}"
    process = evaluate(file, out, work / f"parent_{trial}.log")
    assert random_moment(process, out, rng, len(run_ids)), "the campaign ended before the kill"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    left = left_after(process.pid, 10.0)
    resumed = evaluate(file, out, work / f"parent_{trial}_resume.log")
    assert resumed.wait() == 0, (work / f"parent_{trial}_resume.log").read_text()
    once, equal = same_results(out, reference, run_ids)
    counts["parent"] = [a + b for a, b in zip(counts["parent"], (1, once, equal, left == 0))]
    print(f"parent SIGKILL {trial}: exactly once {once}, identical {equal}, processes left after 10 s: {left}")


def worker_trial(file: Path, work: Path, trial: int, rng: random.Random, reference: pd.DataFrame,
                 run_ids: list[str], counts: dict[str, list[int]]) -> None:
    """Kill a random worker at a random moment; the campaign must finish by itself."""
    out = work / f"worker_{trial}"
    process = evaluate(file, out, work / f"worker_{trial}.log")
    killed = workers(process.pid) if random_moment(process, out, rng, len(run_ids)) else []
    if killed:
        os.kill(rng.choice(killed), signal.SIGKILL)
    code = process.wait()
    once, equal = same_results(out, reference, run_ids) if code == 0 else (False, False)
    left = left_after(process.pid, 10.0)
    counts["worker"] = [a + b for a, b in zip(counts["worker"], (1, once, equal, left == 0))]
    print(f"worker SIGKILL {trial}: killed {'a worker' if killed else 'nothing (campaign over)'}, exit {code}, "
          f"exactly once {once}, identical {equal}, processes left: {left}")


def disk_full(file: Path, work: Path) -> None:
    """A campaign into a 256 kB tmpfs (root only): one line and the write-error exit code."""
    disk = work / "tmpfs"
    disk.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(disk)], check=True)
    try:
        process = evaluate(file, disk / "out", work / "tmpfs.log")
        code = process.wait()
        lines = (work / "tmpfs.log").read_text().strip().splitlines()
        print(f"disk full (256 kB tmpfs): exit {code} (expected {int(ExitCode.WRITE_ERROR)}), "
              f"{len(lines)} line(s): {lines}")
    finally:
        subprocess.run(["umount", str(disk)], check=True)


if __name__ == "__main__":
    main()
