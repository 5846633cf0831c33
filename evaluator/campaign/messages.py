"""The wording of campaign-file errors, and reading the YAML they come from.

Every problem with a file is a :class:`~evaluator.errors.ConfigError` of one line,
``FILE: key.path: what is wrong; allowed: ...`` (:func:`config_error`): YAML that does not
parse or repeats a key (:func:`read_yaml`), a break of the JSON schema, reported at the most
relevant key with what the schema allows there in words (:func:`validate`, worded by
:func:`evaluator.schemas.schema_violation`), and the checks of :mod:`evaluator.campaign.parser`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import yaml

from evaluator.errors import ConfigError
from evaluator.schemas import schema_violation
from evaluator.yamlfile import load_yaml, yaml_problem


def config_error(file: Path, key: str, what: str, allowed: str | None = None) -> ConfigError:
    """``FILE: key: what`` and, when given, ``; allowed: ALLOWED``."""
    return ConfigError(f"{file}: {key}: {what}" + (f"; allowed: {allowed}" if allowed else ""))


def read_yaml(file: Path) -> Any:
    """The data of YAML ``file``; ConfigError (one line) when it cannot be read or parsed, or
    repeats a key."""
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{file}: cannot be read: {error}") from None
    try:
        return load_yaml(text)
    except ConfigError as error:
        raise ConfigError(f"{file}: {error}") from None
    except yaml.YAMLError as error:
        raise ConfigError(f"{file}: {yaml_problem(error)}") from None


def validate(data: Any, schema: Mapping[str, Any], file: Path) -> None:
    """ConfigError (one line) on the most relevant way campaign ``data`` breaks ``schema``."""
    schema_violation(data, schema, file, "campaign keys", ConfigError)
