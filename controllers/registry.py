"""Controllers by name: ``name -> (class, gains class)``. Duplicate names are errors.

A controller class is built as ``cls(model, gains)`` where ``gains`` is an instance of its
frozen gains dataclass. User plug-ins are modules or ``.py`` files that call :func:`register`
with their own pair when imported; :func:`load_plugins` imports them (campaigns list them
under ``plugins``). A file plug-in's SHA-256 is recorded for each controller it registers
(:func:`plugin_digest`): it is part of those controllers' run identity.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

from controllers.base import Controller, ControllerModel
from evaluator.errors import ConfigError

_REGISTRY: dict[str, tuple[Callable[..., Controller], type]] = {}
_FILES: dict[Path, str] = {}
"""Plug-in files loaded in this process -> SHA-256 of the content loaded."""
_ORIGIN: dict[str, tuple[Path, str]] = {}
"""Controller name -> (plug-in file, its SHA-256) for controllers registered by a file."""
_loading: list[tuple[Path, str]] = []
"""(file, SHA-256) of the plug-in file being executed."""


def register(name: str, cls: Callable[..., Controller], gains_cls: type) -> None:
    """Add a controller under ``name``; a second registration of the same name is an error."""
    _load_builtins()
    _add(name, cls, gains_cls)


def _add(name: str, cls: Callable[..., Controller], gains_cls: type) -> None:
    reloading = bool(_loading) and name in _ORIGIN and _ORIGIN[name][0] == _loading[-1][0]
    if name in _REGISTRY and not reloading:
        raise ConfigError(f"controller {name!r} is already registered")
    if not dataclasses.is_dataclass(gains_cls):
        raise ConfigError(f"controller {name!r}: gains class must be a dataclass")
    _REGISTRY[name] = (cls, gains_cls)
    if _loading:
        _ORIGIN[name] = _loading[-1]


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
    """Register the paper's controllers and the Stanley, pure pursuit, LQR and MPC baselines on
    first use (nothing happens at import time)."""
    from controllers import ii, lqr, mpc, pbc_pi, pure_pursuit, smc, stanley

    for module in (smc, ii, pbc_pi, stanley, pure_pursuit, lqr, mpc):
        _add(module.NAME, module.CONTROLLER, module.GAINS)


def is_plugin_file(entry: str) -> bool:
    """True for a plug-in given as a ``.py`` file path, False for a module name."""
    return entry.endswith(".py")


def resolve_plugin(entry: str, base: Path | None = None) -> str:
    """``entry`` with a ``.py`` path made absolute (relative to the folder ``base``, default the
    current folder); module names unchanged. ConfigError when the file does not exist."""
    if not is_plugin_file(entry):
        return entry
    path = Path(entry).expanduser()
    if not path.is_absolute():
        path = (base or Path.cwd()) / path
    if not path.is_file():
        raise ConfigError(f"controller plug-in {entry!r}: no such file {str(path)!r}; allowed: a .py file "
                          f"(relative to {'the campaign file' if base else 'the current folder'}) or a module name")
    return str(path.resolve())


def load_plugins(entries: Sequence[str], base: Path | None = None) -> None:
    """Import the user plug-ins ``entries`` that call :func:`register`: module names
    (``my_lab.lqr``, imported once per process) and ``.py`` files (resolved by
    :func:`resolve_plugin`; executed again only when their content changed, replacing the
    controllers they registered). A failure is a ConfigError naming the plug-in."""
    _load_builtins()
    for entry in entries:
        try:
            if is_plugin_file(entry):
                _load_file(Path(resolve_plugin(entry, base)))
            else:
                importlib.import_module(entry)
        except ConfigError:
            raise
        except Exception as error:  # any failure of user code at import is a bad input here
            raise ConfigError(f"controller plug-in {entry!r} cannot be imported: {type(error).__name__}: {error}") from None


def _load_file(path: Path) -> None:
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if _FILES.get(path) == digest:
        return
    name = f"lateval_plugin_{path.stem}_{digest[:12]}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the file runs
    _loading.append((path, digest))
    try:
        spec.loader.exec_module(module)
    finally:
        _loading.pop()
    _FILES[path] = digest


def plugin_digest(name: str) -> str | None:
    """SHA-256 of the plug-in file that registered controller ``name`` (None: built in or
    from a module)."""
    origin = _ORIGIN.get(name)
    return origin[1] if origin else None
