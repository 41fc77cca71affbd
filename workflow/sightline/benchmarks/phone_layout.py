"""Layout of the smartphone attitude benchmark (an upstream checkout): the trial list and
where each trial's files are. Standard library only (the workflow lists inputs with it).

The list is ``trials.json`` when present, else the ``loadTest`` calls of the authors'
``src/Benchmark/AttitudeBenchmarks.m``; see :mod:`sightline.benchmarks.phone`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sightline.errors import SightlineError

#: Calibration-session prefixes of trials.json / AttitudeBenchmarks.m -> device names.
CALIBRATION_DEVICES = {"N5": "Nexus5", "i4": "iPhone4S", "i5": "iPhone5"}
#: Devices per platform folder.
PLATFORMS = {"Nexus5": "android", "iPhone4S": "ios", "iPhone5": "ios"}


@dataclass(frozen=True)
class TrialSpec:
    """One trial of the list (trials.json or AttitudeBenchmarks.m)."""

    name: str
    person: str
    device: str
    disturbed: bool
    motion: str
    bad_intervals_s: tuple[tuple[float, float], ...]
    calibration: str  # e.g. "N5d2"
    split: str = ""

    @property
    def platform(self) -> str:
        """``android`` or ``ios``."""
        return PLATFORMS.get(self.device, "ios" if self.device.startswith("iPhone") else "android")


# --------------------------------------------------------------------------- the trial list
def _spec_from_mapping(d: Mapping[str, Any]) -> TrialSpec:
    return TrialSpec(
        name=str(d["name"]),
        person=str(d.get("person", "")),
        device=str(d["device"]),
        disturbed=bool(d["disturbed"]),
        motion=str(d["motion"]).lower(),
        bad_intervals_s=tuple((float(a), float(b)) for a, b in d.get("bad_intervals_s") or []),
        calibration=str(d["calibration"]),
        split=str(d.get("split", "")),
    )


_LOADTEST = re.compile(
    r"loadTest\(\s*'(?P<name>[^']+)'\s*,\s*'(?P<person>[^']*)'\s*,\s*'(?P<device>[^']+)'\s*,"
    r"\s*(?P<dist>true|false)\s*,\s*'(?P<motion>[^']+)'\s*,\s*\[(?P<bad>[^\]]*)\]\s*,"
    r"\s*'(?P<cal>[^']+)'\s*\)"
)


def parse_attitude_benchmarks_m(text: str) -> list[TrialSpec]:
    """The trials of the authors' ``AttitudeBenchmarks.m`` (its ``loadTest`` calls)."""
    out = []
    for m in _LOADTEST.finditer(text):
        nums = [float(v) for v in re.split(r"[\s,;]+", m["bad"].strip()) if v]
        if len(nums) % 2:
            raise SightlineError(f"loadTest('{m['name']}'): odd number of bad-interval bounds")
        bad = [(nums[i], nums[i + 1]) for i in range(0, len(nums), 2)]
        out.append(
            _spec_from_mapping(
                {
                    "name": m["name"],
                    "person": m["person"],
                    "device": m["device"],
                    "disturbed": m["dist"] == "true",
                    "motion": m["motion"],
                    "bad_intervals_s": bad,
                    "calibration": m["cal"],
                }
            )
        )
    return out


def trial_list(root: str | Path) -> list[TrialSpec]:
    """Every trial the folder lists (``trials.json``, else ``src/Benchmark/AttitudeBenchmarks.m``).

    Raises ``SightlineError`` when neither exists or the list cannot be read.
    """
    root = Path(root)
    listing = root / "trials.json"
    if listing.is_file():
        try:
            data = json.loads(listing.read_text())
            return [_spec_from_mapping(d) for d in data["trials"]]
        except (ValueError, KeyError, TypeError) as exc:
            raise SightlineError(f"{listing}: not a trial list ({exc})") from exc
    source = root / "src" / "Benchmark" / "AttitudeBenchmarks.m"
    if source.is_file():
        specs = parse_attitude_benchmarks_m(source.read_text(errors="replace"))
        if specs:
            return specs
        raise SightlineError(f"{source}: no loadTest(...) calls found")
    raise SightlineError(
        f"{root}: neither trials.json nor src/Benchmark/AttitudeBenchmarks.m: not a checkout of "
        "the smartphone attitude benchmark"
    )


def trial_folder(root: str | Path, spec: TrialSpec) -> Path:
    """``datasets/<platform>/<trial>``."""
    return Path(root) / "datasets" / spec.platform / spec.name


def truth_file(root: str | Path, spec: TrialSpec) -> Path:
    """``datasets/qualisys/<trial>.mat``."""
    return Path(root) / "datasets" / "qualisys" / f"{spec.name}.mat"


def calibration_folders(root: str | Path, spec: TrialSpec) -> dict[str, Path]:
    """The ``calib_{acc,gyr,mag}_<device>_d<k>`` folders the trial names (``N5d2`` ...)."""
    m = re.fullmatch(r"([A-Za-z]+\d?)d(\d+)", spec.calibration)
    if not m or m[1] not in CALIBRATION_DEVICES:
        raise SightlineError(
            f"trial {spec.name}: calibration {spec.calibration!r} is not of the form N5d2 / i5d3"
        )
    device, day = CALIBRATION_DEVICES[m[1]], m[2]
    base = Path(root) / "datasets" / spec.platform
    return {s: base / f"calib_{s}_{device}_d{day}" for s in ("acc", "gyr", "mag")}


def available_trials(root: str | Path) -> list[TrialSpec]:
    """The listed trials whose phone folder, truth file and gyro/mag calibrations exist."""
    out = []
    for spec in trial_list(root):
        try:
            cal = calibration_folders(root, spec)
        except SightlineError:
            continue
        if (
            trial_folder(root, spec).is_dir()
            and truth_file(root, spec).is_file()
            and cal["gyr"].is_dir()
            and cal["mag"].is_dir()
        ):
            out.append(spec)
    return out


def trial_inputs(root: str | Path) -> list[str]:
    """Every file the benchmark reads (Snakemake inputs): the list, each available trial's
    folder files, truth and calibration recordings; sorted, without duplicates."""
    root = Path(root)
    files: set[Path] = set()
    for name in ("trials.json", "src/Benchmark/AttitudeBenchmarks.m"):
        if (root / name).is_file():
            files.add(root / name)
            break
    for spec in available_trials(root):
        folders = [trial_folder(root, spec), *calibration_folders(root, spec).values()]
        for folder in folders:
            if folder.is_dir():
                files.update(p for p in folder.iterdir() if p.is_file())
        files.add(truth_file(root, spec))
    return sorted(str(p) for p in files)
