"""``sightline simulate-bundle RAW_DIR --truth-dir DIR``: regenerate the bundled sessions.

Every scenario under ``--scenarios`` (default ``data/scenarios``) is simulated into
``RAW_DIR/<session>/`` with its truth file at ``DIR/<session>.json``; with the fixed seeds of
the scenarios the output is byte-identical to the committed bundle.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from sightline.errors import SightlineError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("raw_dir", type=Path, help="folder of session folders to (re)write")
    parser.add_argument("--truth-dir", type=Path, required=True, help="folder of truth files")
    parser.add_argument(
        "--scenarios", type=Path, default=Path("data/scenarios"), help="folder of scenario files"
    )
    parser.add_argument("--only", nargs="*", default=None, help="session ids to regenerate")


def run(args: argparse.Namespace) -> int:
    from sightline.simulate import load_scenario, simulate_session

    files = sorted(args.scenarios.glob("*.yaml"))
    if not files:
        print(f"error: no scenario files in {args.scenarios}", file=sys.stderr)
        return 1
    failed = 0
    for path in files:
        rel = Path(os.path.relpath(path)) if not path.is_absolute() else path
        try:
            scenario = load_scenario(rel)
            sid = scenario["session"]
            if args.only and sid not in args.only:
                continue
            outdir = args.raw_dir / sid
            simulate_session(scenario, outdir, args.truth_dir / f"{sid}.json", scenario_path=rel)
        except SightlineError as exc:
            print(f"error: {exc}", file=sys.stderr)
            failed += 1
            continue
        expected = {"session.yaml"} | {r["log"] for r in scenario["recordings"].values()}
        extra = sorted(p.name for p in outdir.iterdir() if p.name not in expected)
        note = f" (left alone: {extra})" if extra else ""
        print(f"{outdir}{note}")
    return 1 if failed else 0
