"""Writing the files other tools read: atomically, with the user's umask, strict JSON.

- :func:`write_atomic` writes a temporary file in the target's folder, flushes it to disk and
  renames it over the target, so a process killed at any moment (or a full disk) leaves the
  target either complete or as it was. The file gets the permissions an ordinary ``open``
  would give it (``0666`` minus the umask), not ``mkstemp``'s ``0600``.
- :func:`strict_json` is JSON that every parser accepts: non-finite floats (NaN, +-inf)
  become ``null``.
- A failing write (disk full, read-only folder, no permission) raises :class:`WriteError`,
  which names the path; the CLI prints it on one line with its own exit code.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

TEMPORARY_SUFFIX = ".tmp"
"""Suffix of the temporary files of :func:`write_atomic` (removed on failure; a killed
process may leave one, which the campaign store deletes when it opens the folder)."""


class WriteError(Exception):
    """A file that could not be written: ``path`` and the operating system's ``reason``."""

    def __init__(self, path: str | Path, reason: str) -> None:
        super().__init__(str(path), reason)
        self.path = str(path)
        self.reason = reason

    def __str__(self) -> str:
        return f"cannot write {self.path}: {self.reason}"


@functools.lru_cache(maxsize=1)
def file_mode() -> int:
    """Permission bits of a new file: ``0666`` minus the process umask (read once)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_atomic(path: Path, content: str | bytes) -> None:
    """Write ``content`` (text as UTF-8) to ``path`` so that ``path`` is never seen half
    written. Raises :class:`WriteError` when the folder cannot take the file."""
    path = Path(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    temporary = None
    try:
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TEMPORARY_SUFFIX)
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fchmod(stream.fileno(), file_mode())
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError as error:
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)
        raise WriteError(path, error.strerror or str(error)) from None
    except BaseException:
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)
        raise


def make_folder(path: Path) -> None:
    """``mkdir -p path``; :class:`WriteError` when it cannot be created."""
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise WriteError(path, error.strerror or str(error)) from None


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (recursively)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(item) for item in value]
    return value


def strict_json(value: Any) -> str:
    """``value`` as indented strict JSON (RFC 8259) with a final newline: NaN and +-inf are
    written as ``null``; numpy scalars as their Python value."""
    return json.dumps(_finite(value), indent=2, allow_nan=False, default=_plain) + "\n"


def _plain(value: Any) -> Any:
    """numpy scalars and arrays (anything with ``tolist``) as plain Python values."""
    if hasattr(value, "tolist"):
        return _finite(value.tolist())
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")
