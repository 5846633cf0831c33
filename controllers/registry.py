"""Controllers by name: ``name -> (class, gains class)``. Duplicate names are errors.

A controller class is built as ``cls(model, gains)`` where ``gains`` is an instance of its
frozen gains dataclass. User plug-ins are modules that call :func:`register` with their own
pair when imported; :func:`load_plugins` imports them (campaigns list them under ``plugins``).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
from typing import Any, Callable, Sequence

from controllers.base import Controller, ControllerModel
from evaluator.errors import ConfigError

_REGISTRY: dict[str, tuple[Callable[..., Controller], type]] = {}


def register(name: str, cls: Callable[..., Controller], gains_cls: type) -> None:
    """Add a controller under ``name``; a second registration of the same name is an error."""
    _load_builtins()
    _add(name, cls, gains_cls)


def _add(name: str, cls: Callable[..., Controller], gains_cls: type) -> None:
    if name in _REGISTRY:
        raise ConfigError(f"controller {name!r} is already registered")
    if not dataclasses.is_dataclass(gains_cls):
        raise ConfigError(f"controller {name!r}: gains class must be a dataclass")
    _REGISTRY[name] = (cls, gains_cls)


def controller_names() -> list[str]:
    """Registered names, sorted."""
    _load_builtins()
    return sorted(_REGISTRY)


def _entry(name: str) -> tuple[Callable[..., Controller], type]:
    _load_builtins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ConfigError(f"unknown controller {name!r}; allowed: {', '.join(sorted(_REGISTRY))}") from None


def gains_class(name: str) -> type:
    """The gains dataclass of controller ``name``."""
    return _entry(name)[1]


def controller_class(name: str) -> Callable[..., Controller]:
    """The class (or factory) of controller ``name``, where its metadata lives
    (``uses_model``, ``preview_distances``)."""
    return _entry(name)[0]


def make_gains(name: str, overrides: dict[str, Any] | None = None) -> Any:
    """The gains of ``name`` with ``overrides``; unknown gain names are errors."""
    cls = gains_class(name)
    allowed = [f.name for f in dataclasses.fields(cls)]
    for key in overrides or {}:
        if key not in allowed:
            raise ConfigError(f"controller {name!r}: unknown gain {key!r}; allowed: {', '.join(allowed)}")
    return cls(**(overrides or {}))


def create_controller(name: str, model: ControllerModel, gains: dict[str, Any] | None = None) -> Controller:
    """Build controller ``name`` from its model of the car and gain overrides."""
    gains_obj = make_gains(name, gains)
    return _REGISTRY[name][0](model, gains_obj)


@functools.cache
def _load_builtins() -> None:
    """Register the paper's controllers and the Stanley baseline on first use (nothing
    happens at import time)."""
    from controllers import ii, pbc_pi, smc, stanley

    for module in (smc, ii, pbc_pi, stanley):
        _add(module.NAME, module.CONTROLLER, module.GAINS)


def load_plugins(modules: Sequence[str]) -> None:
    """Import user modules that call :func:`register` (e.g. ``my_lab.lqr``). Each module is
    imported once per process; an import failure is a ConfigError naming the module."""
    _load_builtins()
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception as error:  # any failure of user code at import is a bad input here
            raise ConfigError(f"controller plug-in {module!r} cannot be imported: {type(error).__name__}: {error}") from None
