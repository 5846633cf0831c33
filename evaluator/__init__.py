"""lateval: an open test bench for lateral (steering) control of automated cars.

``from evaluator import simulate, load_results`` gives the Python API (:mod:`evaluator.api`,
docs/API.md); it is imported on first use, so ``import evaluator`` stays cheap.
"""

from evaluator.jit_cache import guard_package_caches

__version__ = "0.1.0"

guard_package_caches()  # before any numba-cached function can be loaded (evaluator.jit_cache)

_API = ("simulate", "load_results")


def __getattr__(name: str):
    if name in _API:
        import importlib  # by name: the package root imports nothing of its own at import time

        return getattr(importlib.import_module("evaluator.api"), name)
    raise AttributeError(f"module 'evaluator' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
