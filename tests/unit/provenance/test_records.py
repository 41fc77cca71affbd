"""Provenance records (sightline.records): one record per job, embedded per format or in a
sidecar, self-verifying (the content digest finds an edit), deterministic, relative paths."""

from __future__ import annotations

import copy
import json
import os
import pickle
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import polars as pl
import pytest

from sightline import records as rc
from sightline.provenance import read_provenance, write_json, write_parquet
from sightline.report.figures import new_figure, save_figure
from sightline.report.tables import write_csv, write_html_page
from sightline.sessions.discovery import deep_merge


@pytest.fixture
def job(tmp_path, monkeypatch):
    """A job in a working directory ``tmp_path`` with one input and four outputs."""
    monkeypatch.chdir(tmp_path)
    Path("raw/s").mkdir(parents=True)
    Path("raw/s/A.txt").write_text("1,2,3\n")
    Path("raw/s/session.yaml").write_text("kind: field_test\n")
    rc.register_sessions({"s": SimpleNamespace(folder=Path("raw/s"))})
    section = rc.tagged({"min_angle_deg": 10.0}, "intersection", "s")
    params = {
        "intersection": section,
        "mode": "x",
        "code": {"adapter": "m:f", "modules": {"a.py": "0" * 64}},
    }
    outputs = ["out/t.csv", "out/t.csv.provenance.json", "out/f.png", "out/p.html", "out/d.parquet"]
    j = rc.make_job(
        "stage_x", [str(tmp_path / "raw/s/A.txt")], outputs, params, SimpleNamespace(session="s")
    )
    with rc.job_context(j):
        yield j


def _figure(path):
    fig, ax = new_figure(2, 2)
    ax.plot([0, 1], [0, 1])
    return save_figure(fig, path)


def test_the_job_record_holds_the_rule_params_inputs_code_and_relative_paths(job):
    rec = rc.current_record({"origin": [1.0, 2.0]})
    assert rec["stage"] == "stage_x" and rec["adapter"] == "m:f"
    assert rec["code"] == {"a.py": "0" * 64}
    assert rec["params"] == {"intersection": {"min_angle_deg": 10.0}, "mode": "x"}
    assert rec["config"] == {"intersection": {"section": "intersection", "session": "s"}}
    # the input was given as an absolute path: recorded relative to the working directory
    assert rec["inputs"] == {"raw/s/A.txt": rc.sha256_file("raw/s/A.txt")}
    assert rec["session"] == {
        "id": "s",
        "file": "raw/s/session.yaml",
        "sha256": rc.sha256_file("raw/s/session.yaml"),
    }
    assert rec["details"] == {"origin": [1.0, 2.0]}
    assert all(not p.startswith("/") for p in rec["outputs"])


@pytest.mark.parametrize("kind", ["csv", "png", "html", "parquet", "json", "geojson"])
def test_each_format_carries_a_record_that_finds_an_edit(job, kind):
    Path("out").mkdir(exist_ok=True)
    df = pl.DataFrame({"x": [1.0, 2.0], "name": ["a", "b"]})
    path = Path(f"out/t.{kind}")
    if kind == "csv":
        write_csv(df, path)
        assert Path("out/t.csv.provenance.json").is_file()
    elif kind == "png":
        _figure(path)
    elif kind == "html":
        write_html_page(path, "Title", notes=["a note"])
    elif kind == "parquet":
        write_parquet(df, path, "ignored", {"k": 1})
    elif kind == "json":
        write_json({"a": 1}, path, "ignored")
    else:
        path.write_text(json.dumps({"type": "FeatureCollection", "features": []}, indent=1))
        rc.stamp(path)
    data = path.read_bytes()
    rec = rc.read_record(path)
    assert rec["stage"] == "stage_x"
    kind_ = rc.kind_of(path)
    assert rec["content"] == rc.content_digest(data, kind_)
    if kind == "parquet":
        assert pl.read_parquet(path).equals(df)
    if kind == "png":
        import matplotlib.image as mpimg

        assert mpimg.imread(path).shape[2] in (3, 4)  # still a valid PNG
    if kind == "html":
        assert "<title>Title</title>" in path.read_text()
    # the same content stamped again: the same bytes
    rc.stamp(path) if kind not in ("parquet", "csv") else None
    assert path.read_bytes() == data
    # an edit of the content (the record untouched) no longer matches the record
    if kind == "parquet":
        df2 = pl.DataFrame({"x": [1.0, 2.5], "name": ["a", "b"]})
        import pyarrow.parquet as pq

        table = df2.to_arrow().replace_schema_metadata(pq.read_schema(path).metadata)
        pq.write_table(table, path, compression="zstd")
    elif kind in ("json", "geojson"):
        body = json.loads(data)
        body["extra"] = 1
        path.write_text(json.dumps(body))
    elif kind == "png":
        at = data.index(b"IDAT") + 10  # a byte of the image data
        path.write_bytes(data[:at] + bytes([data[at] ^ 1]) + data[at + 1 :])
    else:
        path.write_bytes(
            data.replace(b"a", b"A", 1) if kind == "csv" else data.replace(b"a note", b"A note")
        )
    assert rc.content_digest(path.read_bytes(), kind_) != rec["content"]
    assert rc.read_record(path)["stage"] == "stage_x"


def test_outside_a_job_nothing_is_stamped(tmp_path):
    write_csv(pl.DataFrame({"x": [1]}), tmp_path / "t.csv")
    assert not (tmp_path / "t.csv.provenance.json").exists()
    assert rc.read_record(tmp_path / "t.csv") is None
    _figure(tmp_path / "f.png")
    assert rc.read_record(tmp_path / "f.png") is None


def test_records_are_deterministic(job):
    Path("out").mkdir(exist_ok=True)
    outs = []
    for _ in range(2):
        _figure("out/f.png")
        write_html_page("out/p.html", "T", notes=["n"])
        write_parquet(pl.DataFrame({"x": np.arange(5.0)}), "out/d.parquet", "s")
        outs.append([Path(p).read_bytes() for p in ("out/f.png", "out/p.html", "out/d.parquet")])
    assert outs[0] == outs[1]


def test_config_tags_survive_copies_and_merges():
    config = rc.tag_config({"studies": {"mc2d_static": {"seed": 1}}, "fusion": {"q": 1.0}})
    section = config["studies"]["mc2d_static"]
    assert isinstance(section, rc.ConfigSection) and section.section == "studies.mc2d_static"
    assert repr(section) == repr({"seed": 1})  # Snakemake's parameter check is unchanged
    for other in (copy.deepcopy(section), pickle.loads(pickle.dumps(section))):
        assert other.section == "studies.mc2d_static" and other == section
    merged = deep_merge(config, {"fusion": {"q": 2.0}})
    assert merged["studies"]["mc2d_static"].section == "studies.mc2d_static"
    tagged = rc.tagged(merged["fusion"], "fusion", "s1")
    assert (tagged.section, tagged.session, tagged) == ("fusion", "s1", {"q": 2.0})


def test_relative_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert rc.relative(tmp_path / "a" / "b.csv") == "a/b.csv"
    assert rc.relative("./a//b.csv") == "a/b.csv"
    assert not rc.relative("/elsewhere/x").startswith("/")
    assert os.path.normpath(tmp_path / rc.relative("/elsewhere/x")) == "/elsewhere/x"


def test_read_provenance_of_a_csv_reads_its_sidecar(job):
    Path("out").mkdir(exist_ok=True)
    write_csv(pl.DataFrame({"x": [1]}), "out/t.csv")
    assert read_provenance("out/t.csv")["stage"] == "stage_x"
    with pytest.raises(KeyError, match="no sightline provenance"):
        read_provenance("raw/s/A.txt")
