"""Where the shipped scenario catalogue and campaigns are.

The repository keeps them at its top, ``sumo_nets/`` and ``campaigns/`` beside the
``evaluator`` package; a wheel carries them inside the package as ``evaluator/_data/sumo_nets``
and ``evaluator/_data/campaigns`` (the mapping is in ``pyproject.toml``). The installed copy
is used when it exists, else the checkout's (an editable install or ``PYTHONPATH``).
"""

from __future__ import annotations

from pathlib import Path

from evaluator.errors import ConfigError

PACKAGE = Path(__file__).resolve().parent
INSTALLED_DATA = PACKAGE / "_data"
CAMPAIGN_SUFFIXES = (".yaml", ".yml")


def shipped(folder: str) -> Path:
    """The shipped data folder ``folder`` (``sumo_nets`` or ``campaigns``): inside the
    installed package, else at the top of the checkout."""
    installed = INSTALLED_DATA / folder
    return installed if installed.is_dir() else PACKAGE.parent / folder


def catalogue_root() -> Path:
    """The shipped scenario catalogue."""
    return shipped("sumo_nets")


def campaigns_root() -> Path:
    """The folder of the shipped campaigns."""
    return shipped("campaigns")


def shipped_campaigns() -> list[str]:
    """Names of the shipped campaigns (file names without ``.yaml``), sorted."""
    root = campaigns_root()
    return sorted(file.stem for file in root.iterdir() if file.suffix in CAMPAIGN_SUFFIXES) if root.is_dir() else []


def campaign_file(name_or_path: str | Path) -> Path:
    """A campaign file given as a path, or a shipped campaign given by its name (``quick``)."""
    path = Path(name_or_path)
    if path.is_file() or path.suffix in CAMPAIGN_SUFFIXES or len(path.parts) > 1:
        return path  # a path: the loader reports a missing file with its name
    for suffix in CAMPAIGN_SUFFIXES:
        if (campaigns_root() / (path.name + suffix)).is_file():
            return campaigns_root() / (path.name + suffix)
    raise ConfigError(f"campaign {str(name_or_path)!r}: no such file and no shipped campaign of that name; "
                      f"shipped: {', '.join(shipped_campaigns()) or 'none'}")
