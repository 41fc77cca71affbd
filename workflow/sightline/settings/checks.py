"""Checks of loaded values that a JSON schema cannot make: text keys and finite numbers.

A JSON schema accepts ``nan`` and ``inf`` as numbers, and its ``propertyNames`` patterns let a
non-text key (YAML ``1:``) through; these walks find them and name the key. Nothing heavy is
imported: planning uses them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any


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
