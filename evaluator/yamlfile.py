"""The one YAML loader of campaign files, ``scenario.yaml`` and YAML on the command line.

PyYAML implements YAML 1.1, which reads ``1e2`` and ``3.0e+1`` as strings (its floats need a
dot and a signed exponent). This loader adds YAML 1.2's float form (core schema:
``[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?``), so such numbers are numbers
wherever numbers are allowed, and it refuses duplicate keys and keys that are not strings.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from evaluator.errors import ConfigError

YAML12_FLOAT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")
"""YAML 1.2 core-schema float; integers also match it but PyYAML's int resolver, tried
first, keeps them ints."""


class Loader(yaml.SafeLoader):
    """A safe loader with YAML 1.2 floats that rejects duplicate keys and non-string keys."""

    def construct_mapping(self, node, deep=False):
        self.flatten_mapping(node)
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise ConfigError(f"line {key_node.start_mark.line + 1}: key {key!r} is not a string; quote it")
            if key in seen:
                raise ConfigError(f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


Loader.add_implicit_resolver("tag:yaml.org,2002:float", YAML12_FLOAT, list("-+0123456789."))


def load_yaml(text: str) -> Any:
    """Parse YAML ``text``; a duplicate or non-string key is a :class:`ConfigError` naming its
    line, a syntax error a :class:`yaml.YAMLError`."""
    return yaml.load(text, Loader=Loader)  # noqa: S506 (a SafeLoader subclass)


def yaml_problem(error: yaml.YAMLError) -> str:
    """One line for a YAML syntax error: ``at line N: problem``."""
    mark = getattr(error, "problem_mark", None)
    at = f" at line {mark.line + 1}" if mark is not None else ""
    return f"not valid YAML{at}: {' '.join(str(getattr(error, 'problem', None) or error).split())}"
