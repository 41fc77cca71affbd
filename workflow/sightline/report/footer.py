"""The provenance footer of a page: what the result was made from, and how to audit it.

Built from the running job's record (:mod:`sightline.records`) and the records of its inputs,
followed to the sources: the raw logs, ``session.yaml`` and data files with their short
SHA-256 (as the stages that read them recorded them), the digest of each config section the
lineage read (the section as each session saw it: ``config.yaml`` with the session's
``params:``), the package version and one digest of every module the lineage's stages ran.
The footer names the ``sightline audit`` command that checks it all against today's files.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sightline.records import current_record, digest_of_value, read_record, relative
from sightline.report.prose import prose_html
from sightline.report.safe import Html, join_html

#: Sources listed in the sentence itself; more go into a <details> list.
INLINE_SOURCES = 12
#: Hex digits of a short digest.
SHORT = 12


@dataclass
class MadeFrom:
    """What a lineage was made from (see the module docstring)."""

    sources: dict[str, str | None] = field(default_factory=dict)
    #: {section: {session or None: digest}}
    sections: dict[str, dict[str | None, str]] = field(default_factory=dict)
    code: set[tuple[str, str]] = field(default_factory=set)
    stages: set[str] = field(default_factory=set)
    version: str = "?"

    @property
    def code_digest(self) -> str:
        text = "\n".join(f"{m} {h}" for m, h in sorted(self.code))
        return hashlib.sha256(text.encode()).hexdigest()


def made_from(record: Mapping[str, Any]) -> MadeFrom:
    """Follow ``record``'s inputs through their records down to the sources."""
    out = MadeFrom(version=str(record.get("version", "?")))
    seen: set[str] = set()
    todo = [record]
    while todo:
        rec = todo.pop()
        out.stages.add(str(rec.get("stage")))
        out.code.update((rec.get("code") or {}).items())
        params = rec.get("params") or {}
        for name, tag in (rec.get("config") or {}).items():
            views = out.sections.setdefault(str(tag.get("section", name)), {})
            views[tag.get("session")] = digest_of_value(params.get(name))
        sess = rec.get("session") or {}
        if sess.get("file"):
            out.sources.setdefault(sess["file"], sess.get("sha256"))
        for path, digest in sorted((rec.get("inputs") or {}).items()):
            if path in seen:
                continue
            seen.add(path)
            upstream = read_record(path) if Path(path).is_file() else None
            if upstream is None:
                out.sources.setdefault(path, digest)
            else:
                todo.append(upstream)
    return out


def _short(digest: str | None) -> str:
    return (digest or "-")[:SHORT]


def _sections(made: MadeFrom) -> Html:
    parts = []
    for section, views in sorted(made.sections.items()):
        digests: dict[str, list[str]] = {}
        for session, digest in views.items():
            digests.setdefault(digest, []).append(session or "")
        if len(digests) == 1:
            parts.append(prose_html("report", "footer.section", section=section,
                                    digest=_short(next(iter(digests)))))  # fmt: skip
            continue
        each = join_html(", ", (
            prose_html("report", "footer.section_view", digest=_short(d),
                       sessions=", ".join(s for s in sorted(v) if s) or "config.yaml")
            for d, v in sorted(digests.items())
        ))  # fmt: skip
        parts.append(prose_html("report", "footer.section_views", section=section, views=each))
    return join_html("; ", parts)


def footer_html(page: str | Path, record: Mapping[str, Any] | None = None) -> Html:
    """The ``<footer>`` of ``page`` (the running job's record unless ``record`` is given);
    empty outside a job."""
    rec = current_record() if record is None else record
    if rec is None:
        return Html("")
    made = made_from(rec)
    sources = [
        prose_html("report", "footer.source", path=p, digest=_short(h))
        for p, h in sorted(made.sources.items())
    ]
    if len(sources) <= INLINE_SOURCES:
        listed = join_html(", ", sources) if sources else prose_html("report", "footer.none")
        details = Html("")
    else:
        listed = prose_html("report", "footer.many", n=len(sources))
        items = join_html("", (Html(f"<li>{s}</li>") for s in sources))
        details = prose_html("report", "footer.details", n=len(sources), items=items)
    text = prose_html(
        "report",
        "footer.text",
        sources=listed,
        sections=_sections(made) if made.sections else prose_html("report", "footer.none"),
        version=made.version,
        code=_short(made.code_digest),
        modules=len(made.code),
        stages=len(made.stages),
        path=relative(page),
    )
    return Html(f'<footer class="provenance"><p>{text}</p>{details}</footer>')


def add_footer(page: str | Path) -> Path:
    """Put the footer (:func:`footer_html`) into a written page, before ``</body>``."""
    page = Path(page)
    foot = footer_html(page)
    if foot:
        text = page.read_text(encoding="utf-8")
        at = text.rfind("</body>")
        page.write_text(text[:at] + foot + "\n" + text[at:] if at >= 0 else text + foot)
    return page
