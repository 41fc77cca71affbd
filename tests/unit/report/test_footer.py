"""The provenance footer of a page: the sources with short hashes (followed through the
upstream records), the config section digests, version, code digest, the audit command."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import polars as pl
from support import HOSTILE_TEXT, live_markup, page_text

from sightline import records as rc
from sightline.provenance import write_parquet
from sightline.report.footer import made_from
from sightline.report.tables import write_html_page


def _job(stage, inputs, outputs, params, session=None):
    wc = SimpleNamespace(session=session) if session else SimpleNamespace()
    code = {"adapter": "m:f", "modules": {f"workflow/sightline/{stage}.py": "ab" * 32}}
    return rc.make_job(stage, inputs, outputs, {**params, "code": code}, wc)


def test_the_footer_names_the_logs_sections_code_and_the_audit_command(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = Path("raw/s") / f"A {HOSTILE_TEXT[:20]}.txt"  # a log name from session text
    log.parent.mkdir(parents=True)
    log.write_text("1,2\n")
    Path("raw/s/session.yaml").write_text("kind: field_test\n")
    rc.register_sessions({"s": SimpleNamespace(folder=Path("raw/s"))})
    section = rc.tagged({"q": 1.5}, "fusion", "s")
    Path("intermediate/s").mkdir(parents=True)
    with rc.job_context(
        _job("fuse", [str(log)], ["intermediate/s/o.parquet"], {"fusion": section}, "s")
    ):
        write_parquet(pl.DataFrame({"x": [1.0]}), "intermediate/s/o.parquet", "fuse")
    studies = rc.tag_config({"studies": {"a": {"seed": 1}}})["studies"]["a"]
    page = "reports/s/p.html"
    with rc.job_context(_job("report", ["intermediate/s/o.parquet"], [page], {"study": studies})):
        write_html_page(page, "T", notes=["n"])
    text = Path(page).read_text()
    assert live_markup(text) == []
    footer = page_text(text[text.index('<footer class="provenance"') :])
    assert f"{log.as_posix()} {rc.sha256_file(log)[:12]}" in footer
    assert f"raw/s/session.yaml {rc.sha256_file('raw/s/session.yaml')[:12]}" in footer
    assert f"fusion {rc.digest_of_value({'q': 1.5})[:12]}" in footer
    assert f"studies.a {rc.digest_of_value({'seed': 1})[:12]}" in footer
    made = made_from(rc.read_record(page))
    assert made.stages == {"fuse", "report"} and len(made.code) == 2
    assert f"code digest {made.code_digest[:12]} (2 modules of 2 stages)" in footer
    assert f"sightline audit {page}" in footer and f"sightline audit --rebuild {page}" in footer
    # the footer is part of the page's content: the record's digest covers it
    assert rc.read_record(page)["content"] == rc.content_digest(Path(page).read_bytes(), "html")


def test_no_footer_outside_a_job(tmp_path):
    write_html_page(tmp_path / "p.html", "T", notes=["n"])
    assert "<footer" not in (tmp_path / "p.html").read_text()
