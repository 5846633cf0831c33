"""Built-in lateral controllers; importing :mod:`evaluator` first runs its numba cache guard."""

import evaluator  # noqa: F401  (evaluator.jit_cache, before any cached law here can load)
