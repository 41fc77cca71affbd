"""``sightline simulate SCENARIO.yaml OUTDIR [--truth PATH]``: write one simulated session."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sightline.errors import SightlineError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path, help="scenario file (see data/scenarios/)")
    parser.add_argument("outdir", type=Path, help="session folder to write (created)")
    parser.add_argument(
        "--truth",
        type=Path,
        default=None,
        help="truth file to write (default: OUTDIR.truth.json beside the folder, never inside it)",
    )


def run(args: argparse.Namespace) -> int:
    from sightline.simulate import load_scenario, simulate_session

    truth = args.truth or args.outdir.with_name(args.outdir.name + ".truth.json")
    if args.outdir.resolve() in truth.resolve().parents:
        print(f"error: --truth {truth} must be outside the session folder", file=sys.stderr)
        return 2
    try:
        scenario = load_scenario(args.scenario)
        simulate_session(scenario, args.outdir, truth, scenario_path=args.scenario)
    except SightlineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.outdir} and {truth}")
    return 0
