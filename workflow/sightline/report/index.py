"""The static index page ``reports/index.html``: every report file under ``reports/``, grouped.

The page is plain HTML with relative links (opens offline, no scripts, no external resources).
Files are grouped by their top-level folder under ``reports/`` in a fixed order (validation,
simulations, field_tests, sessions, calibration, gps_static, benchmarks, plans,
paper_comparison, then any other folder alphabetically); top-level files join the group their
name starts with (e.g. ``paper_comparison.html``) or "other". Within a group, files sharing a
folder and a stem (``x.csv`` + ``x.html``) form one entry; PNG figures are embedded as
thumbnails. The listing is sorted, so the same files give the same bytes.

Given the run's sessions (those whose stages it builds), the folders of a per-session group
(``field_tests/<s>/``, ``sessions/<s>/``, ...) of any other session (removed from ``raw/``, or
failed at discovery) are left out of the listing and named, unlinked, as orphaned outputs.
"""

from __future__ import annotations

import html
import re
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from urllib.parse import quote

from sightline import __version__
from sightline.records import is_sidecar

GROUP_ORDER = (
    "validation",
    "simulations",
    "field_tests",
    "sessions",
    "calibration",
    "gps_static",
    "benchmarks",
    "plans",
    "paper_comparison",
)
GROUP_TITLES = {
    "validation": "Validation of the geometry (zero-error models)",
    "simulations": "Simulations (Monte Carlo, covariance mapping)",
    "field_tests": "Field tests",
    "sessions": "Sessions (log validation)",
    "calibration": "Calibration",
    "gps_static": "GPS on a survey marker",
    "benchmarks": "Benchmarks",
    "plans": "Plans of field tests (where the observers should stand)",
    "paper_comparison": "Comparison with the reference report",
    "other": "Other reports",
}
#: Groups whose sub-folders are named after a session (``<group>/<session>/...``).
SESSION_GROUPS = ("field_tests", "sessions", "calibration", "gps_static")
#: File kinds in the order their links are shown.
KIND_ORDER = (".html", ".csv", ".png", ".svg", ".pdf", ".json", ".txt", ".md")
IMAGE_SUFFIXES = (".png", ".svg")
_TITLE = re.compile(r"<title>(.*?)</title>", re.IGNORECASE | re.DOTALL)

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body{{font-family:system-ui,sans-serif;margin:2em;max-width:90em;color:#222}}
h2{{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}}
h3{{margin-bottom:.3em;color:#444}}
ul.reports{{list-style:none;padding-left:0}}
ul.reports li{{margin:.35em 0}}
span.kind a{{font-size:85%;margin-left:.6em}}
code{{color:#555}}
div.thumbs{{display:flex;flex-wrap:wrap;gap:1em;margin:.5em 0 1em}}
div.thumbs figure{{margin:0;max-width:24em}}
div.thumbs img{{max-width:24em;max-height:18em;border:1px solid #ddd}}
div.thumbs figcaption{{font-size:80%;color:#555}}
p.note{{color:#444;max-width:60em}}
table{{border-collapse:collapse;font-size:90%}}
th,td{{border-bottom:1px solid #ddd;padding:.2em .6em;text-align:left}}
</style></head>
<body>
{body}
</body></html>
"""


@dataclass
class Entry:
    """Files of one report: same folder, same stem, one per kind (suffix)."""

    folder: str  # relative to reports/, POSIX, "" for top level
    stem: str
    files: dict[str, str] = field(default_factory=dict)  # suffix -> path relative to reports/
    title: str | None = None

    @property
    def label(self) -> str:
        return f"{self.folder}/{self.stem}" if self.folder else self.stem


def _group_of(rel: PurePosixPath) -> str:
    if len(rel.parts) > 1:
        return rel.parts[0]
    for name in GROUP_ORDER:
        if rel.name.startswith(name):
            return name
    return "other"


def _html_title(path: Path) -> str | None:
    try:
        head = path.read_text(errors="replace")[:4000]
    except OSError:
        return None
    m = _TITLE.search(head)
    title = " ".join(html.unescape(m.group(1)).split()) if m else ""
    return title or None


def _session_folder(rel: PurePosixPath) -> str | None:
    """``<group>/<session>`` of a file inside a per-session (or per-plan) folder, else None."""
    if len(rel.parts) > 2 and rel.parts[0] in (*SESSION_GROUPS, "plans"):
        return f"{rel.parts[0]}/{rel.parts[1]}"
    return None


def orphaned_folders(
    reports_dir: str | Path, sessions: Collection[str], plans: Collection[str] | None = None
) -> list[str]:
    """Per-session folders under ``reports_dir`` of sessions not in ``sessions``, sorted.

    ``<group>/<name>`` relative to ``reports_dir`` (group one of :data:`SESSION_GROUPS`): the
    outputs of a session that is no longer under ``raw/``; with ``plans`` (the run's plan
    ids), also the ``plans/<name>`` folders of other plans.
    """
    root = Path(reports_dir)
    known_by_group = dict.fromkeys(SESSION_GROUPS, set(sessions))
    if plans is not None:
        known_by_group["plans"] = set(plans)
    out = []
    for group, known in known_by_group.items():
        folder = root / group
        if folder.is_dir() and not folder.is_symlink():
            out += [
                f"{group}/{p.name}"
                for p in folder.iterdir()
                if p.is_dir() and not p.name.startswith(".") and p.name not in known
            ]
    return sorted(out)


def collect_reports(
    reports_dir: str | Path,
    exclude: Iterable[str | Path] = (),
    sessions: Collection[str] | None = None,
    plans: Collection[str] | None = None,
) -> dict[str, list[Entry]]:
    """Report files under ``reports_dir``, grouped and sorted.

    Parameters
    ----------
    reports_dir : path
        The reports folder.
    exclude : iterable of path
        Files to leave out (the index page itself), absolute or relative to the working dir.
    sessions : collection of str, optional
        The run's session ids: files in the folders of other sessions
        (:func:`orphaned_folders`) are left out. None: every file is listed.
    plans : collection of str, optional
        With ``sessions``, the run's plan ids: the folders of other plans are left out too.

    Returns
    -------
    dict
        ``{group: [Entry, ...]}`` with groups in display order and entries sorted by label.
        Hidden files and folders (``.name``) and provenance sidecars
        (``*.provenance.json``, :mod:`sightline.records`) are skipped.
    """
    root = Path(reports_dir)
    skip = {Path(p).resolve() for p in exclude}
    orphans = set(orphaned_folders(root, sessions, plans)) if sessions is not None else set()
    entries: dict[tuple[str, str, str], Entry] = {}
    if root.is_dir():
        for path in sorted(root.rglob("*")):
            rel = PurePosixPath(path.relative_to(root).as_posix())
            if not path.is_file() or path.resolve() in skip:
                continue
            if any(part.startswith(".") for part in rel.parts) or is_sidecar(rel):
                continue  # hidden, or the provenance record of another file
            if _session_folder(rel) in orphans:
                continue  # the outputs of a session that is no longer in the run
            group = _group_of(rel)
            folder = str(rel.parent) if str(rel.parent) != "." else ""
            key = (group, folder, rel.stem)
            entry = entries.setdefault(key, Entry(folder, rel.stem))
            entry.files[path.suffix.lower()] = str(rel)
            if path.suffix.lower() == ".html":
                entry.title = _html_title(path)
    groups: dict[str, list[Entry]] = {}
    present = {k[0] for k in entries}
    order = [g for g in GROUP_ORDER if g in present]
    order += sorted(g for g in present if g not in GROUP_ORDER and g != "other")
    order += ["other"] if "other" in present else []
    for g in order:
        groups[g] = sorted((e for k, e in entries.items() if k[0] == g), key=lambda e: e.label)
    return groups


def _href(rel: str) -> str:
    return quote(rel, safe="/")


def _kind_key(suffix: str) -> tuple[int, str]:
    return (KIND_ORDER.index(suffix) if suffix in KIND_ORDER else len(KIND_ORDER), suffix)


def _render_entries(entries: list[Entry]) -> list[str]:
    out: list[str] = []
    listed = [e for e in entries if any(s not in IMAGE_SUFFIXES for s in e.files)]
    images = [(e, s) for e in entries for s in e.files if s in IMAGE_SUFFIXES]
    if listed:
        out.append('<ul class="reports">')
        for e in listed:
            kinds = sorted((s for s in e.files if s not in IMAGE_SUFFIXES), key=_kind_key)
            main = e.files[kinds[0]]
            name = html.escape(e.title or e.stem)
            links = " ".join(
                f'<a href="{_href(e.files[s])}">{html.escape(s.lstrip(".").upper())}</a>'
                for s in kinds
            )
            out.append(
                f'<li><a href="{_href(main)}">{name}</a> <code>{html.escape(e.label)}</code>'
                f'<span class="kind">{links}</span></li>'
            )
        out.append("</ul>")
    if images:
        out.append('<div class="thumbs">')
        for e, s in sorted(images, key=lambda es: es[0].files[es[1]]):
            rel = e.files[s]
            out.append(
                f'<figure><a href="{_href(rel)}"><img src="{_href(rel)}" '
                f'alt="{html.escape(rel)}" loading="lazy"></a>'
                f"<figcaption>{html.escape(rel)}</figcaption></figure>"
            )
        out.append("</div>")
    return out


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


#: Columns of the field-test answer at the top of the index (those present in summary.csv),
#: with their headings.
ANSWER_COLUMNS = {
    "session": "Session",
    "method": "Method",
    "status": "Status",
    "est_lat_deg": "Latitude, deg",
    "est_lon_deg": "Longitude, deg",
    "ellipse95_a_m": "95% ellipse a, m",
    "ellipse95_b_m": "95% ellipse b, m",
    "n_epochs": "Epochs",
    "abs_error_m": "Error, m",
    "paper_abs_error_m": "Report's error, m",
}
SUMMARY_LINK = "field_tests/summary.html"


def _cell(column: str, value: str) -> str:
    if value and column in ("est_lat_deg", "est_lon_deg"):
        value = f"{float(value):.6f}"
    elif value and column.endswith("_m"):
        value = f"{float(value):.2f}"
    return f"<td>{html.escape(value)}</td>"


def _answer(rows: Sequence[Mapping[str, str]]) -> list[str]:
    """The field-test summary as the page's opening table (rows of ``summary.csv``)."""
    if not rows:
        return []
    cols = [c for c in ANSWER_COLUMNS if c in rows[0]]
    out = [
        "<h2>Field tests: where the targets are</h2>",
        f'<p class="note">One row per session and method, from <a href="{SUMMARY_LINK}">'
        "the field-test summary</a> (all its columns, the CSV twin and the figures). "
        "<code>no_solution</code>: every epoch was excluded (its counts say why); "
        "<code>failed</code>: the session could not be used (listed below).</p>",
        "<table><tr>" + "".join(f"<th>{ANSWER_COLUMNS[c]}</th>" for c in cols) + "</tr>",
    ]
    out += ["<tr>" + "".join(_cell(c, r.get(c) or "") for c in cols) + "</tr>" for r in rows]
    return [*out, "</table>"]


def render_index(
    groups: Mapping[str, list[Entry]],
    failed_sessions: Mapping[str, str] | None = None,
    simulated_sessions: Sequence[str] = (),
    title: str = "Sightline reports",
    answer: Sequence[Mapping[str, str]] = (),
    failed_plans: Mapping[str, str] | None = None,
    orphaned: Sequence[str] = (),
) -> str:
    """The index page's HTML text (deterministic for the same groups and failures).

    The page opens with the answer (``answer``: the rows of the field-test summary) and the
    sessions that failed, then lists every report. ``simulated_sessions`` (ids of sessions
    marked ``simulated: true``) are named in a notice: their results come from simulated
    stand-in recordings, not real ones. ``orphaned`` (folders relative to ``reports/``, see
    :func:`orphaned_folders`) are named without links.
    """
    n_files = sum(len(e.files) for entries in groups.values() for e in entries)
    body = [f"<h1>{html.escape(title)}</h1>", *_answer(answer)]
    for heading, failed in (("Sessions", failed_sessions), ("Plans", failed_plans)):
        if failed:
            body.append(f"<h2>{heading} that could not be used</h2><ul>")
            body += [
                f"<li><code>{html.escape(sid)}</code>: {html.escape(msg)}</li>"
                for sid, msg in sorted(failed.items())
            ]
            body.append("</ul>")
    if orphaned:
        body.append(
            '<h2 id="orphaned">Orphaned outputs</h2><p class="note">These folders under '
            "<code>reports/</code> hold the outputs of an earlier run for sessions (or plans) "
            "that this run does not build: no longer in <code>raw/</code>, or a "
            "<code>session.yaml</code> that can no longer be used (listed above). They are "
            "not listed below. Delete them, or put the session back.</p><ul>"
        )
        body += [f"<li><code>{html.escape(f)}/</code></li>" for f in orphaned]
        body.append("</ul>")
    body += [
        f'<p class="note">Every report the pipeline made under <code>reports/</code>: '
        f"{_plural(n_files, 'file')} in {_plural(len(groups), 'group')}. Tables are HTML "
        f"pages with a CSV twin "
        f"(machine-readable); figures are PNG. Built by sightline {html.escape(__version__)}.</p>",
    ]
    if simulated_sessions:
        names = ", ".join(f"<code>{html.escape(s)}</code>" for s in sorted(simulated_sessions))
        body.append(
            '<p class="note"><strong>Simulated data.</strong> These sessions are simulated '
            "stand-in recordings (made by <code>sightline simulate</code> from the reference "
            "report's geometry and error figures; the report's own recordings are not public): "
            f"{names}. Their field-test results show how the pipeline behaves on report-like "
            "data; they are not measurements of real phones.</p>"
        )
    if not groups:
        body.append('<p class="note">No reports yet.</p>')
    else:
        body.append(
            '<p class="toc">'
            + " · ".join(
                f'<a href="#{html.escape(g)}">{html.escape(GROUP_TITLES.get(g, g))}</a>'
                for g in groups
            )
            + "</p>"
        )
    for group, entries in groups.items():
        body.append(
            f'<h2 id="{html.escape(group)}">{html.escape(GROUP_TITLES.get(group, group))}</h2>'
        )
        by_folder: dict[str, list[Entry]] = {}
        for e in entries:
            by_folder.setdefault(e.folder, []).append(e)
        for folder in sorted(by_folder):
            depth = len(PurePosixPath(folder).parts) if folder else 0
            if depth > 1:  # a sub-folder of the group (e.g. sessions/<id>)
                body.append(f"<h3>{html.escape(folder)}</h3>")
            body += _render_entries(by_folder[folder])
    return PAGE.format(title=html.escape(title), body="\n".join(body))


def write_index(
    reports_dir: str | Path,
    out_path: str | Path,
    failed_sessions: Mapping[str, str] | None = None,
    simulated_sessions: Sequence[str] = (),
    answer: Sequence[Mapping[str, str]] = (),
    sessions: Collection[str] | None = None,
    failed_plans: Mapping[str, str] | None = None,
    plans: Collection[str] | None = None,
) -> Path:
    """Write ``out_path`` (inside ``reports_dir``) listing every other file under ``reports_dir``.

    Links are relative to ``out_path``'s folder, which must be ``reports_dir`` itself;
    ``answer`` (rows of the field-test summary) opens the page; ``failed_plans`` ({plan:
    message}) are listed after the failed sessions. With ``sessions`` (the run's session ids),
    the folders of other sessions (and with ``plans``, of other plans) are named as orphaned,
    not listed.
    """
    out_path = Path(out_path)
    if out_path.parent.resolve() != Path(reports_dir).resolve():
        raise ValueError(f"{out_path}: the index must be written directly in {reports_dir}")
    groups = collect_reports(reports_dir, exclude=[out_path], sessions=sessions, plans=plans)
    orphaned = orphaned_folders(reports_dir, sessions, plans) if sessions is not None else []
    page = render_index(
        groups,
        failed_sessions,
        simulated_sessions,
        answer=answer,
        failed_plans=failed_plans,
        orphaned=orphaned,
    )
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(page)
    return out_path
