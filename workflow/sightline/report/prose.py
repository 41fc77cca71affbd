"""Page prose kept as data: captions, notes and findings in whole sentences.

Each stage family keeps the text of its report pages in ``<package>/prose.yaml`` (for
example ``workflow/sightline/studies/prose.yaml``): a mapping of keys to a string or a list of
strings, each a whole sentence or paragraph with ``{name}`` placeholders that
:func:`prose` fills with ``str.format``. Code picks the text by key; the wording is edited in
the YAML file, never in Python strings.

A sentence that holds markup (``<b>``) is filled with :func:`prose_html`, which escapes the
values (session text) and marks the result as HTML; plain sentences are escaped where the
page is written (:func:`sightline.report.tables.write_html_page`).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import yaml

from sightline.report.safe import Html, html_format

PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@cache
def _load(family: str) -> dict[str, Any]:
    path = PACKAGE_ROOT / family / "prose.yaml"
    return yaml.safe_load(path.read_text(encoding="utf-8")) or {}


def prose(family: str, key: str, **values: Any) -> Any:
    """The text stored under ``key`` (dotted path) in ``<family>/prose.yaml``, filled in.

    Parameters
    ----------
    family : str
        The package folder under ``sightline`` (``studies``, ``field``, ``report``, ...).
    key : str
        Dotted key, e.g. ``"mc2d_static.notes"``.
    **values
        Placeholder values for ``str.format``.

    Returns
    -------
    str or list of str
        A string, or a list of strings (each formatted), as stored.

    Raises
    ------
    KeyError
        When the key is not in the file (naming the file and the key).
    """
    node = _node(family, key)
    if isinstance(node, list):
        return [str(s).format(**values) for s in node]
    return str(node).format(**values)


def prose_html(family: str, key: str, **values: Any) -> Html | list[Html]:
    """As :func:`prose`, for a page: the stored text is HTML, the values are escaped.

    Use it for sentences that hold markup (``<b>{session}</b>``); a value that is already
    :class:`~sightline.report.safe.Html` is inserted as it is.
    """
    node = _node(family, key)
    if isinstance(node, list):
        return [html_format(str(s), **values) for s in node]
    return html_format(str(node), **values)


def _node(family: str, key: str) -> Any:
    node: Any = _load(family)
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(f"{PACKAGE_ROOT / family / 'prose.yaml'}: no key {key!r}")
        node = node[part]
    return node
