"""Guard against stale numba on-disk caches after a source edit in another module.

numba's cache (``@njit(cache=True)``) stores each compiled function in the ``__pycache__``
folder next to its source file (``*.nbi`` index, ``*.nbc`` code) and checks only the mtime
and size of *that* file. A compiled function that calls a compiled function of another
module (``evaluator.segment`` calls ``evaluator.sensing.estimation.kalman_step`` and the
controllers' laws) keeps the machine code of the old callee when only the callee's module
changes: after ``git pull`` or an edit, the stale kernel runs silently with the old law (this
gave NaN steering once).

:func:`invalidate_stale_caches` hashes (SHA-256) the path and bytes of every ``.py`` file
under the package roots holding compiled code and compares the digest with a stamp file in
the first root's ``__pycache__``; when they differ it removes every ``*.nbi``/``*.nbc`` in
the roots' ``__pycache__`` folders (all functions recompile once, a few seconds) and writes
the new stamp atomically (temporary file then :func:`os.replace`). :mod:`evaluator`'s
``__init__`` calls :func:`guard_package_caches` once at import, before any compiled function
can be loaded; :mod:`controllers` imports :mod:`evaluator` first, so it is covered too.

Concurrency: two processes starting together may both remove files; a missing cache file
only means a recompile (numba treats a vanished index or data file as a miss). Read-only
trees (site-packages): nothing can be removed or written, so the guard skips silently; there
``pip install`` rewrites every file, and numba's own per-file mtime check then invalidates
every cache. Caches redirected by ``NUMBA_CACHE_DIR`` are outside the roots and not handled.
Cost: one read of the ~120 source files and a hash, about 1-3 ms.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
from collections.abc import Sequence
from pathlib import Path

STAMP_NAME = "numba_sources.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_digest(roots: Sequence[Path]) -> str:
    """SHA-256 hex digest of the relative path and bytes of every ``.py`` file under ``roots``."""
    digest = hashlib.sha256()
    for root in roots:
        base = os.path.dirname(os.fspath(root))
        for folder, dirs, files in os.walk(root):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(f for f in files if f.endswith(".py")):
                path = os.path.join(folder, name)
                with open(path, "rb") as source:
                    digest.update(os.path.relpath(path, base).encode() + b"\0" + source.read() + b"\0")
    return digest.hexdigest()


def invalidate_stale_caches(roots: Sequence[Path]) -> bool:
    """Remove the numba cache files under ``roots`` if any ``.py`` file changed since the stamp.

    The stamp is ``roots[0]/__pycache__/numba_sources.sha256``. Returns True when the sources
    differ from the stamp (caches removed as far as permissions allow), False when unchanged.
    Never raises for unwritable folders or files removed meanwhile by another process.
    """
    roots = [Path(root) for root in roots]
    stamp = roots[0] / "__pycache__" / STAMP_NAME
    current = sources_digest(roots)
    try:
        if stamp.read_text() == current:
            return False
    except OSError:
        pass  # no stamp yet (fresh tree, or caches written before this guard): treat as changed
    for root in roots:
        for folder, dirs, files in os.walk(root):
            if os.path.basename(folder) != "__pycache__":
                continue
            for name in files:
                if name.endswith(CACHE_SUFFIXES):
                    try:
                        os.unlink(os.path.join(folder, name))
                    except OSError:
                        pass  # read-only, or already removed by a concurrent process
    temporary = stamp.with_name(f"{STAMP_NAME}.{os.getpid()}.tmp")
    try:
        stamp.parent.mkdir(exist_ok=True)
        temporary.write_text(current)
        os.replace(temporary, stamp)
    except OSError:  # read-only install: numba's own mtime check applies there
        try:
            temporary.unlink(missing_ok=True)
        except OSError:
            pass
    return True


def guard_package_caches() -> bool:
    """:func:`invalidate_stale_caches` for the installed ``evaluator`` and ``controllers``."""
    roots = [Path(__file__).resolve().parent]
    controllers = importlib.util.find_spec("controllers")  # locates without importing it
    if controllers is not None and controllers.submodule_search_locations:
        roots.extend(Path(p).resolve() for p in controllers.submodule_search_locations)
    return invalidate_stale_caches(roots)
