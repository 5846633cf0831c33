"""JSON-schema pieces the file formats share, and the one-line wording of a violation.

Campaign files (:mod:`evaluator.campaign.schema`) and ``scenario.yaml``
(:mod:`evaluator.scenario.schema`) are each described by a JSON Schema (draft 2020-12) built
from the pieces here (bounded numbers, a friction coefficient, a speed profile). A file that
breaks its schema is reported by :func:`schema_violation` as one line,
``FILE: key.path: what is wrong; allowed: ...``, at the most relevant key (jsonschema's
ranking; inside a ``oneOf``, the branch whose kind the value has), with what the schema allows
there in words.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Iterable, Mapping

from evaluator.speed import PROFILE_TYPES, SpeedProfile
from evaluator.validation import MAX_FRICTION


def number(**bounds: float) -> dict[str, Any]:
    """A number schema with JSON-schema ``bounds`` (minimum, exclusiveMinimum, maximum, ...)."""
    return {"type": "number", **bounds}


POSITIVE = number(exclusiveMinimum=0)
MU = number(exclusiveMinimum=0, maximum=MAX_FRICTION, description=f"friction coefficient in (0, {MAX_FRICTION}]")


def speed_profile_schema() -> dict[str, Any]:
    """A speed profile (:class:`evaluator.speed.SpeedProfile`): its ``type`` and the fields of that type."""
    return {
        "type": "object", "description": "a speed profile (evaluator.speed)", "required": ["type"],
        "additionalProperties": False,
        "properties": {f.name: ({"enum": list(PROFILE_TYPES)} if f.name == "type" else
                                {"type": "array", "items": {"type": "array", "minItems": 2, "maxItems": 2,
                                                            "items": {"type": "number"}}}
                                if f.name == "points" else POSITIVE) for f in dataclasses.fields(SpeedProfile)},
    }


def _path(parts: Iterable[Any]) -> str:
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def _describe(schema: Mapping[str, Any], root: Mapping[str, Any]) -> str:
    """What a (sub)schema allows, in words."""
    if "$ref" in schema:
        return _describe(root["$defs"][schema["$ref"].rsplit("/", 1)[1]], root)
    for key in ("oneOf", "anyOf"):
        if key in schema:
            return "; or ".join(_describe(branch, root) if "enum" in branch else branch.get("description")
                                or _describe(branch, root) for branch in schema[key])
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return ", ".join(str(value) for value in schema["enum"])
    kind = schema.get("type")
    if kind in ("number", "integer"):
        low = (f"> {schema['exclusiveMinimum']}" if "exclusiveMinimum" in schema else
               f">= {schema['minimum']}" if "minimum" in schema else "")
        high = f"<= {schema['maximum']}" if "maximum" in schema else ""
        bounds = " and ".join(bound for bound in (low, high) if bound)
        return f"{'an integer' if kind == 'integer' else 'a number'}{' ' + bounds if bounds else ''}"
    if "description" in schema:
        return schema["description"]
    return {"string": "a string", "boolean": "true or false", "array": "a list", "object": "a mapping"}.get(
        kind, "see the JSON schema")


def _container(schema: Mapping[str, Any], value: Any, root: Mapping[str, Any]) -> bool:
    """Whether a branch of a ``oneOf`` is a mapping or list schema and ``value`` is one."""
    if "$ref" in schema:
        return _container(root["$defs"][schema["$ref"].rsplit("/", 1)[1]], value, root)
    return (schema.get("type") == "object" and isinstance(value, dict)) or (
        schema.get("type") == "array" and isinstance(value, list))


def _best(errors):
    """The most relevant error by jsonschema's ranking (the shallowest first, an unknown key
    before a missing one), without its descent into ``oneOf`` branches (see :func:`_deepest`)."""
    from jsonschema.exceptions import by_relevance

    return max(errors, key=by_relevance(strong=frozenset({"additionalProperties"})), default=None)


def _deepest(error, root: Mapping[str, Any]):
    """The error to report: inside a ``oneOf``, the best error of the mapping or list branch
    that the value is (so a variant with a misspelt key is reported at that key)."""
    while error.validator in ("oneOf", "anyOf"):
        fitting = [i for i, branch in enumerate(error.validator_value) if _container(branch, error.instance, root)]
        if len(fitting) != 1:
            break
        inner = _best(e for e in error.context if e.relative_schema_path[0] == fitting[0])
        if inner is None:
            break
        error = inner
    return error


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _schema_error_message(error, root: Mapping[str, Any]) -> tuple[list[Any], str, str]:
    """(key path, what is wrong, what is allowed) of a jsonschema error."""
    error = _deepest(error, root)
    path, schema, value, kind = list(error.absolute_path), error.schema, error.instance, error.validator
    if kind == "additionalProperties":
        known = schema.get("properties", {})
        unknown = sorted(key for key in value if key not in known)
        return [*path, unknown[0]], "unknown key", ", ".join(sorted(known))
    if kind == "required":
        missing = [key for key in error.validator_value if key not in value]
        return path, f"missing key {missing[0]!r}", ", ".join(sorted(schema.get("properties", {})))
    if kind in ("minItems", "minProperties") and error.validator_value == 1:
        return path, "must not be empty", schema.get("description") or _describe(schema.get("items", {}), root)
    if kind == "uniqueItems":
        return path, "has duplicate entries", "each value once"
    if kind in ("minItems", "maxItems"):
        bound = "at least" if kind == "minItems" else "at most"
        return path, f"must have {bound} {error.validator_value} entries", _describe(schema, root)
    return path, f"{_short(value)} is not allowed", _describe(schema, root)


def schema_violation(data: Any, schema: Mapping[str, Any], file: Path, keys: str,
                     error: type[Exception]) -> None:
    """Raise ``error`` (one line) on the most relevant way ``data`` breaks ``schema``; ``keys``
    names what the top level holds (for data that is not a mapping)."""
    from jsonschema import Draft202012Validator

    if not isinstance(data, dict):
        raise error(f"{file}: must be a mapping of {keys}, got {type(data).__name__}; "
                    f"allowed: {', '.join(sorted(schema['properties']))}")
    found = _best(Draft202012Validator(schema).iter_errors(data))
    if found is not None:
        path, what, allowed = _schema_error_message(found, schema)
        raise error(f"{file}: {_path(path) or '(top level)'}: {what}; allowed: {allowed}")
