"""One home per parameter: the settings dataclasses, config/config.yaml and the schema agree."""

from __future__ import annotations

import copy
import dataclasses
import re

import jsonschema
import pytest
import yaml
from support import REPO_ROOT

from sightline.commands import config_schema as schema_cmd
from sightline.errors import ConfigError
from sightline.settings import Config, config_schema
from sightline.settings.base import iter_keys
from sightline.settings.field import Pose

CONFIG_FILE = REPO_ROOT / "config" / "config.yaml"
SCHEMA_FILE = REPO_ROOT / "workflow" / "schemas" / "config.schema.json"


@pytest.fixture(scope="module")
def config() -> dict:
    return yaml.safe_load(CONFIG_FILE.read_text())


def _leaves(node, prefix=""):
    """Dotted keys of a nested mapping (lists are leaves)."""
    out = set()
    for key, value in node.items():
        if isinstance(value, dict):
            out |= _leaves(value, f"{prefix}{key}.")
        else:
            out.add(f"{prefix}{key}")
    return out


def test_config_yaml_has_exactly_the_settings_keys_and_values(config):
    declared = {k for k, f in iter_keys(Config) if f.metadata.get("required", True)}
    present = _leaves(config)
    assert declared - present == set(), "keys declared but missing from config.yaml"
    optional = {k for k, _ in iter_keys(Config)}
    assert present - optional == set(), "keys in config.yaml that no dataclass declares"
    # the shipped values are the dataclass defaults: one home for each value
    assert Config().to_dict() == config


def test_every_setting_has_a_unit_and_documentation():
    for key, field in iter_keys(Config):
        assert field.metadata.get("doc"), key
        assert field.metadata.get("unit"), key


def test_every_config_line_has_a_comment():
    for n, line in enumerate(CONFIG_FILE.read_text().splitlines(), 1):
        if re.match(r"^\s*[A-Za-z_][\w]*:\s*\S", line) and not line.lstrip().startswith("-"):
            assert "#" in line, f"config/config.yaml line {n} has no comment: {line.strip()}"


def test_committed_schema_is_generated_from_the_settings():
    assert SCHEMA_FILE.read_text() == schema_cmd.render(), (
        "workflow/schemas/config.schema.json is out of date: run `sightline config-schema --write`"
    )


def test_schema_accepts_the_config_and_rejects_bad_values(config):
    validator = jsonschema.Draft202012Validator(config_schema())
    assert list(validator.iter_errors(config)) == []
    for path, value in [
        (("pose", "output_rate_hz"), -1.0),
        (("pose", "interpolation"), "cubic"),
        (("studies", "mc2d_static", "iterations"), 5),
        (("intersection", "methods"), ["2d", "2d"]),
        (("validation", "kind_overrides", "gps_static"), {"mag_min_uT": -1.0}),
        (("fusion", "smoother", "mag_lag"), "later"),
        (("calibration", "lowpass", "order"), 11),
    ]:
        bad = copy.deepcopy(config)
        node = bad
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        assert not validator.is_valid(bad), (path, value)
    extra = copy.deepcopy(config)
    extra["pose"]["speed"] = 1
    assert not validator.is_valid(extra)


def test_from_mapping_builds_typed_sections_and_names_unknown_keys(config):
    cfg = Config.from_mapping(config)
    assert cfg.studies.mc3d_static.scenarios[0].name == "1"
    assert cfg.intersection.methods == ("2d", "ls3d", "ls3d_weighted")
    assert cfg.validation.kind_overrides.magnetometer_sweep.mag_min_uT == 1.0
    assert cfg.validation.kind_overrides.field_test is None
    with pytest.raises(ConfigError, match="pose.*unknown key.*'speed'"):
        Pose.from_mapping({"speed": 1.0}, "pose")
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.pose.output_rate_hz = 5.0  # type: ignore[misc]
