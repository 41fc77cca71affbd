"""``sightline`` command-line entry point.

Sub-commands live in ``sightline.commands.<name>``; each module provides
``add_arguments(parser)`` and ``run(args) -> int``. Exit codes: 0 success / usable,
1 the input is not usable, 2 usage error.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: name -> one-line help; the module is sightline.commands.<name with - replaced by _>
COMMANDS = {
    "validate": "read and validate sensor logs or session folders, print a summary per stream",
    "new-session": "make a field-test session folder from two or more logs (copied, validated)",
    "new-plan": "write a plan of a field test (raw/<name>/plan.yaml): where observers should stand",
    "simulate": "write a simulated session folder (logs + session.yaml) and its truth file",
    "simulate-bundle": "regenerate the bundled simulated sessions in raw/ (byte for byte)",
    "run": "run the pipeline here: one run at a time, recovers a killed run, lists failed sessions",
    "config-schema": "print, write or check the config schema generated from the settings",
    "audit": "the lineage of a result down to the raw logs, checked: ok, stale, altered, missing",
}


def _selected(argv: Sequence[str]) -> str | None:
    """The command named in ``argv`` (its first argument that is not an option), if any."""
    first = next((a for a in argv if not a.startswith("-")), None)
    return first if first in COMMANDS else None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser; only the module of the command named in ``argv`` is imported (all of them
    when ``argv`` is None), so that ``sightline run`` starts without the numerical stack."""
    selected = None if argv is None else _selected(argv)
    parser = argparse.ArgumentParser(prog="sightline", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if argv is None or name == selected:
            module = importlib.import_module(f"sightline.commands.{name.replace('-', '_')}")
            module.add_arguments(p)
            p.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    try:
        args, extra = parser.parse_known_args(argv)
        # a command with PASSTHROUGH = True (``run``) hands unknown arguments on (to snakemake)
        if extra and not getattr(args._module, "PASSTHROUGH", False):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help
        return int(exc.code or 0)
    if getattr(args._module, "PASSTHROUGH", False):
        args.passthrough = list(extra)
    return int(args._module.run(args))


if __name__ == "__main__":
    sys.exit(main())
