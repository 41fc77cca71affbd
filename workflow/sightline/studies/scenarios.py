"""The zero-error scenario tables (``data/zero_error_scenarios.yaml``): schema and reader.

Light (yaml and jsonschema only): the rule files read the 3-D group ids when the workflow is
parsed (one figure output per group).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from sightline.errors import SightlineError
from sightline.sessions.discovery import YAML_LOADER

_XY = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
_XYZ = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_PRINTED = {
    "type": "array",
    "items": {"type": "string", "pattern": r"^-?[0-9]+(\.[0-9]+)?$"},
    "minItems": 3,
    "maxItems": 3,
}


def _records(required: list[str], properties: dict[str, Any]) -> dict[str, Any]:
    """Schema of a non-empty list of records with these (and only these) properties."""
    return {
        "type": "array",
        "minItems": 1,
        "items": {
            "type": "object",
            "additionalProperties": False,
            "required": required,
            "properties": properties,
        },
    }


#: JSON schema of ``data/zero_error_scenarios.yaml``.
SCENARIOS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["two_d", "three_d"],
    "properties": {
        "two_d": {
            "type": "object",
            "required": ["target_m", "scenarios"],
            "properties": {
                "target_m": _XY,
                "reported_max_error_m": {"type": "number", "minimum": 0},
                "scenarios": _records(
                    ["id", "a_m", "b_m", "theta_a_printed_deg", "theta_b_printed_deg"],
                    {
                        "id": {"type": "integer"},
                        "a_m": _XY,
                        "b_m": _XY,
                        "theta_a_printed_deg": {"type": "number"},
                        "theta_b_printed_deg": {"type": "number"},
                        "note": {"type": "string"},
                    },
                ),
            },
        },
        "three_d": {
            "type": "object",
            "required": ["groups", "scenarios"],
            "properties": {
                "groups": _records(
                    ["id", "title", "scenarios"],
                    {
                        "id": {"type": "string", "pattern": r"^[A-Za-z0-9_-]+$"},
                        "title": {"type": "string"},
                        "scenarios": {"type": "array", "items": {"type": "integer"}},
                    },
                ),
                "scenarios": _records(
                    [
                        "id",
                        "a_m",
                        "yaw_a_deg",
                        "pitch_a_deg",
                        "b_m",
                        "yaw_b_deg",
                        "pitch_b_deg",
                        "matlab_printed",
                    ],
                    {
                        "id": {"type": "integer"},
                        "a_m": _XYZ,
                        "yaw_a_deg": {"type": "number"},
                        "pitch_a_deg": {"type": "number", "minimum": -90, "maximum": 90},
                        "b_m": _XYZ,
                        "yaw_b_deg": {"type": "number"},
                        "pitch_b_deg": {"type": "number", "minimum": -90, "maximum": 90},
                        "matlab_printed": _PRINTED,
                        "printed_in": {"type": "string"},
                        "note": {"type": "string"},
                    },
                ),
            },
        },
    },
}


def load_scenarios(path: str | Path) -> dict[str, Any]:
    """Read and validate the scenario tables.

    Raises
    ------
    SightlineError
        Naming the file and the key that is missing or malformed, or a group that names an
        unknown scenario.
    """
    path = Path(path)
    try:
        spec = yaml.load(path.read_text(), Loader=YAML_LOADER)  # noqa: S506 (a safe loader)
    except (OSError, yaml.YAMLError) as exc:
        raise SightlineError(f"{path}: cannot read the zero-error scenarios: {exc}") from exc
    errors = sorted(
        jsonschema.Draft202012Validator(SCENARIOS_SCHEMA).iter_errors(spec),
        key=lambda e: list(map(str, e.absolute_path)),
    )
    if errors:
        err = errors[0]
        key = ".".join(str(p) for p in err.absolute_path) or "<top level>"
        raise SightlineError(f"{path}: key '{key}': {err.message}")
    ids_3d = {s["id"] for s in spec["three_d"]["scenarios"]}
    for group in spec["three_d"]["groups"]:
        unknown = sorted(set(group["scenarios"]) - ids_3d)
        if unknown:
            raise SightlineError(
                f"{path}: key 'three_d.groups' (group {group['id']!r}): unknown scenario(s) "
                f"{unknown}; scenarios are {sorted(ids_3d)}"
            )
    return spec


def group_ids(spec: Mapping[str, Any]) -> list[str]:
    """Ids of the 3-D scenario groups, in file order (one figure each)."""
    return [g["id"] for g in spec["three_d"]["groups"]]
