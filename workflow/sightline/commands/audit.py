"""``sightline audit PATH... | --all | --rebuild PATH``: where a result comes from, and whether
it is still what today's logs, config and code give.

``sightline audit PATH...`` prints the lineage of each file as a tree, from its provenance
record down to the raw logs and ``session.yaml`` (for studies and benchmarks: the config
sections, data and benchmark files they read), each node with its stage, short SHA-256 and a
verdict: ``ok``, ``stale`` (an input changed, a parameter as the session sees it today or a
module of the code differs: which key or module, old and new), ``altered`` (the file's content
no longer matches its recorded hash) or ``missing``. Every file is rehashed.

``--all`` checks every output of the run in one pass (each file hashed once) and lists what is
not ``ok``, then the counts per verdict. ``--rebuild PATH`` rebuilds the lineage of PATH in a
temporary folder with today's config and code and compares it with the files here.

Run it in the repository root (records hold paths relative to it). Exit status: 0 everything
checked is ``ok`` (``--rebuild``: no difference), 1 something is not, 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="*", type=Path, metavar="PATH", help="files to audit")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--all", action="store_true", help="check every output of the run")
    mode.add_argument(
        "--rebuild",
        action="store_true",
        help="rebuild the lineage of PATH in a temporary folder and compare",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.add_argument("--params", action="store_true", help="print the recorded parameters")
    parser.add_argument("--code", action="store_true", help="print the recorded code modules")
    parser.add_argument("--depth", type=int, default=None, help="show the tree to this depth")
    parser.add_argument(
        "--configfile",
        type=Path,
        default=Path("config/config.yaml"),
        help="today's config (default: config/config.yaml)",
    )
    rebuild = parser.add_argument_group("--rebuild")
    rebuild.add_argument("--cores", type=int, default=2, help="cores for the rebuild")
    rebuild.add_argument("--keep", action="store_true", help="keep the temporary folder")
    rebuild.add_argument(
        "--rtol", type=float, default=None, help="relative tolerance of table values"
    )
    rebuild.add_argument(
        "--atol", type=float, default=None, help="absolute tolerance of table values"
    )


def _usage(message: str) -> int:
    print(f"sightline audit: {message}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    if args.all and args.paths:
        return _usage("--all takes no PATH")
    if not args.all and not args.paths:
        return _usage("give a PATH, --all, or --rebuild PATH")
    if args.rebuild:
        if len(args.paths) != 1:
            return _usage("--rebuild takes one PATH")
        from sightline.audit.rebuild import rebuild

        return rebuild(args)
    from sightline.audit.lineage import Lineage
    from sightline.audit.render import as_json, counts_line, summary, tree
    from sightline.audit.today import Today

    start = time.perf_counter()
    lineage = Lineage(Today(args.configfile))
    strays = None
    if args.all:
        strays = lineage.add_run()
    else:
        lineage.add(args.paths)
    lineage.check()
    seconds = time.perf_counter() - start
    if args.json:
        body = as_json(lineage, args.params, args.code, strays, seconds)
        print(json.dumps(body, indent=1, sort_keys=True))
    elif args.all:
        print("\n".join(summary(lineage, strays or [], seconds)))
    else:
        for root in lineage.roots:
            print("\n".join(tree(lineage, root, args.params, args.code, args.depth)))
        print(counts_line(lineage.counts()))
    return 0 if all(n.verdict == "ok" for n in lineage.reachable()) else 1
