"""``sightline new-plan raw/<name> --target LAT,LON ...``: a plan of a field test in one command.

Writes ``raw/<name>/plan.yaml`` (docs/planning.md): the approximate target (a point, or an
area: ``--radius`` makes it a circle, ``--target-polygon`` a GeoJSON Polygon file), the fixed
observers (``--fixed A=LAT,LON`` once each), how many free observers and where they may stand
(``--ring MIN,MAX`` ranges in metres around the target, or ``--box SOUTH,WEST,NORTH,EAST``),
and the expected conditions. The plan is checked as the pipeline will check it
(:func:`sightline.sessions.discovery.validate_plan_spec`) before anything is written; the
next ``make`` plans it into ``reports/plans/<name>/``.

An existing ``plan.yaml`` is refused unless ``--force``. The folder may hold a session
(``session.yaml`` and logs) or receive it later: the plan sits beside it.

Exit status: 0 the plan was written; 1 the plan is not valid (the message names the key;
nothing is written); 2 usage error.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import yaml

from sightline.errors import SightlineError
from sightline.sessions.discovery import (
    PLAN_FILE,
    SESSION_ID,
    load_schema,
    read_yaml,
    validate_plan_spec,
)

HEADER = (
    "# Written by `sightline new-plan` (docs/planning.md); edit it freely: `make` plans it into\n"
    "# reports/plans/<this folder's name>/.\n"
)


def _numbers(text: str, count: tuple[int, ...], what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise SightlineError(
            f"{what}: expected numbers separated by commas, got {text!r}"
        ) from None
    if len(values) not in count:
        raise SightlineError(
            f"{what}: expected {' or '.join(map(str, count))} numbers, got {text!r}"
        )
    return values


def _point(text: str, what: str) -> dict[str, float]:
    v = _numbers(text, (2, 3), what)
    out = {"lat": v[0], "lon": v[1]}
    if len(v) == 3:
        out["alt_m"] = v[2]
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="plan folder, e.g. raw/my_test")
    parser.add_argument("--target", required=True, metavar="LAT,LON[,ALT]", help="the target")
    area = parser.add_mutually_exclusive_group()
    area.add_argument("--radius", type=float, help="target area: a circle of this radius (m)")
    area.add_argument(
        "--target-polygon", type=Path, help="target area: a GeoJSON file holding a Polygon"
    )
    parser.add_argument(
        "--fixed",
        action="append",
        default=[],
        metavar="ID=LAT,LON[,ALT]",
        help="an observer whose place is fixed (once per observer)",
    )
    parser.add_argument("--free", type=int, default=1, help="free observers to place (1 or 2)")
    parser.add_argument("--names", default=None, help="ids of the free observers, comma-separated")
    region = parser.add_mutually_exclusive_group(required=True)
    region.add_argument(
        "--ring", metavar="MIN,MAX", help="free region: ranges (m) around the target"
    )
    region.add_argument("--box", metavar="S,W,N,E", help="free region: a lat/lon box (deg)")
    parser.add_argument("--resolution", type=float, default=None, help="grid spacing (m)")
    parser.add_argument("--duration", type=float, default=None, help="recording length (s)")
    parser.add_argument("--holding", choices=["hand_held", "tripod"], default=None)
    parser.add_argument("--method", choices=["2d", "ls3d", "ls3d_weighted"], default=None)
    parser.add_argument("--positions", choices=["gps", "surveyed"], default=None)
    parser.add_argument(
        "--uncalibrated", action="store_true", help="no magnetometer calibration session"
    )
    parser.add_argument("--description", default=None)
    parser.add_argument("--force", action="store_true", help="overwrite an existing plan.yaml")


def build_spec(args: argparse.Namespace) -> dict[str, Any]:
    """The ``plan.yaml`` mapping of the command line (raises ``SightlineError``)."""
    centre = _point(args.target, "--target")
    if args.radius is not None:
        target: dict[str, Any] = {"circle": {**centre, "radius_m": args.radius}}
    elif args.target_polygon is not None:
        body = read_yaml(args.target_polygon)  # JSON is YAML
        geom = body.get("geometry", body) if isinstance(body, dict) else body
        if isinstance(body, dict) and body.get("type") == "FeatureCollection":
            geom = body["features"][0]["geometry"] if body.get("features") else None
        target = {"polygon": geom}
    else:
        target = {"point": centre}
    fixed = {}
    for item in args.fixed:
        name, sep, where = item.partition("=")
        if not sep:
            raise SightlineError(f"--fixed {item!r}: expected ID=LAT,LON[,ALT]")
        fixed[name] = _point(where, f"--fixed {name}")
    if args.ring:
        lo, hi = _numbers(args.ring, (2,), "--ring")
        region = {"ring": {"min_range_m": lo, "max_range_m": hi}}
    else:
        s, w, n, e = _numbers(args.box, (4,), "--box")
        region = {"box": {"south": s, "west": w, "north": n, "east": e}}
    free: dict[str, Any] = {"count": args.free, "region": region}
    if args.names:
        free["names"] = args.names.split(",")
    if args.resolution is not None:
        free["resolution_m"] = args.resolution
    conditions = {"magnetometer_calibrated": not args.uncalibrated}
    for key, value in (
        ("duration_s", args.duration),
        ("holding", args.holding),
        ("method", args.method),
        ("positions", args.positions),
    ):
        if value is not None:
            conditions[key] = value
    spec: dict[str, Any] = {}
    if args.description:
        spec["description"] = args.description
    spec["target"] = target
    if fixed:
        spec["fixed_observers"] = fixed
    spec["free_observers"] = free
    spec["conditions"] = conditions
    return spec


def run(args: argparse.Namespace) -> int:
    folder: Path = args.folder
    path = folder / PLAN_FILE
    if not SESSION_ID.match(folder.name):
        print(f"{folder}: a plan id must use only letters, digits, _ and -", file=sys.stderr)
        return 1
    if path.exists() and not args.force:
        print(f"{path} exists; use --force to overwrite it", file=sys.stderr)
        return 1
    try:
        spec = json.loads(json.dumps(build_spec(args)))  # plain types, as YAML reads them back
        validate_plan_spec(path, spec, load_schema("plan.schema.yaml"))
    except SightlineError as exc:
        print(str(exc), file=sys.stderr)
        return 1
    folder.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    print(f"wrote {path}; `make` plans it into reports/plans/{folder.name}/")
    return 0
