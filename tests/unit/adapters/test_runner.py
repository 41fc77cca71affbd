"""The adapter runner, failure records and code fingerprints (no snakemake)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import polars as pl
import pytest

from sightline import failures
from sightline.adapters.field.reports import failed_stages
from sightline.adapters.runner import code_param, run_stage
from sightline.codehash import REPO_ROOT, code_fingerprint
from sightline.errors import SightlineError
from sightline.provenance import read_provenance, write_json

_CALLS: list[str] = []


def ok_adapter(input, output, params, wildcards, log) -> None:  # noqa: A002
    _CALLS.append(wildcards.session)
    write_json({"x": 1}, output[0], "test", {}, [])


def bad_adapter(input, output, params, wildcards, log) -> None:  # noqa: A002
    raise SightlineError("raw/s/A.txt: line 3: not a number")


def crash_adapter(input, output, params, log) -> None:  # noqa: A002
    raise ZeroDivisionError("boom")


def _params(name: str) -> SimpleNamespace:
    code = {"adapter": f"{__name__}:{name}", "modules": {"workflow/x.py": "0" * 64}}
    return SimpleNamespace(code=code)


def test_code_param_names_the_adapter_and_its_modules():
    code = code_param("sightline.adapters.field.intersect:run_intersect")
    assert code["adapter"] == "sightline.adapters.field.intersect:run_intersect"
    mods = code["modules"]
    assert "workflow/sightline/field/intersect.py" in mods
    assert "workflow/sightline/intersect.py" in mods
    stages = [m for m in mods if not m.startswith("workflow/sightline/settings/")]
    assert not any("fusion" in m or "validation/" in m for m in stages), sorted(stages)
    assert all((REPO_ROOT / m).is_file() and len(h) == 64 for m, h in mods.items())
    with pytest.raises(ValueError, match="package.module:function"):
        code_param("sightline.adapters.io")
    with pytest.raises(ValueError, match="no such module"):
        code_fingerprint("sightline.nope")


def test_a_session_stage_that_raises_writes_failure_records(tmp_path: Path):
    outs = [str(tmp_path / "a.json"), str(tmp_path / "b.parquet"), str(tmp_path / "c.csv")]
    outs.append(str(tmp_path / "d.html"))
    log = [str(tmp_path / "logs" / "x.log")]
    w = SimpleNamespace(session="s")
    run_stage("ingest", [], outs, _params("bad_adapter"), w, log)
    for path in outs:
        rec = failures.read(path)
        assert rec["failed_stage"] == "ingest" and rec.get("session", "s") == "s", path
        assert rec["error"] == "raw/s/A.txt: line 3: not a number"
    assert pl.read_parquet(outs[1]).height == 0
    assert "not a number" in Path(log[0]).read_text()
    # a downstream stage is not run: its outputs carry the upstream failure
    down = [str(tmp_path / "down.json")]
    _CALLS.clear()
    run_stage("validate", [outs[0]], down, _params("ok_adapter"), w, log)
    assert _CALLS == []
    rec = failures.read(down[0])
    assert rec["failed_stage"] == "ingest" and rec["upstream"] == outs[0]


def test_a_healthy_stage_records_its_code(tmp_path: Path):
    out = [str(tmp_path / "ok.json")]
    run_stage("test", [], out, _params("ok_adapter"), SimpleNamespace(session="s"), [])
    assert failures.read(out[0]) is None
    assert read_provenance(out[0])["code"] == {"workflow/x.py": "0" * 64}
    assert json.loads(Path(out[0]).read_text())["x"] == 1


def test_a_stage_without_session_fails_as_usual(tmp_path: Path):
    with pytest.raises(ZeroDivisionError):
        run_stage("study", [], [str(tmp_path / "x.csv")], _params("crash_adapter"), None, [])
    assert not (tmp_path / "x.csv").exists()


def test_failed_stages_reads_records_and_discovery_errors(tmp_path: Path):
    rec = failures.record("pair", "no epoch could be paired", "s2")
    failures.write(tmp_path / "m.csv", rec, {})
    (tmp_path / "ok.csv").write_text("session,x\ns3,1\n")
    got = failed_stages(
        {"s1": "raw/s1: bad name"}, [("s2", tmp_path / "m.csv"), ("s3", tmp_path / "ok.csv")]
    )
    assert got == {
        "s1": {"failed_stage": "check_session", "error": "raw/s1: bad name"},
        "s2": {"failed_stage": "pair", "error": "no epoch could be paired"},
    }


def test_csv_failure_cells_are_not_formulas(tmp_path: Path):
    failures.write(tmp_path / "f.csv", failures.record("x", "=HYPERLINK(1)", "s"), {})
    assert "'=HYPERLINK" in (tmp_path / "f.csv").read_text()
    assert failures.read(tmp_path / "f.csv")["error"].endswith("=HYPERLINK(1)")


def test_a_fifo_or_device_input_is_never_opened_to_look_for_a_failure(tmp_path):
    """check_session's input may be a FIFO session.yaml (it fails at discovery): looking for
    an upstream failure record must not block on it, nor read a device without end."""
    import os

    os.mkfifo(tmp_path / "session.yaml")
    (tmp_path / "zero.json").symlink_to("/dev/zero")
    assert failures.read(tmp_path / "session.yaml") is None
    assert failures.read(tmp_path / "zero.json") is None
    assert failures.first_failure([tmp_path / "session.yaml", tmp_path / "zero.json"]) is None
