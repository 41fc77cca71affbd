"""The config as the pipeline uses it: ``--config`` text read as numbers, NaN refused."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import yaml
from support import REPO_ROOT

from sightline.errors import ConfigError
from sightline.settings import config_schema
from sightline.settings.checks import checked_config, non_finite, non_text_keys

SCHEMA = config_schema()


@pytest.fixture
def config():
    return yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())


def cli_config(*entries: str) -> dict:
    """What Snakemake makes of ``--config ENTRY...`` (nested scalars as text)."""
    from snakemake.cli import parse_config

    return parse_config(list(entries))


def overridden(config: dict, *entries: str) -> dict:
    from snakemake.utils import update_config

    out = copy.deepcopy(config)
    update_config(out, cli_config(*entries))
    return out


def test_snakemake_gives_nested_numbers_as_text(config):
    assert cli_config("validation={gap_threshold_s: 0.5}") == {
        "validation": {"gap_threshold_s": "0.5"}
    }


def test_nested_numbers_from_the_command_line_are_read_as_numbers(config):
    merged = overridden(
        config,
        "validation={gap_threshold_s: 0.7, max_nan_fraction: 0.25}",
        "pairing={tolerance_s: 1e-1}",
        "fusion={smoother: {mag_lag: auto}, declination_fallback_deg: null}",
    )
    out = checked_config(merged, SCHEMA)
    assert out["validation"]["gap_threshold_s"] == 0.7
    assert out["validation"]["max_nan_fraction"] == 0.25
    assert out["pairing"]["tolerance_s"] == 0.1
    assert out["fusion"]["smoother"]["mag_lag"] == "auto"
    assert out["fusion"]["declination_fallback_deg"] is None
    assert out["validation"]["mag_max_uT"] == config["validation"]["mag_max_uT"]


def test_lists_and_booleans_from_the_command_line(config):
    merged = overridden(
        config, "fusion={smoother: {smooth: false}}", "benchmarks={pointing_axis: [0, 0, 1]}"
    )
    out = checked_config(merged, SCHEMA)
    assert out["fusion"]["smoother"]["smooth"] is False
    assert out["benchmarks"]["pointing_axis"] == [0, 0, 1]


def test_a_wrong_type_names_the_key(config):
    merged = overridden(config, "validation={gap_threshold_s: abc}")
    with pytest.raises(
        ConfigError, match=r"validation.gap_threshold_s: expected number, got 'abc'"
    ):
        checked_config(merged, SCHEMA)
    merged = overridden(config, "studies={chunks: 2.5}")
    with pytest.raises(ConfigError, match=r"studies.chunks: expected integer, got '2.5'"):
        checked_config(merged, SCHEMA)


def test_nan_and_infinities_in_the_config_name_the_key(config):
    config["pairing"]["tolerance_s"] = float("nan")
    with pytest.raises(ConfigError, match=r"key 'pairing.tolerance_s': expected a finite number"):
        checked_config(config, SCHEMA)
    merged = overridden(
        yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text()),
        "validation={gap_threshold_s: .inf}",
    )
    with pytest.raises(ConfigError, match=r"'validation.gap_threshold_s'.*got inf"):
        checked_config(merged, SCHEMA)


def test_a_range_error_is_the_schema_s_naming_the_key(config):
    merged = overridden(config, "validation={gap_threshold_s: -1}")
    with pytest.raises(ConfigError, match=r"key 'validation.gap_threshold_s': -1 is less than"):
        checked_config(merged, SCHEMA)


def test_the_shipped_config_is_unchanged(config):
    assert checked_config(config, SCHEMA) == config


def test_walks_name_keys_and_positions():
    assert non_finite({"a": [1.0, float("-inf")]}) == [
        "key 'a[1]': expected a finite number, got -inf"
    ]
    assert non_finite(float("nan"), "x") == ["key 'x': expected a finite number, got nan"]
    assert non_text_keys({"o": {True: 1}}) == [
        "key 'o.True': a key must be text, got the bool True (write it in quotes: 'True')"
    ]
    deep: dict = {}
    node = deep
    for _ in range(5000):  # no RecursionError
        node["k"] = {}
        node = node["k"]
    node["v"] = float("nan")
    assert len(non_finite(deep)) == 1


def plan(*config_entries: str) -> subprocess.CompletedProcess:
    """A dry run of the workflow in the repository with ``--config ENTRY...``."""
    cmd = [sys.executable, "-m", "snakemake", "-n", "--cores", "1", "-q", "--config"]
    return subprocess.run(
        [*cmd, *config_entries], cwd=REPO_ROOT, capture_output=True, text=True, timeout=120
    )


def test_snakemake_planning_takes_a_nested_override_and_names_a_bad_key():
    ok = plan("validation={gap_threshold_s: 0.5}")
    assert ok.returncode == 0, ok.stderr[-2000:]
    bad = plan("validation={gap_threshold_s: abc}")
    assert bad.returncode != 0
    assert "validation.gap_threshold_s: expected number, got 'abc'" in bad.stdout + bad.stderr
