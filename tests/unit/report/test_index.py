"""sightline.report.index: the static index page of every report under reports/."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from sightline.adapters import report as index_adapter
from sightline.report.index import collect_reports, orphaned_folders, render_index, write_index

PNG = b"\x89PNG\r\n\x1a\n" + b"\0" * 16


def make_reports(root: Path) -> None:
    files = {
        "validation/zero_error_2d.csv": "a,b\n",
        "validation/zero_error_2d.html": "<html><head><title>2-D zero error</title></head></html>",
        "validation/zero_error_2d.png": PNG,
        "simulations/mc_2d.html": "<html><title>Monte Carlo</title></html>",
        "sessions/s2/validation_A.html": "<title>s2 A</title>",
        "sessions/s1/validation_B.html": "<title>s1 B</title>",
        "sessions/s1/validation_A.html": "<title>s1 A</title>",
        "paper_comparison.html": "<title>Paper comparison</title>",
        "paper_comparison.csv": "x\n",
        "zzz_custom/thing.csv": "x\n",
        "notes.txt": "hello",
        "field_tests/my report.html": "<title>Spaces & ampersands</title>",
        ".hidden/secret.html": "no",
    }
    for rel, content in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(content if isinstance(content, bytes) else content.encode())


def test_groups_in_fixed_order(tmp_path):
    make_reports(tmp_path)
    groups = collect_reports(tmp_path)
    assert list(groups) == [
        "validation", "simulations", "field_tests", "sessions", "paper_comparison",
        "zzz_custom", "other",
    ]  # fmt: skip
    (ze,) = groups["validation"]
    assert ze.files == {
        ".csv": "validation/zero_error_2d.csv",
        ".html": "validation/zero_error_2d.html",
        ".png": "validation/zero_error_2d.png",
    }
    assert ze.title == "2-D zero error"
    assert [e.label for e in groups["sessions"]] == [
        "sessions/s1/validation_A", "sessions/s1/validation_B", "sessions/s2/validation_A",
    ]  # fmt: skip
    assert [e.label for e in groups["paper_comparison"]] == ["paper_comparison"]
    assert [e.label for e in groups["other"]] == ["notes"]


def test_index_links_every_file_offline(tmp_path):
    make_reports(tmp_path)
    out = write_index(tmp_path, tmp_path / "index.html", {"bad_session": "session.yaml: key 'x'"})
    text = out.read_text()
    hrefs = set(re.findall(r'href="([^"#]+)"', text)) | set(re.findall(r'src="([^"]+)"', text))
    anchors = set(re.findall(r'href="#([^"]+)"', text))
    assert anchors == {"validation", "simulations", "field_tests", "sessions", "paper_comparison",
                       "zzz_custom", "other"}  # fmt: skip
    assert all(f'id="{a}"' in text for a in anchors)
    listed = {
        str(p.relative_to(tmp_path)).replace(" ", "%20")
        for p in tmp_path.rglob("*")
        if p.is_file() and p.name != "index.html" and ".hidden" not in p.parts
    }
    assert hrefs == listed
    assert "secret" not in text and 'href="index.html"' not in text
    assert '<img src="validation/zero_error_2d.png"' in text
    assert "Spaces &amp; ampersands" in text
    assert "bad_session" in text and "Sessions that could not be used" in text
    assert "http://" not in text and "https://" not in text and "<script" not in text
    for h in ("Validation of the geometry", "Sessions (log validation)", "sessions/s1"):
        assert h in text


def test_index_is_deterministic_and_tracks_new_reports(tmp_path):
    make_reports(tmp_path)
    first = write_index(tmp_path, tmp_path / "index.html").read_bytes()
    assert write_index(tmp_path, tmp_path / "index.html").read_bytes() == first
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "broad.html").write_text("<title>BROAD</title>")
    second = write_index(tmp_path, tmp_path / "index.html").read_text()
    assert 'href="benchmarks/broad.html"' in second
    assert second.index("Field tests") < second.index("Benchmarks") < second.index("Comparison")


def test_empty_and_missing_reports_dir(tmp_path):
    assert collect_reports(tmp_path / "nope") == {}
    assert "No reports yet" in render_index({})


def test_index_must_live_in_reports_dir(tmp_path):
    with pytest.raises(ValueError, match="directly in"):
        write_index(tmp_path, tmp_path / "sub" / "index.html")


def test_adapter(tmp_path):
    make_reports(tmp_path)
    out = tmp_path / "index.html"
    params = SimpleNamespace(failed_sessions={}, simulated_sessions=["sim_a"])
    index_adapter.run_index([], [str(out)], params, [str(tmp_path / "index.log")])
    assert 'href="simulations/mc_2d.html"' in out.read_text()
    assert "<code>sim_a</code>" in out.read_text()
    assert "wrote" in (tmp_path / "index.log").read_text()


def test_index_names_simulated_sessions(tmp_path):
    make_reports(tmp_path)
    text = write_index(tmp_path, tmp_path / "index.html", None, ["sim_b", "sim_a"]).read_text()
    assert "Simulated data" in text
    assert text.index("<code>sim_a</code>") < text.index("<code>sim_b</code>")
    plain = write_index(tmp_path, tmp_path / "index.html").read_text()
    assert "Simulated data" not in plain


def test_folders_of_sessions_not_in_the_run_are_orphaned_not_linked(tmp_path):
    make_reports(tmp_path)
    for rel in ("field_tests/gone/metrics.html", "calibration/gone/magnetometer.csv"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("<title>gone</title>")
    assert orphaned_folders(tmp_path, ["s1", "s2"]) == ["calibration/gone", "field_tests/gone"]
    assert orphaned_folders(tmp_path, ["s1"]) == [
        "calibration/gone", "field_tests/gone", "sessions/s2",
    ]  # fmt: skip
    groups = collect_reports(tmp_path, sessions=["s1"])
    assert [e.label for e in groups["sessions"]] == [
        "sessions/s1/validation_A", "sessions/s1/validation_B",
    ]  # fmt: skip
    assert "calibration" not in groups
    assert [e.label for e in groups["field_tests"]] == ["field_tests/my report"]
    text = write_index(tmp_path, tmp_path / "index.html", sessions=["s1"]).read_text()
    assert "Orphaned outputs" in text and "<li><code>field_tests/gone/</code></li>" in text
    assert "gone/metrics.html" not in text and "sessions/s2/validation_A.html" not in text
    everything = write_index(tmp_path, tmp_path / "index.html").read_text()
    assert "Orphaned" not in everything and 'href="sessions/s2/validation_A.html"' in everything


def test_adapter_reads_the_run_s_sessions_and_summary(tmp_path):
    make_reports(tmp_path)
    summary = tmp_path / "elsewhere.csv"
    summary.write_text("session,method,status,failed_stage,error\ns1,,failed,pose,broken\n")
    out = tmp_path / "index.html"
    params = {"failed_sessions": {}, "simulated_sessions": [], "sessions": ["s1"]}
    index_adapter.run_index(
        {"summary": str(summary)}, [str(out)], params, [str(tmp_path / "index.log")]
    )
    text = out.read_text()
    assert "<code>sessions/s2/</code>" in text and "pose: broken" in text


def test_plans_group_failed_plans_and_orphaned_plans(tmp_path):
    for rel in ("plans/site/map.png", "plans/site/placements.html", "plans/gone/map.png"):
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(PNG)
    out = tmp_path / "index.html"
    write_index(tmp_path, out, sessions=[], plans=["site"], failed_plans={"bad": "plan: key 'x'"})
    page = out.read_text()
    assert "Plans of field tests" in page and 'href="plans/site/map.png"' in page
    assert "Plans that could not be used" in page and "key &#x27;x&#x27;" in page
    assert "plans/gone/" in page and 'href="plans/gone/map.png"' not in page
