"""Checks of loaded values, beyond the JSON schema: text keys, finite numbers, ``--config``.

A JSON schema accepts ``nan`` and ``inf`` as numbers, and its ``propertyNames`` patterns let a
non-text key (YAML ``1:``) through; these walks find them and name the key. Snakemake passes a
nested ``--config`` value (``validation={gap_threshold_s: 0.5}``) with every scalar as a
string; :func:`checked_config` reads such strings as the schema expects. Nothing heavy is
imported: planning uses them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

import jsonschema
import yaml

from sightline.errors import ConfigError


def walk(value: Any, where: str = "") -> Iterator[tuple[str, Any, Any]]:
    """Every ``(key path, key, value)`` inside ``value`` (mappings and lists), depth first.

    The key path joins keys with ``.`` and list positions as ``[i]`` (``observers.A.log``,
    ``window_s[1]``); ``key`` is the mapping key as written (None for a list item). Iterative,
    so that no depth of nesting raises ``RecursionError``.
    """
    stack: list[tuple[str, Any]] = [(where, value)]
    while stack:
        path, item = stack.pop()
        if isinstance(item, dict):
            children = [(f"{path}.{k}" if path else str(k), k, v) for k, v in item.items()]
        elif isinstance(item, list | tuple):
            children = [(f"{path}[{i}]", None, v) for i, v in enumerate(item)]
        else:
            continue
        yield from children
        stack.extend((p, v) for p, _, v in reversed(children))


def non_text_keys(value: Any, where: str = "") -> list[str]:
    """Why each mapping key that is not text is refused (YAML ``1:``, ``yes:``, ``null:``)."""
    return [
        f"key '{path}': a key must be text, got the {type(key).__name__} {key!r} (write it "
        f"in quotes: '{key}')"
        for path, key, _ in walk(value, where)
        if key is not None and not isinstance(key, str)
    ]


def non_finite(value: Any, where: str = "") -> list[str]:
    """Why each NaN or infinite number inside ``value`` is refused, naming its key."""
    top = [] if isinstance(value, dict | list | tuple) else [(where or "<top level>", value)]
    found = top + [(path, v) for path, _, v in walk(value, where)]
    return [
        f"key '{path}': expected a finite number, got {v!r}"
        for path, v in found
        if isinstance(v, float) and not math.isfinite(v)
    ]


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    return ".".join(parts) if parts else "<top level>"


#: Longest message of one schema violation: jsonschema quotes the whole value, which may be a
#: list of 300,000 items in a hostile file.
MAX_PROBLEM_CHARS = 300


def _short(text: str, limit: int = MAX_PROBLEM_CHARS) -> str:
    """``text``, cut to ``limit`` characters with how many were left out."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit} more characters)"


def _describe(error: jsonschema.ValidationError) -> str:
    """One line (at most about :data:`MAX_PROBLEM_CHARS`): which key, what was expected."""
    return _short(_describe_in_full(error))


def _describe_in_full(error: jsonschema.ValidationError) -> str:
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        return (
            f"key '{_key_path(error)}': unknown key(s) {extra}; allowed keys are {allowed}"
            if allowed
            else f"key '{_key_path(error)}': {error.message}"
        )
    if error.validator == "enum":
        return (
            f"key '{_key_path(error)}': expected one of {error.validator_value}, "
            f"got {error.instance!r}"
        )
    message = error.message
    value = repr(error.instance)
    if len(value) > 80 and value in message:  # the value quoted in full: cut it
        message = message.replace(value, _short(value, 80))
    return f"key '{_key_path(error)}': {message}"


def schema_errors(instance: Any, schema: Mapping[str, Any]) -> list[str]:
    """All schema violations of ``instance``, each as 'key ...: expected ...'."""
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(instance), key=lambda e: list(map(str, e.path)))
    if len(errors) > 20:  # one line each for the first 20
        return [_describe(e) for e in errors[:20]] + [f"and {len(errors) - 20} more problems"]
    return [_describe(e) for e in errors]


# ----------------------------------------------------------------- --config overrides
_JSON_TYPES: dict[str, Any] = {
    "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "array": lambda v: isinstance(v, list),
    "object": lambda v: isinstance(v, dict),
    "string": lambda v: isinstance(v, str),
}


def _types(schema: Mapping[str, Any]) -> list[str]:
    t = schema.get("type", [])
    return [t] if isinstance(t, str) else list(t)


def _fits(value: Any, schema: Mapping[str, Any]) -> bool:
    """Whether ``value`` has a type the schema allows (ranges are left to the schema)."""
    if "oneOf" in schema:
        return any(_fits(value, alt) for alt in schema["oneOf"])
    if "enum" in schema:
        return value in schema["enum"]
    types = _types(schema)
    return not types or any(_JSON_TYPES[t](value) for t in types)


def _expected(schema: Mapping[str, Any]) -> str:
    if "oneOf" in schema:
        return " or ".join(_expected(alt) for alt in schema["oneOf"])
    if "enum" in schema:
        return "one of " + ", ".join(map(repr, schema["enum"]))
    return " or ".join(_types(schema)) or "a value"


def _number(text: str, schema: Mapping[str, Any]) -> int | float | None:
    """``text`` as an integer or number where the schema takes one (``1e-1`` too), or None."""
    for sample, parse in ((0, int), (0.5, float)):
        if _fits(sample, schema):
            try:
                return parse(text)
            except ValueError:
                pass
    return None


def _from_text(value: Any, schema: Mapping[str, Any], where: str, problems: list[str]) -> Any:
    """``value`` with strings standing for numbers, booleans, null read as the schema says."""
    if isinstance(value, dict):
        props = schema.get("properties", {})
        return {
            k: _from_text(v, props[k], f"{where}.{k}", problems) if k in props else v
            for k, v in value.items()
        }
    if isinstance(value, list):
        items = schema.get("items")
        if not isinstance(items, Mapping):
            return value
        return [_from_text(v, items, f"{where}[{i}]", problems) for i, v in enumerate(value)]
    if not isinstance(value, str) or _fits(value, schema):
        return value
    parsed = _number(value, schema)
    if parsed is None:
        try:
            parsed = yaml.safe_load(value) if len(value) < 1000 else value
        except yaml.YAMLError:
            parsed = value
    if not _fits(parsed, schema):
        problems.append(f"{where}: expected {_expected(schema)}, got {value!r}")
        return value
    return _from_text(parsed, schema, where, problems)


def checked_config(config: Mapping[str, Any], schema: Mapping[str, Any]) -> dict[str, Any]:
    """``config`` as the pipeline uses it: ``--config`` text read as numbers, then checked.

    Strings where the schema expects a number, an integer, a boolean or null (Snakemake's
    ``--config`` gives every nested scalar as text) are read as YAML scalars; then NaN and
    infinities, and every schema violation, raise one ``ConfigError`` naming each key
    (``validation.gap_threshold_s: expected number, got 'abc'``).
    """
    problems: list[str] = []
    props = schema.get("properties", {})
    out = {k: _from_text(v, props[k], k, problems) if k in props else v for k, v in config.items()}
    problems += non_finite(out) or ([] if problems else schema_errors(out, schema))
    if problems:
        raise ConfigError("config/config.yaml (with --config): " + "; ".join(problems))
    return out
