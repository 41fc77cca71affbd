"""``sightline config-schema [--write | --check]``: the config schema made from the settings.

``workflow/schemas/config.schema.json`` is generated from the frozen dataclasses of
:mod:`sightline.settings`; this command prints it, writes it (``--write``) or checks that the
file on disk is up to date (``--check``, exit 1 when it is not). It is JSON, not YAML, because
every parse of the workflow reads it twice (Snakemake's ``validate`` and session discovery) and
JSON parses about 50 times faster than pure-Python YAML.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "schemas" / "config.schema.json"
COMMENT = (
    "GENERATED from workflow/sightline/settings/ by `sightline config-schema --write`: do not "
    "edit. Declare a parameter as a field of its section's dataclass there, give its value in "
    "config/config.yaml, then regenerate this file."
)


def render() -> str:
    """The schema file's text (JSON, keys in declaration order, one key per line)."""
    import json

    from sightline.settings import config_schema

    schema = {"$comment": COMMENT, **config_schema()}
    return json.dumps(schema, indent=1, ensure_ascii=False) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", action="store_true", help=f"write {SCHEMA_PATH.name}")
    group.add_argument(
        "--check", action="store_true", help="exit 1 when the file on disk is out of date"
    )
    parser.add_argument("--path", type=Path, default=SCHEMA_PATH, help="schema file")


def run(args: argparse.Namespace) -> int:
    text = render()
    if args.write:
        args.path.write_text(text)
        print(f"wrote {args.path}")
        return 0
    if args.check:
        current = args.path.read_text() if args.path.exists() else ""
        if current != text:
            print(
                f"{args.path} is out of date: run `sightline config-schema --write`",
                file=sys.stderr,
            )
            return 1
        print(f"{args.path} is up to date")
        return 0
    sys.stdout.write(text)
    return 0
