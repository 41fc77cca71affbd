"""Sightline: indirect geolocation from smartphone sensors."""

__version__ = "0.1.0"
