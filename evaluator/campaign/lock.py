"""One campaign per output folder: an advisory lock on ``OUT/.lock``.

The lock is the operating system's (``flock``) on the open file, so it ends with its holder,
however the holder ends (a crash or SIGKILL included): a dead holder's lock is simply taken
by the next campaign. The file holds the holder's pid, host and start time (JSON) so that a
refused second campaign can say who holds the folder. The file itself is never replaced or
deleted (that would detach the lock from the name). On a network file system the lock is as
good as its ``flock`` emulation (NFSv4: yes).
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
from pathlib import Path

from evaluator.errors import ConfigError
from evaluator.files import WriteError, file_mode, make_folder, strict_json

LOCK_FILE = ".lock"


class FolderLock:
    """Holds ``folder``'s lock from ``__enter__`` to ``__exit__`` (the folder is created).

    Raises
    ------
    ConfigError
        When another process holds it: the message names its pid, host and start time.
    WriteError
        When the lock file cannot be created.
    """

    def __init__(self, folder: Path, started: str) -> None:
        self.path = Path(folder) / LOCK_FILE
        self.started = started
        self._fd: int | None = None

    def __enter__(self) -> "FolderLock":
        make_folder(self.path.parent)
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, file_mode())
        except OSError as error:
            raise WriteError(self.path, error.strerror or str(error)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise ConfigError(f"{self.path.parent}: in use by another campaign ({holder}); wait for it to end or "
                              f"choose another --out") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, strict_json({"pid": os.getpid(), "host": socket.gethostname(),
                                       "start": self.started}).encode(), 0)
        except OSError as error:
            os.close(fd)
            raise WriteError(self.path, error.strerror or str(error)) from None
        self._fd = fd
        return self

    def __exit__(self, *exc_info) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None


def _holder(fd: int) -> str:
    """Who holds the lock, from the lock file's content."""
    try:
        data = json.loads(os.pread(fd, 4096, 0).decode("utf-8"))
        return f"pid {data['pid']} on {data['host']}, started {data['start']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder not yet written"
