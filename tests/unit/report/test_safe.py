"""Session text is inert where it meets HTML (escaped) and CSV (no spreadsheet formulas)."""

from __future__ import annotations

import polars as pl
import pytest
from support import HOSTILE_TEXT, live_markup, page_text

from sightline.field import pages
from sightline.report.index import collect_reports, render_index
from sightline.report.prose import prose_html
from sightline.report.safe import (
    Html,
    csv_safe_cell,
    csv_safe_frame,
    csv_unguard_cell,
    escape_text,
    html_format,
    join_html,
)
from sightline.report.tables import gt_table, read_csv, write_csv, write_html_page
from sightline.validation.report import page_notes


def test_escape_text_and_html_format():
    assert escape_text('<a href="x">&\'') == "&lt;a href=&quot;x&quot;&gt;&amp;&#x27;"
    kept = Html("<b>kept</b>")
    assert escape_text(kept) is kept
    out = html_format(
        "<b>{s}</b> {t[a]:.2f} {h} {r!r} {n}", s="<i>", t={"a": 1.234}, h=kept, r="<", n=-3
    )
    assert out == "<b>&lt;i&gt;</b> 1.23 <b>kept</b> &#x27;&lt;&#x27; -3"
    assert isinstance(out, Html)
    # nested pieces are escaped exactly once
    inner = html_format("<i>{x}</i>", x="a&b")
    assert html_format("<p>{y}</p>", y=inner) == "<p><i>a&amp;b</i></p>"
    assert join_html(" & ", [inner, "<x>"]) == "<i>a&amp;b</i> &amp; &lt;x&gt;"


def test_page_escapes_title_notes_images_and_tables(tmp_path):
    df = pl.DataFrame({"text": [HOSTILE_TEXT, "ok"], "value": [-1.5, 2.0]})
    table = gt_table(df, HOSTILE_TEXT, subtitle=HOSTILE_TEXT, source_note=HOSTILE_TEXT)
    path = write_html_page(
        tmp_path / "page.html",
        HOSTILE_TEXT,
        [table],
        [HOSTILE_TEXT, Html("<b>trusted</b>")],
        ['fig "x"<y>.png'],
    )
    text = path.read_text()
    assert live_markup(text) == []
    assert "<script" not in text.lower() and "<marquee" not in text.lower()
    # the reader sees the text as written: title, note, table title, subtitle, cell, source
    assert page_text(text).count(HOSTILE_TEXT) >= 6
    assert "<b>trusted</b>" in text
    assert 'src="fig%20%22x%22%3Cy%3E.png"' in text


def test_field_pages_escape_session_text():
    df = pl.DataFrame({"quantity": ["q"], "sightline": ["1"], "report": ["2"]})
    metrics = pl.DataFrame({"observers": ["A+B"], "method": ["m"], "n_epochs": [3]})
    obs = pl.DataFrame({"observer": ["A"], "n_fixes": [3]})
    page = pages.metrics_page("s1", HOSTILE_TEXT, df, metrics, obs)
    failed = {
        "failed_stage": "check_session",
        "error": f"raw/bad/session.yaml: key {HOSTILE_TEXT!r}",
    }
    summary = pages.summary_page(df, {"bad": failed})
    gps = pages.gps_static_page("g1", HOSTILE_TEXT, df)
    for p in (page, summary, gps):
        body = "\n".join(map(escape_text, p.notes)) + "".join(t.as_raw_html() for t in p.tables)
        assert live_markup(body) == [] and "<script" not in body
        assert HOSTILE_TEXT in page_text(body)
    assert page.notes[0].startswith("Field test <b>s1</b>. &lt;script&gt;")
    assert "<b>bad</b> (failed in check_session): raw/bad/session.yaml" in summary.notes[-1]


def test_validation_verdict_escapes_the_log_name():
    report = {
        "usable": True,
        "source": f"raw/s/{HOSTILE_TEXT}.txt",
        "format": "sensorfusion",
        "kind": "field_test",
        "problems": [],
        "warnings": [f"line 3: {HOSTILE_TEXT}"],
        "time": {"window_s": None, "base": "b", "unit_s": 1, "t0_raw": 0, "log_span_s": [0, 1]},
        "gps": {"fixes": 1, "by_provider": {"gps": 1}},
        "nan_policy": "n",
    }
    notes = page_notes(report)
    assert notes[0].startswith("<b>raw/s/&lt;script&gt;")
    body = "\n".join(map(escape_text, notes))
    assert live_markup(body) == [] and HOSTILE_TEXT in page_text(body)


def test_prose_html_keeps_markup_and_escapes_values():
    out = prose_html("field", "metrics.session", session="s", description="<i>d</i>")
    assert out == "Field test <b>s</b>. &lt;i&gt;d&lt;/i&gt;"


def test_index_escapes_failed_session_errors(tmp_path):
    (tmp_path / "a.csv").write_text("x\n1\n")
    page = render_index(collect_reports(tmp_path), {"bad": HOSTILE_TEXT})
    assert live_markup(page) == [] and HOSTILE_TEXT in page_text(page)


@pytest.mark.parametrize(
    ("cell", "written"),
    [
        ("=HYPERLINK(1)", "'=HYPERLINK(1)"),
        ("+A1", "'+A1"),
        ("-2+3", "'-2+3"),
        ("@SUM(A1)", "'@SUM(A1)"),
        ("\t=1", "'\t=1"),
        ("\r=1", "'\r=1"),
        ("'=1", "''=1"),  # one more quote, so that reading back is exact
        ("-3.25", "-3.25"),  # a number stays a number
        ("+1e-3", "+1e-3"),
        ("-", "-"),  # a lone placeholder
        ("A=1", "A=1"),
        ("", ""),
        (None, None),
        (-2.0, -2.0),
    ],
)
def test_csv_guard_cell(cell, written):
    assert csv_safe_cell(cell) == written
    assert csv_unguard_cell(csv_safe_cell(cell)) == cell


def test_csv_guard_text_columns_only_and_reads_back(tmp_path):
    cells = ["=1+2", "-3.5", "-A+B", "ok", None, "@x", "'-x", "-"]
    df = pl.DataFrame({"text": cells, "num": [-1.5, 2, -3, 4, 5, 6, 7, -8.0]})
    assert csv_safe_frame(df)["text"].to_list() == [csv_safe_cell(c) for c in cells]
    path = write_csv(df, tmp_path / "t.csv")
    raw = pl.read_csv(path)
    assert raw["num"].to_list() == df["num"].to_list()  # negative numbers stay numbers
    assert raw["text"].to_list() == [csv_safe_cell(c) for c in cells]
    assert not any(c.startswith(("=", "+", "@")) for c in raw["text"].drop_nulls())
    assert read_csv(path).equals(df)


def test_dollars_in_a_description_do_not_break_the_figure(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sightline.field.scene import session_title

    title = session_title("s", r"costs $5, or $\frac{$ in TeX")
    fig, _ = plt.subplots()
    fig.suptitle(title)
    fig.savefig(tmp_path / "t.png")  # TeX between two "$" would fail to parse
    plt.close(fig)
    assert title == "s\n" + r"costs \$5, or \$\frac{\$ in TeX"
