"""What a record is compared with: the config, the sessions and the code as they are today.

* a config section (a rule param tagged with its section, :class:`sightline.records.ConfigSection`)
  is looked up in today's ``config/config.yaml``, as the session sees it when the record names
  one (``config.yaml`` with the session's ``params:``,
  :func:`sightline.sessions.discovery.session_config`);
* the code is the fingerprint of the recorded adapter's module today
  (:func:`sightline.codehash.code_fingerprint`).

Everything is computed once per audit and cached.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from sightline.records import jsonable

#: A value that is not there (a key removed from the config, a module no longer run).
ABSENT = "<absent>"


class Unavailable(Exception):
    """Today's value cannot be had (the config or a session file cannot be read)."""


class Today:
    """Today's config (``configfile``), sessions and code, looked up lazily."""

    def __init__(self, configfile: str | Path = "config/config.yaml"):
        self.configfile = Path(configfile)
        self._views: dict[str, Any] = {}
        self._code: dict[str, Any] = {}
        self._schemas: dict[str, Any] = {}
        self._merged: dict[str, Any] = {}

    @cached_property
    def config(self) -> dict[str, Any]:
        try:
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
            data = yaml.load(self.configfile.read_text(encoding="utf-8"), Loader=loader)
        except (OSError, yaml.YAMLError) as exc:
            raise Unavailable(f"{self.configfile} cannot be read: {exc}") from exc
        if not isinstance(data, dict):
            raise Unavailable(f"{self.configfile}: not a mapping of config sections")
        return data

    def schema(self, name: str) -> dict[str, Any]:
        """A schema of ``workflow/schemas`` (parsed once: JSON, or YAML with libyaml)."""
        if name not in self._schemas:
            from sightline.sessions.discovery import load_schema

            self._schemas[name] = load_schema(name)
        return self._schemas[name]

    def path_of(self, key: str, default: str) -> str:
        """``config.paths.<key>`` today (``default`` when the config has none)."""
        try:
            return str((self.config.get("paths") or {}).get(key, default))
        except Unavailable:
            return default

    def session(self, session: str, session_file: str | None = None) -> Any:
        """The session as discovery reads it today (:class:`~sightline.sessions.discovery.
        Session`, its ``error`` set when its ``session.yaml`` is not usable)."""
        from sightline.sessions.discovery import load_session

        folder = Path(session_file).parent if session_file else None
        if folder is None:
            folder = Path(self.path_of("raw_dir", "raw")) / session
        try:
            limits = self.config.get("limits") or {}
        except Unavailable:
            limits = {}  # the built-in limits
        return load_session(
            folder,
            self.schema("session.schema.yaml"),
            limits.get("session_yaml_max_bytes"),
            max_observers=limits.get("observers_max_count"),
        )

    def _view(self, session: str | None, session_file: str | None) -> dict[str, Any]:
        """The config as ``session`` sees it today (the config itself for ``None``)."""
        if session is None:
            return self.config
        if session not in self._views:
            from sightline.errors import SightlineError
            from sightline.sessions.discovery import session_config

            try:
                found = self.session(session, session_file)
                if not found.ok:
                    raise Unavailable(found.error)
                # sessions with the same params: (most have none) see the same config
                key = json.dumps(found.spec.get("params") or {}, sort_keys=True, default=str)
                if key not in self._merged:
                    schema = self.schema("config.schema.json")
                    self._merged[key] = session_config(self.config, found, schema)
                view = self._merged[key]
            except (SightlineError, OSError) as exc:
                view = Unavailable(str(exc))
            except Unavailable as exc:
                view = exc
            self._views[session] = view
        view = self._views[session]
        if isinstance(view, Unavailable):
            raise view
        return view

    def section(self, section: str, session: str | None, session_file: str | None = None) -> Any:
        """Config section ``section`` (dotted) as ``session`` sees it today; :data:`ABSENT`
        when the config no longer has it."""
        value: Any = self._view(session, session_file)
        for part in section.split("."):
            if not isinstance(value, dict) or part not in value:
                return ABSENT
            value = value[part]
        return jsonable(value)

    def code(self, adapter: str) -> dict[str, str]:
        """``{module path: sha256}`` of what ``adapter`` (``module:function``) runs today."""
        if adapter not in self._code:
            from sightline.codehash import code_fingerprint

            module = adapter.partition(":")[0]
            try:
                self._code[adapter] = code_fingerprint(module)
            except (ValueError, OSError, SyntaxError) as exc:
                self._code[adapter] = Unavailable(f"{adapter}: {exc}")
        found = self._code[adapter]
        if isinstance(found, Unavailable):
            raise found
        return found


def differences(old: Any, new: Any, key: str) -> list[tuple[str, Any, Any]]:
    """Every ``(dotted key, old, new)`` where two JSON values differ (mappings key by key;
    other values, lists included, as a whole)."""
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[tuple[str, Any, Any]] = []
        for k in sorted(set(old) | set(new), key=str):
            sub = f"{key}.{k}" if key else str(k)
            out += differences(old.get(k, ABSENT), new.get(k, ABSENT), sub)
        return out
    if old == new and type(old) is type(new) or (_number(old) and _number(new) and old == new):
        return []
    return [(key, old, new)]


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)
