"""Exceptions that carry a user-facing message naming the file, key or line at fault."""


class SightlineError(Exception):
    """Base class: the message is meant for the user as it is."""


class SessionError(SightlineError):
    """A session folder or its ``session.yaml`` cannot be used."""


class ConfigError(SightlineError):
    """``config/config.yaml`` (or a session's ``params:`` override) is invalid."""


class LogError(SightlineError):
    """A sensor log cannot serve: empty, wrong format, a required stream missing, ..."""
