"""Optional dependencies: the pip extras of ``pyproject.toml`` and the one-line error when a
feature needs one that is not installed."""

from __future__ import annotations

import importlib
from types import ModuleType

from evaluator.errors import ConfigError


def require(module: str, extra: str, feature: str) -> ModuleType:
    """Import ``module``, or raise a :class:`ConfigError` saying that ``feature`` needs the
    extra ``lateval[extra]``."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(f"{feature} needs {module.split('.')[0]}, which is not installed; "
                          f"install the extra: pip install 'lateval[{extra}]'") from None
