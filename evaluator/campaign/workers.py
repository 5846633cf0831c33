"""Supervised worker processes: whatever a run does, the campaign records a status and goes on.

:class:`SupervisedPool` keeps ``jobs`` long-lived worker processes (also for ``--jobs 1``:
the campaign's own process never executes a run). Each worker runs one run at a time and is
reused from run to run, so imports and the numba cache load once per worker. The parent
watches every worker:

- **Hard wall-clock limit.** A run still in flight ``KILL_GRACE`` seconds after its
  ``time_limit`` (``execution.time_limit``) is ended with its worker, wherever it is stuck
  (a controller, a SUMO call, I/O): status ``timeout``, and a fresh worker takes the slot.
  (The co-simulation loop checks the same limit itself and ends such a run with its time
  series; the kill is for runs that never come back to the loop.)
- **Crash isolation.** A worker that dies (``os._exit``, a signal such as SIGSEGV, the
  out-of-memory killer's SIGKILL) takes only its own run with it. That run is run once more in
  a fresh worker (so a worker killed from outside changes no result); when it dies again it
  is recorded as ``error`` with the cause, e.g. "worker process died with signal 11 (SIGSEGV)
  during this run (in each of 2 fresh workers)". Runs in the other workers
  are not touched.
- **No orphans.** A worker asks the kernel to SIGKILL it when its parent dies (Linux
  ``prctl(PR_SET_PDEATHSIG)``) and also watches its parent's pid once a second, so a killed
  campaign leaves no process behind. Workers ignore SIGINT: a terminal's Ctrl-C reaches the
  campaign process, which ends them.

Workers are forked from a fork server that has imported the run code once (``spawn`` where
there is none); nothing of the campaign process (open files, the folder lock, threads) is
inherited.
"""

from __future__ import annotations

import collections
import ctypes
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from evaluator.campaign.execute import Executed, error_row, execute_run
from evaluator.campaign.expand import RunSpec
from evaluator.files import WriteError

KILL_GRACE = 2.0
"""Seconds a run may overrun its ``time_limit`` before its worker is killed [s]."""
PARENT_POLL = 1.0
"""How often a worker checks that its parent is alive [s]."""
STOP_WAIT = 5.0
"""How long an idle worker is given to exit when the pool closes, before it is killed [s]."""
ATTEMPTS = 2
"""How many times a run is started when its worker dies under it (the first death may be an
outside kill; the second is taken as the run's own)."""
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """Exit when the parent process dies: the kernel's parent-death signal where there is one
    (Linux), and a thread that compares the parent pid once a second everywhere."""
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass  # the watch thread below still applies

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(PARENT_POLL)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)


def _worker_main(connection: multiprocessing.connection.Connection) -> None:
    """Receive ``(spec, out_dir)`` tasks and send back ``("done", Executed)`` or
    ``("write_error", WriteError)``, until ``None`` or the end of the pipe."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = connection.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        spec, out_dir = task
        try:
            reply = ("done", execute_run(spec, out_dir))
        except WriteError as error:
            reply = ("write_error", error)
        connection.send(reply)


def _context() -> multiprocessing.context.BaseContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload([execute_run.__module__])
        return context
    return multiprocessing.get_context("spawn")


def death_cause(exitcode: int | None) -> str:
    """How a worker process ended, for the run's message: its signal or exit code."""
    if exitcode is not None and exitcode < 0:
        try:
            name = f" ({signal.Signals(-exitcode).name})"
        except ValueError:
            name = ""
        return f"died with signal {-exitcode}{name}"
    return f"exited with code {exitcode}"


@dataclass
class _Slot:
    """One worker process, its pipe and the run it is executing (None when idle)."""

    process: multiprocessing.process.BaseProcess
    connection: multiprocessing.connection.Connection
    spec: RunSpec | None = None
    started: float = 0.0

    @property
    def deadline(self) -> float:
        return self.started + self.spec.settings.limits.wall_time + KILL_GRACE

    def end(self) -> None:
        """Kill the process and reap it."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=STOP_WAIT)
        self.connection.close()


class SupervisedPool:
    """``jobs`` supervised worker processes, one run per free worker (see the module docstring)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self._context = None
        self._slots: list[_Slot] = []

    def __enter__(self) -> "SupervisedPool":
        self._context = _context()
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """End every worker: idle ones are asked to exit, busy ones (abandoned runs) killed."""
        for slot in self._slots:
            if slot.spec is None:
                try:
                    slot.connection.send(None)
                except OSError:
                    pass
        deadline = time.monotonic() + STOP_WAIT
        for slot in self._slots:
            if slot.spec is None:
                slot.process.join(timeout=max(0.0, deadline - time.monotonic()))
            slot.end()
        self._slots = []

    def _start_worker(self) -> _Slot:
        parent_end, child_end = self._context.Pipe()
        process = self._context.Process(target=_worker_main, args=(child_end,), name="lateval-worker", daemon=True)
        process.start()
        child_end.close()
        return _Slot(process, parent_end)

    def _replace(self, slot: _Slot) -> None:
        slot.end()
        self._slots[self._slots.index(slot)] = self._start_worker()

    def run(self, todo: list[RunSpec], out_dir: Path) -> Iterator[tuple[RunSpec, Executed]]:
        """Execute ``todo``, yielding each run with its result as it finishes (a crashed or
        stuck run too, with status ``error`` or ``timeout``). Raises the
        :class:`evaluator.files.WriteError` of a worker that could not write."""
        waiting = collections.deque(todo)
        deaths: dict[str, int] = {}
        while len(self._slots) < min(self.jobs, len(todo)):
            self._slots.append(self._start_worker())
        while waiting or any(slot.spec is not None for slot in self._slots):
            for index in range(len(self._slots)):
                while self._slots[index].spec is None and waiting:
                    slot, spec = self._slots[index], waiting.popleft()
                    try:
                        slot.connection.send((spec, out_dir))
                    except OSError:  # the idle worker has died: a fresh one takes the run
                        waiting.appendleft(spec)
                        self._replace(slot)
                        continue
                    slot.spec, slot.started = spec, time.monotonic()
            busy = [slot for slot in self._slots if slot.spec is not None]
            timeout = max(0.0, min(slot.deadline for slot in busy) - time.monotonic())
            ready = set(multiprocessing.connection.wait([s.connection for s in busy] + [s.process.sentinel for s in busy],
                                                        timeout=timeout))
            for slot in busy:
                spec = slot.spec
                if slot.connection in ready or slot.process.sentinel in ready:
                    reply = self._receive(slot)
                    if reply is not None:
                        slot.spec = None
                        kind, payload = reply
                        if kind == "write_error":
                            raise payload
                        yield spec, payload
                        continue
                    slot.process.join(timeout=STOP_WAIT)
                    cause = death_cause(slot.process.exitcode)
                    deaths[spec.run_id] = deaths.get(spec.run_id, 0) + 1
                    self._replace_slot_of(slot)
                    if deaths[spec.run_id] < ATTEMPTS:
                        waiting.appendleft(spec)
                        continue
                    message = f"worker process {cause} during this run (in each of {ATTEMPTS} fresh workers)"
                    yield spec, Executed(error_row(spec, message, time.monotonic() - slot.started))
                elif time.monotonic() >= slot.deadline:
                    elapsed = time.monotonic() - slot.started
                    self._replace_slot_of(slot)
                    limit = spec.settings.limits.wall_time
                    yield spec, Executed(error_row(spec, f"wall-clock limit {limit:g} s exceeded: the run did not "
                                                         f"return, its worker process was ended after {elapsed:.1f} s",
                                                   elapsed, status="timeout"))

    def _replace_slot_of(self, slot: _Slot) -> None:
        slot.spec = None
        self._replace(slot)

    @staticmethod
    def _receive(slot: _Slot) -> tuple[str, Any] | None:
        """The worker's reply, None when the worker died without one."""
        try:
            if slot.connection.poll():
                return slot.connection.recv()
        except (EOFError, OSError):
            pass
        return None
