"""Running a campaign: on supervised local worker processes or on a Dask cluster.

:func:`run_campaign` takes the output folder's lock (one campaign per folder), opens the
folder (refusing one that holds another campaign), skips the runs that already have a valid
record (resume), executes the others on the chosen backend and records each one as it
finishes, with a progress bar on stderr when it is a terminal (done/total, runs that are not
``ok``, errors, ETA). Backends:

- local (any ``jobs``, 1 included): :class:`evaluator.campaign.workers.SupervisedPool`, whose
  workers are watched for hangs (``time_limit``) and crashes; the campaign process itself
  never executes a run, so no run can take it down.
- Dask: ``dask.distributed`` on the scheduler at an address, or on a local cluster of ``jobs``
  single-threaded worker processes. Workers must see the output directory at the same path
  and import the same packages and plug-ins.

SIGINT (Ctrl-C) and SIGTERM stop cleanly: the workers are ended (abandoning the runs in
flight), finished runs stay recorded, ``kpis.csv`` and the manifest are rewritten from the
records, and :class:`Outcome` says which signal stopped it (the CLI exits 130 or 143); the
same command resumes. With ``fail_fast`` the campaign stops the same way after the first run
with status ``error``.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

from evaluator.campaign.campaign import Campaign
from evaluator.campaign.execute import Executed, error_row, execute_run
from evaluator.campaign.expand import RunSpec
from evaluator.campaign.lock import FolderLock
from evaluator.campaign.store import ResultStore, utc_now
from evaluator.campaign.workers import SupervisedPool
from evaluator.errors import SimulationError
from evaluator.extras import require
from evaluator.files import WriteError

KPIS_REWRITE_INTERVAL = 1.0
"""Shortest time between two rewrites of ``kpis.csv`` during a campaign [s] (the records are
written at once; ``kpis.csv`` is always rewritten at the end)."""
DASK_CONNECT_TIMEOUT = 30.0
"""Seconds to wait for a Dask scheduler."""


@dataclass(frozen=True)
class Outcome:
    """What a campaign session did: ``total`` runs, ``executed`` now, ``resumed`` (recorded
    before), ``recorded`` (all recorded runs now), ``invalid`` (records set aside because they
    or their time series were damaged; those runs ran again), their ``status_counts``, the
    ``failed`` runs as (run id, message, traceback or None) in expansion order, the signal
    that ``interrupted`` it (None) and whether ``fail_fast`` stopped it."""

    total: int
    executed: int
    resumed: int
    recorded: int
    invalid: int
    status_counts: dict[str, int]
    failed: tuple[tuple[str, str, str | None], ...]
    interrupted: int | None
    stopped: bool

    @property
    def remaining(self) -> int:
        """Runs without a record."""
        return self.total - self.recorded


class Interrupted(BaseException):
    """SIGINT or SIGTERM reached the campaign process (``signum``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _StopOnSignals:
    """Turns the first SIGINT or SIGTERM into :class:`Interrupted` and ignores the ones that
    follow while the campaign closes; restores the previous handlers on exit. Only in the
    main thread (elsewhere signals cannot be handled and nothing changes)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __enter__(self) -> "_StopOnSignals":
        self._previous = {}
        if threading.current_thread() is threading.main_thread():
            self._previous = {signum: signal.signal(signum, self._raise) for signum in self.SIGNALS}
        return self

    def _raise(self, signum: int, frame) -> None:
        for other in self.SIGNALS:
            signal.signal(other, signal.SIG_IGN)
        raise Interrupted(signum)

    def __exit__(self, *exc_info) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


def default_jobs() -> int:
    """The number of worker processes when neither ``--jobs`` nor the campaign sets it."""
    return os.cpu_count() or 1


class DaskCluster:
    """Runs on a Dask cluster: the scheduler at ``scheduler``, or a local cluster of ``jobs``
    single-threaded worker processes when it is None. Without the ``[dask]`` extra it is a
    ConfigError at construction (before anything is written)."""

    def __init__(self, scheduler: str | None, jobs: int) -> None:
        self._distributed = require("dask.distributed", "dask", "running on Dask (--scheduler, execution.mode: dask)")
        self.scheduler = scheduler
        self.jobs = jobs
        self._client = None
        self._cluster = None
        self._futures: list = []

    def __enter__(self) -> "DaskCluster":
        Client, LocalCluster = self._distributed.Client, self._distributed.LocalCluster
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

    def run(self, todo: list[RunSpec], out_dir: Path) -> Iterator[tuple[RunSpec, Executed]]:
        from dask.distributed import as_completed

        specs, futures = {}, []
        for spec in todo:
            future = self._client.submit(execute_run, spec, out_dir, pure=False, retries=0)
            specs[future.key] = spec
            futures.append(future)
        self._futures.extend(futures)   # all of this session's, cancelled on an interruption
        for future in as_completed(futures):
            spec = specs[future.key]
            try:
                executed = future.result()
            except WriteError:
                raise
            except Exception as error:  # the task failed on the cluster (a worker lost, a pickling error)
                executed = Executed(error_row(spec, f"the Dask task failed: {type(error).__name__}: {error}", math.nan))
            yield spec, executed


def run_campaign(campaign: Campaign, specs: tuple[RunSpec, ...], out_dir: Path, *, jobs: int | None = None,
                 scheduler: str | None = None, retry_errors: bool = False, progress: bool = True,
                 fail_fast: bool = False,
                 more: Callable[[Mapping[str, Mapping[str, Any]]], Iterable[RunSpec]] | None = None) -> Outcome:
    """Execute the runs of ``campaign`` that ``out_dir`` has no valid record of.

    Parameters
    ----------
    campaign, specs : the campaign and its expansion.
    out_dir : the output directory (created; refused when it holds another campaign or
        another campaign is writing it).
    jobs : worker processes; default the campaign's ``execution.jobs``, else all cores.
    scheduler : a Dask scheduler address; with it (or ``execution.mode: dask``) the runs go
        to Dask.
    retry_errors : also run again the recorded runs whose status is ``error``.
    progress : show the progress bar on stderr.
    fail_fast : stop after the first run with status ``error``.
    more : for runs that depend on results (``evaluate envelope``): called with the rows of
        the recorded runs (run id -> ``kpis.csv`` row) whenever the runs asked for so far are
        recorded, it returns the next runs (already recorded ones are reused), or nothing to end.

    Raises
    ------
    ConfigError
        The folder holds another campaign or is in use (nothing written).
    WriteError
        A file could not be written (disk full, read-only folder); the campaign stopped.
    """
    execution = campaign.execution
    scheduler = scheduler or execution.scheduler
    mode = "dask" if scheduler is not None or execution.mode == "dask" else "local"
    jobs = jobs or execution.jobs or default_jobs()
    out_dir = Path(out_dir).resolve()
    store = ResultStore(out_dir, campaign, specs)
    store.check()
    executed, resumed, interrupted, stopped, begun, bar = 0, 0, None, False, False, None
    backend = DaskCluster(scheduler, jobs) if mode == "dask" else SupervisedPool(jobs)
    with _StopOnSignals(), FolderLock(out_dir, utc_now()):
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
                while True:
                    for spec, result in backend.run(todo, out_dir):
                        store.save(spec, result)
                        executed += 1
                        status = result.row["status"]
                        counts[status] = counts.get(status, 0) + 1
                        bar.set_postfix_str(_postfix(counts), refresh=False)
                        bar.update()
                        if fail_fast and status == "error":
                            stopped = True
                            break
                        if time.monotonic() - last_write >= KPIS_REWRITE_INTERVAL:
                            store.write_kpis()
                            last_write = time.monotonic()
                    chosen = () if more is None or stopped else more(store.rows)
                    if not chosen:
                        break
                    added = store.add(chosen)
                    if retry_errors:
                        store.forget([spec.run_id for spec in added if store.rows.get(spec.run_id, {}).get("status")
                                      == "error"])
                    todo = list({spec.run_id: spec for spec in chosen if spec.run_id not in store.rows}.values())
                    resumed += len(added) - len(todo)
                    bar.total = len(store.specs)
                    bar.update(len(added) - len(todo))
        except Interrupted as signalled:  # the backend has ended its workers on the way out
            interrupted = signalled.signum
        finally:
            if bar is not None:
                bar.close()
            if begun:
                store.finish(executed, interrupted is not None or stopped)
    rows = [store.rows[spec.run_id] for spec in store.specs if spec.run_id in store.rows]
    return Outcome(total=len(store.specs), executed=executed, resumed=resumed, recorded=len(rows),
                   invalid=len(store.invalid), status_counts=store.status_counts(),
                   failed=tuple((row["run_id"], row["message"], store.tracebacks.get(row["run_id"]))
                                for row in rows if row["status"] == "error"),
                   interrupted=interrupted, stopped=stopped)


def _progress(campaign: Campaign, total: int, done: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="run", desc=campaign.name, file=sys.stderr, dynamic_ncols=True,
                disable=not enabled, smoothing=0.05)


def _postfix(counts: dict[str, int]) -> str:
    return f"{sum(n for status, n in counts.items() if status != 'ok')} not ok, {counts.get('error', 0)} errors"
