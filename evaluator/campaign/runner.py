"""Running a campaign: in this process, on a local process pool or on a Dask cluster.

:func:`run_campaign` opens the output directory (refusing one that holds another campaign),
skips the runs that already have a record (resume), executes the others on the chosen
backend and records each one as it finishes, with a progress bar on stderr (done/total,
runs that are not ``ok``, errors, ETA). Backends:

- ``jobs == 1``: in this process, one run after the other (libsumo is restarted per run).
- ``jobs > 1``: a :class:`concurrent.futures.ProcessPoolExecutor` of ``jobs`` worker
  processes (one libsumo each, reused for many runs), fed one run per free worker, so stopping
  leaves no queue of started-but-unwanted runs. The workers are forked from a fresh fork
  server that has imported the run code once (``spawn`` where there is no fork server), so
  starting and ending them is cheap; nothing of the campaign process is inherited.
- Dask: ``dask.distributed`` on the scheduler at an address, or on a local cluster of ``jobs``
  single-threaded worker processes. Workers must see the output directory at the same path
  and import the same packages and plug-ins.

Ctrl-C stops cleanly: pending runs are cancelled, runs in flight are abandoned (their worker
processes are ended), finished runs stay recorded and ``kpis.csv`` is rewritten; the
command exits with 130 and the same command resumes.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from evaluator.campaign.execute import error_row, execute_run
from evaluator.campaign.expand import RunSpec
from evaluator.campaign.values import Campaign
from evaluator.campaign.store import ResultStore
from evaluator.errors import SimulationError
from evaluator.extras import require

KPIS_REWRITE_INTERVAL = 1.0
"""Shortest time between two rewrites of ``kpis.csv`` during a campaign [s] (the records are
written at once; ``kpis.csv`` is always rewritten at the end)."""
DASK_CONNECT_TIMEOUT = 30.0
"""Seconds to wait for a Dask scheduler."""


@dataclass(frozen=True)
class Outcome:
    """What a campaign session did: ``total`` runs, ``executed`` now, ``resumed`` (recorded
    before), ``recorded`` (all recorded runs now), their ``status_counts``, the ``failed``
    runs as (run id, message) pairs in expansion order, and whether it was ``interrupted``."""

    total: int
    executed: int
    resumed: int
    recorded: int
    status_counts: dict[str, int]
    failed: tuple[tuple[str, str], ...]
    interrupted: bool

    @property
    def remaining(self) -> int:
        """Runs without a record."""
        return self.total - self.recorded


def default_jobs() -> int:
    """The number of worker processes when neither ``--jobs`` nor the campaign sets it."""
    return os.cpu_count() or 1


def _ignore_interrupts() -> None:
    """Pool worker initializer: Ctrl-C is handled by the campaign process alone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class InProcess:
    """Runs one after the other in this process."""

    def __enter__(self) -> "InProcess":
        return self

    def __exit__(self, *exc_info) -> None:
        return None

    def run(self, todo: list[RunSpec], out_dir: Path) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
        for spec in todo:
            yield spec, execute_run(spec, out_dir)


class ProcessPool:
    """A pool of ``jobs`` worker processes, one run per free worker."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self._before: set = set()
        self._executor: ProcessPoolExecutor | None = None

    def _start(self) -> ProcessPoolExecutor:
        if "forkserver" in multiprocessing.get_all_start_methods():
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload([execute_run.__module__])
        else:
            context = multiprocessing.get_context("spawn")
        return ProcessPoolExecutor(max_workers=self.jobs, mp_context=context, initializer=_ignore_interrupts)

    def __enter__(self) -> "ProcessPool":
        self._before = set(multiprocessing.active_children())
        self._executor = self._start()
        return self

    def __exit__(self, exc_type, *exc_info) -> None:
        if exc_type is None:
            self._executor.shutdown(wait=True)
            return
        self._executor.shutdown(wait=False, cancel_futures=True)
        for process in set(multiprocessing.active_children()) - self._before:  # this pool's workers
            process.terminate()
        for process in set(multiprocessing.active_children()) - self._before:
            process.join(timeout=5.0)

    def run(self, todo: list[RunSpec], out_dir: Path) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
        waiting = iter(todo)
        running: dict = {}

        def fill() -> None:
            for spec in waiting:
                running[self._executor.submit(execute_run, spec, out_dir)] = spec
                if len(running) == self.jobs:
                    return

        fill()
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            finished, broken = [], False
            for future in [f for f in running if f in done]:  # in submission order
                spec = running.pop(future)
                try:
                    finished.append((spec, future.result()))
                except BrokenProcessPool:
                    broken = True
                    finished.append((spec, error_row(spec, "a worker process died while this run was in flight "
                                                           "(a crash or a kill); rerun with --retry-errors", math.nan)))
            if broken:
                self._executor.shutdown(wait=False, cancel_futures=True)
                self._executor = self._start()
            fill()  # before the results are recorded, so that no worker waits for the records
            yield from finished


class DaskCluster:
    """Runs on a Dask cluster: the scheduler at ``scheduler``, or a local cluster of ``jobs``
    single-threaded worker processes when it is None."""

    def __init__(self, scheduler: str | None, jobs: int) -> None:
        self.scheduler = scheduler
        self.jobs = jobs
        self._client = None
        self._cluster = None
        self._futures: list = []

    def __enter__(self) -> "DaskCluster":
        distributed = require("dask.distributed", "dask", "running on Dask (--scheduler, execution.mode: dask)")
        Client, LocalCluster = distributed.Client, distributed.LocalCluster
        if self.scheduler is None:
            self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
            return self
        try:
            self._client = Client(self.scheduler, timeout=DASK_CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as error:
            raise SimulationError(f"cannot connect to the Dask scheduler at {self.scheduler}: {error}") from None
        return self

    def __exit__(self, exc_type, *exc_info) -> None:
        if exc_type is not None and self._futures:
            self._client.cancel(self._futures)
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def run(self, todo: list[RunSpec], out_dir: Path) -> Iterator[tuple[RunSpec, dict[str, Any]]]:
        from dask.distributed import as_completed

        specs = {}
        for spec in todo:
            future = self._client.submit(execute_run, spec, out_dir, pure=False, retries=0)
            specs[future.key] = spec
            self._futures.append(future)
        for future in as_completed(self._futures):
            spec = specs[future.key]
            try:
                row = future.result()
            except Exception as error:  # the task failed on the cluster (a worker lost, a pickling error)
                row = error_row(spec, f"the Dask task failed: {type(error).__name__}: {error}", math.nan)
            yield spec, row


def _progress(campaign: Campaign, total: int, done: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="run", desc=campaign.name, file=sys.stderr, dynamic_ncols=True,
                disable=not enabled, smoothing=0.05)


def run_campaign(campaign: Campaign, specs: tuple[RunSpec, ...], out_dir: Path, *, jobs: int | None = None,
                 scheduler: str | None = None, retry_errors: bool = False, progress: bool = True) -> Outcome:
    """Execute the runs of ``campaign`` that ``out_dir`` has no record of.

    Parameters
    ----------
    campaign, specs : the campaign and its expansion.
    out_dir : the output directory (created; refused when it holds another campaign).
    jobs : worker processes; default the campaign's ``execution.jobs``, else all cores.
    scheduler : a Dask scheduler address; with it (or ``execution.mode: dask``) the runs go
        to Dask.
    retry_errors : also run again the recorded runs whose status is ``error``.
    progress : show the progress bar on stderr.
    """
    execution = campaign.execution
    scheduler = scheduler or execution.scheduler
    mode = "dask" if scheduler is not None or execution.mode == "dask" else "local"
    jobs = jobs or execution.jobs or default_jobs()
    out_dir = Path(out_dir).resolve()
    store = ResultStore(out_dir, campaign, specs)
    store.check()
    backend = DaskCluster(scheduler, jobs) if mode == "dask" else ProcessPool(jobs) if jobs > 1 else InProcess()
    executed, resumed, interrupted, begun, bar = 0, 0, False, False, None
    try:
        with backend:
            store.begin({"mode": mode, "jobs": jobs, "scheduler": scheduler})
            begun = True
            if retry_errors:
                store.forget([run_id for run_id, row in store.rows.items() if row["status"] == "error"])
            todo = [spec for spec in specs if spec.run_id not in store.rows]
            resumed = len(specs) - len(todo)
            counts = store.status_counts()
            bar = _progress(campaign, len(specs), resumed, progress)
            bar.set_postfix_str(_postfix(counts))
            last_write = time.monotonic()
            for spec, row in backend.run(todo, out_dir):
                store.save(spec, row)
                executed += 1
                counts[row["status"]] = counts.get(row["status"], 0) + 1
                bar.set_postfix_str(_postfix(counts), refresh=False)
                bar.update()
                if time.monotonic() - last_write >= KPIS_REWRITE_INTERVAL:
                    store.write_kpis()
                    last_write = time.monotonic()
    except KeyboardInterrupt:  # the backend has stopped its workers on the way out
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
        if begun:
            store.finish(executed, interrupted)
    rows = [store.rows[spec.run_id] for spec in specs if spec.run_id in store.rows]
    return Outcome(total=len(specs), executed=executed, resumed=resumed, recorded=len(rows),
                   status_counts=store.status_counts(),
                   failed=tuple((row["run_id"], row["message"]) for row in rows if row["status"] == "error"),
                   interrupted=interrupted)


def _postfix(counts: dict[str, int]) -> str:
    return f"{sum(n for status, n in counts.items() if status != 'ok')} not ok, {counts.get('error', 0)} errors"
