"""The audit's verdicts on a small lineage made by two jobs (no Snakemake): a raw log, a job
that reads it (Parquet + JSON), a job that reads those (CSV + sidecar, PNG, HTML), with a
tagged config section. Each case changes one thing and checks the verdicts and the reasons."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from types import SimpleNamespace

import polars as pl
import pytest
import yaml
from support import REPO_ROOT

from sightline import records as rc
from sightline.audit.lineage import Lineage
from sightline.audit.today import Today
from sightline.codehash import code_fingerprint
from sightline.commands import audit as audit_command
from sightline.provenance import write_json, write_parquet
from sightline.report.figures import new_figure, save_figure
from sightline.report.tables import write_csv, write_html_page

ADAPTER = "sightline.adapters.io:run_ingest"
RAW = "raw/s/log.txt"
A, B = "intermediate/s/a.parquet", "intermediate/s/b.json"
CSV, PNG, HTML = "reports/s/t.csv", "reports/s/f.png", "reports/s/p.html"
ALL = (A, B, CSV, PNG, HTML)


def _code(adapter: str = ADAPTER) -> dict:
    return {"adapter": adapter, "modules": code_fingerprint(adapter.partition(":")[0])}


def _job(stage, inputs, outputs, params):
    return rc.make_job(stage, inputs, outputs, params, SimpleNamespace())


def make_run(config: dict, code: dict | None = None) -> None:
    """The two jobs, in the working directory."""
    cfg = rc.tag_config(json.loads(json.dumps(config)))
    with rc.job_context(_job("first", [RAW], [A, B], {"code": code or _code()})):
        write_parquet(pl.DataFrame({"x": [1.0, 2.0]}), A, "first")
        write_json({"n": 2}, B, "first")
    outs = [CSV, rc.relative(rc.sidecar_path(CSV)), PNG, HTML]
    with rc.job_context(_job("second", [A, B], outs, {"alpha": cfg["alpha"], "code": _code()})):
        write_csv(pl.DataFrame({"y": [3.0]}), CSV)
        fig, ax = new_figure(2, 2)
        ax.plot([0, 1])
        save_figure(fig, PNG)
        write_html_page(HTML, "Page", notes=["note"])


@pytest.fixture
def run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = {"paths": {"raw_dir": "raw"}, "alpha": {"k": 1, "inner": {"j": 2.5}}}
    Path("config").mkdir()
    Path("config/config.yaml").write_text(yaml.safe_dump(config))
    Path("raw/s").mkdir(parents=True)
    Path(RAW).write_text("1,2,3\n4,5,6\n")
    for p in ALL:
        Path(p).parent.mkdir(parents=True, exist_ok=True)
    make_run(config)
    return config


def audit(*paths: str) -> Lineage:
    lineage = Lineage(Today())
    lineage.add(paths or ALL)
    lineage.check()
    return lineage


def verdicts(lineage: Lineage) -> dict[str, str]:
    return {n.id: n.verdict for n in lineage.reachable()}


def reasons(lineage: Lineage, nid: str) -> list[str]:
    return [r.text() for r in lineage.nodes[nid].reasons]


def test_a_fresh_run_is_ok(run):
    lin = audit(CSV)
    assert set(verdicts(lin).values()) == {"ok"}
    assert set(verdicts(lin)) >= {CSV, A, B, RAW}
    assert lin.nodes[CSV].stage == "second" and lin.nodes[A].stage == "first"
    assert lin.nodes[RAW].kind == "source"


def test_a_raw_byte_changed_with_its_mtime_kept_is_altered_and_everything_downstream_stale(run):
    st = os.stat(RAW)
    data = bytearray(Path(RAW).read_bytes())
    data[2] = ord("9")
    Path(RAW).write_bytes(bytes(data))
    os.utime(RAW, ns=(st.st_atime_ns, st.st_mtime_ns))
    lin = audit()
    v = verdicts(lin)
    assert v[RAW] == "altered"
    assert all(v[p] == "stale" for p in ALL)
    assert any("recorded by intermediate/s/" in t for t in reasons(lin, RAW))
    assert f"input {RAW} is altered" in reasons(lin, A)
    assert f"input {A} is stale" in reasons(lin, CSV)


def test_a_changed_parameter_makes_the_jobs_that_read_it_stale_naming_the_key(run):
    cfg = yaml.safe_load(Path("config/config.yaml").read_text())
    cfg["alpha"]["inner"]["j"] = 3.5
    Path("config/config.yaml").write_text(yaml.safe_dump(cfg))
    lin = audit()
    v = verdicts(lin)
    assert v[A] == v[B] == "ok"
    assert v[CSV] == v[PNG] == v[HTML] == "stale"
    assert "parameter alpha.inner.j: 2.5 -> 3.5" in reasons(lin, CSV)
    (param,) = [r for r in lin.nodes[CSV].reasons if r.kind == "param"]
    assert (param.what, param.old, param.new) == ("alpha.inner.j", 2.5, 3.5)


def test_changed_code_makes_the_stage_stale_naming_the_module(run):
    code = _code()
    module = sorted(code["modules"])[0]
    code["modules"][module] = "0" * 64  # as if the module had other content when it ran
    make_run(yaml.safe_load(Path("config/config.yaml").read_text()), code)
    lin = audit()
    v = verdicts(lin)
    assert v[A] == v[B] == "stale"
    (r,) = [r for r in lin.nodes[A].reasons if r.kind == "code"]
    assert (
        r.what == module
        and r.old == "0" * 64
        and r.new == code_fingerprint(ADAPTER.partition(":")[0])[module]
    )


@pytest.mark.parametrize("target", [CSV, PNG, HTML, A, B])
def test_an_edited_output_is_altered(run, target):
    data = Path(target).read_bytes()
    if target == CSV:
        Path(target).write_text("y\n4.0\n")
    elif target == PNG:
        at = data.index(b"IDAT") + 12
        Path(target).write_bytes(data[:at] + bytes([data[at] ^ 1]) + data[at + 1 :])
    elif target == HTML:
        Path(target).write_bytes(data.replace(b"note", b"edited"))
    elif target == B:
        body = json.loads(data)
        body["n"] = 3
        Path(target).write_text(json.dumps(body))
    else:
        import pyarrow.parquet as pq

        meta = pq.read_schema(target).metadata
        table = pl.DataFrame({"x": [1.0, 9.0]}).to_arrow().replace_schema_metadata(meta)
        pq.write_table(table, target, compression="zstd")
    lin = audit()
    assert verdicts(lin)[target] == "altered"
    assert any(t.startswith("content ") for t in reasons(lin, target))
    if target in (A, B):  # what reads it is stale
        assert verdicts(lin)[CSV] == "stale"


def test_a_file_made_again_is_ok_and_what_read_the_old_one_stale(run):
    with rc.job_context(_job("first", [RAW], [A, B], {"code": _code()})):
        write_parquet(pl.DataFrame({"x": [1.0, 5.0]}), A, "first")
    lin = audit()
    assert verdicts(lin)[A] == "ok"
    assert verdicts(lin)[CSV] == "stale"
    assert any(t.startswith(f"input {A} changed since") for t in reasons(lin, CSV))


def test_a_deleted_artifact_is_missing(run):
    Path(A).unlink()
    lin = audit(CSV)
    assert verdicts(lin)[A] == "missing"
    assert verdicts(lin)[CSV] == "stale"
    assert f"input {A} is missing" in reasons(lin, CSV)


def test_a_deleted_sidecar_is_a_missing_record(run):
    rc.sidecar_path(CSV).unlink()
    lin = audit(CSV)
    assert verdicts(lin)[CSV] == "missing"
    assert reasons(lin, CSV) == [f"no provenance record: {CSV}.provenance.json (the sidecar)"]


def _cli(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    audit_command.add_arguments(parser)
    return audit_command.run(parser.parse_args(list(argv)))


def test_the_command_exit_status_text_and_json(run, capsys):
    assert _cli("--all") == 0
    out = capsys.readouterr().out
    assert (
        out.strip().splitlines()[-1] == "ok 7  stale 0  altered 0  missing 0"
    )  # 5 outputs, the log, alpha
    Path(CSV).write_text("y\n4.0\n")
    assert _cli(CSV, HTML, "--json", "--params", "--code") == 1
    body = json.loads(capsys.readouterr().out)
    nodes = {n["id"]: n for n in body["nodes"]}
    assert nodes[CSV]["verdict"] == "altered" and nodes[HTML]["verdict"] == "ok"
    assert nodes[CSV]["params"] == {"alpha": {"k": 1, "inner": {"j": 2.5}}}
    assert nodes[CSV]["code"] == _code()["modules"]
    assert body["counts"]["altered"] == 1
    assert _cli(CSV) == 1
    text = capsys.readouterr().out
    assert text.splitlines()[0].startswith(f"{CSV}  [second]") and "altered" in text.splitlines()[0]
    assert _cli() == 2 and _cli("--all", CSV) == 2


def test_a_session_added_since_the_run_is_named(run, capsys):
    Path("raw/t").mkdir()
    Path("raw/t/session.yaml").write_text("kind: gyro_stationary\n")
    assert _cli("--all") == 1
    out = capsys.readouterr().out
    assert "stale    raw/t/session.yaml  [source]" in out
    assert "not read by any job of the run" in out


def test_a_changed_session_yaml_names_its_keys(tmp_path, monkeypatch):
    """A job of a session records its session.yaml; check_session's record holds the spec,
    so an edit is named key by key (and the session's config view is today's)."""
    monkeypatch.chdir(tmp_path)
    Path("config").mkdir()  # the real config: a session's view is validated as a whole
    config = yaml.safe_load((REPO_ROOT / "config" / "config.yaml").read_text())
    Path("config/config.yaml").write_text(yaml.safe_dump(config))
    tol = config["pairing"]["tolerance_s"]
    Path("raw/s").mkdir(parents=True)
    Path("raw/s/still.txt").write_text("1\n")
    spec = {"kind": "gyro_stationary", "log": "still.txt", "date": "2018-08-20"}
    Path("raw/s/session.yaml").write_text(yaml.safe_dump(spec))
    rc.register_sessions({"s": SimpleNamespace(folder=Path("raw/s"))})
    wc = SimpleNamespace(session="s")
    check = rc.make_job("check_session", ["raw/s/session.yaml"], ["intermediate/s/session.json"],
                        {"spec": spec, "code": _code()}, wc)  # fmt: skip
    with rc.job_context(check):
        write_json({"session": "s"}, "intermediate/s/session.json", "check_session")
    section = rc.tagged(config["pairing"], "pairing", "s")
    job = rc.make_job("first", ["raw/s/still.txt"], [A], {"pairing": section, "code": _code()}, wc)
    with rc.job_context(job):
        write_parquet(pl.DataFrame({"x": [1.0]}), A, "first")
    assert set(verdicts(audit(A)).values()) == {"ok"}
    Path("raw/s/session.yaml").write_text(yaml.safe_dump({**spec, "date": "2018-08-21"}))
    lin = audit(A)
    assert verdicts(lin)["raw/s/session.yaml"] == "altered"
    assert verdicts(lin)[A] == "stale"
    assert 'date in raw/s/session.yaml: "2018-08-20" -> "2018-08-21"' in reasons(lin, A)
    # a session params: override is the config as that session sees it
    override = {**spec, "params": {"pairing": {"tolerance_s": tol * 2}}}
    Path("raw/s/session.yaml").write_text(yaml.safe_dump(override))
    text = f"parameter pairing.tolerance_s: {tol} -> {tol * 2} (as s sees it)"
    assert text in reasons(audit(A), A)
