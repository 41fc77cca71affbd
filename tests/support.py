"""Paths and small helpers shared by the tests (importable: ``pythonpath`` in pyproject)."""

from __future__ import annotations

import copy
import re
import shutil
from pathlib import Path

import yaml

from sightline.workcopy import copy_pipeline

#: Root of the repository (the folder holding the Snakefile).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Test data (``tests/data``: small real and synthetic logs, BROAD excerpts).
TEST_DATA = REPO_ROOT / "tests" / "data"


def copy_repo(work: Path, sessions: list[str]) -> None:
    """A working copy of the pipeline in ``work`` with only the named ``raw/`` sessions.

    The compiled numba kernels are copied too (``keep_caches``), so that a copy that runs its
    own package (a code-edit test) does not compile every kernel again.
    """
    work.mkdir(parents=True)
    copy_pipeline(REPO_ROOT, work, keep_caches=True)
    for s in sessions:
        shutil.copytree(REPO_ROOT / "raw" / s, work / "raw" / s)


def planned_jobs(output: str) -> list[tuple[str, str]]:
    """(rule, wildcards text) of every job a Snakemake (dry-)run log announces, in order.

    A dry run shows the jobs of a group (the stages of one session share one) indented under a
    ``Group job`` heading; a local run announces each job on its own (groups are inactive).
    """
    jobs = []
    for block in re.split(r"\n(?=[ \t]*(?:local)?rule \w+:)", output):
        m = re.match(r"[ \t]*(?:local)?rule (\w+):", block)
        if m:
            w = re.search(r"wildcards: (.*)", block)
            jobs.append((m.group(1), w.group(1) if w else ""))
    return jobs


def report_outputs(folder: Path, stem: str):
    """The ``output`` namespace of a report rule: ``csv``, ``html``, ``png`` named ``stem``."""
    from types import SimpleNamespace

    return SimpleNamespace(
        **{ext: str(Path(folder) / f"{stem}.{ext}") for ext in ("csv", "html", "png")}
    )


#: The Monte Carlo studies of ``studies`` (each a rule ``<study>_chunk`` and a gather rule).
MONTE_CARLO_STUDIES = (
    "mc2d_static",
    "mc2d_distance",
    "angle_sweep_2d",
    "mc3d_static",
    "mc3d_noise_sweep",
    "mc3d_moving",
    "efficiency",
)


def tiny_studies() -> dict:
    """The ``studies`` config section at test size (a few hundred draws, coarse grids).

    400 draws in blocks of 50: eight blocks, so a study splits into up to eight non-empty
    chunks.
    """
    full = yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())
    s = copy.deepcopy(full["studies"])
    for key in MONTE_CARLO_STUDIES:
        s[key]["iterations"] = 400
        s[key]["block_draws"] = 50
    s["mc2d_distance"]["distance_step_m"] = 160.0
    s["angle_sweep_2d"].update(angle_step_deg=10.0, distance_step_m=75.0)
    s["mc3d_noise_sweep"]["level_step"] = 1.0
    s["mc3d_moving"].update(angle_step_deg=10.0, radius_step_m=100.0)
    s["efficiency"]["angles_deg"] = [30.0, 90.0, 150.0]
    return s


#: Session text a test puts into every free-text field: a script, an event-handler attribute,
#: an unclosed tag and a Markdown link with a ``javascript:`` URL.
HOSTILE_TEXT = (
    '<script>alert("x")</script><img src=x onerror=alert(2)> <marquee class="pwn" '
    '[click](javascript:alert(3)) =HYPERLINK("http://x")'
)
#: The tag names of HOSTILE_TEXT that a page must never contain as elements.
HOSTILE_TAGS = ("script", "marquee")


def live_markup(page: str) -> list[str]:
    """What in an HTML page would run or render as markup from HOSTILE_TEXT.

    Returns one line per finding: a ``<script>`` or ``<marquee>`` element, an ``on*=``
    event-handler attribute, or an ``href``/``src`` whose URL is ``javascript:``.
    """
    from html.parser import HTMLParser

    found: list[str] = []

    class Scan(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag in HOSTILE_TAGS:
                found.append(f"<{tag}> element")
            for name, value in attrs:
                if name.startswith("on"):
                    found.append(f"<{tag} {name}=...> event handler")
                url = "".join((value or "").split()).lower()
                if name in ("href", "src") and url.startswith("javascript:"):
                    found.append(f"<{tag} {name}={value!r}> javascript URL")

    Scan(convert_charrefs=True).feed(page)
    return found


def page_text(page: str) -> str:
    """The text a reader sees in an HTML page (entities decoded, tags dropped)."""
    from html.parser import HTMLParser

    parts: list[str] = []

    class Text(HTMLParser):
        def handle_data(self, data):
            parts.append(data)

    Text(convert_charrefs=True).feed(page)
    return "".join(parts)
