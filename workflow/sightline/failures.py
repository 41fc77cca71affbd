"""Failure records: a session stage that fails writes its failure as its artifacts.

A per-session stage that cannot produce its results (a log that cannot be read, no overlap
between the observers' clocks, a calibration session that failed, ...) does not stop the run:
every output file of the job is written as a *failure record* that says which stage failed and
why, and the job succeeds. A stage whose input is a failure record does not run; it writes
failure records naming the same failed stage. The summary and the index read them, so one bad
session never freezes the others' results, and Snakemake still knows what is up to date: the
next run retries the failed stage when its inputs, parameters or code change.

Each file type carries the record in its own way:

* ``.json``: ``{"failure": {...}, "provenance": {...}}``;
* ``.parquet``: an empty table whose key/value metadata has the record under ``sightline_failure``;
* ``.csv``: the columns ``status, failed_stage, error`` and one row;
* ``.html``: a page stating the failure, with the record in a ``<meta>`` element;
* anything else (figures): a text file starting with :data:`TEXT_MARKER`.
"""

from __future__ import annotations

import html
import json
import os
import stat
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

PARQUET_KEY = b"sightline_failure"
CSV_HEADER = "status,failed_stage,error"
HTML_META = "sightline-failure"
TEXT_MARKER = "SIGHTLINE FAILURE RECORD\n"


def record(stage: str, error: str, session: str | None = None, **extra: Any) -> dict[str, Any]:
    """A failure record: the stage that failed, the message, the session and any detail."""
    out = {"status": "failed", "failed_stage": stage, "error": error}
    if session is not None:
        out["session"] = session
    return {**out, **{k: v for k, v in extra.items() if v is not None}}


def write(path: str | Path, failure: Mapping[str, Any], provenance: Mapping[str, Any]) -> Path:
    """Write ``failure`` as the artifact ``path`` (its format chosen by the suffix)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    failure = dict(failure)
    if path.suffix == ".json":
        body = {"failure": failure, "provenance": dict(provenance)}
        path.write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")
    elif path.suffix == ".parquet":
        _write_parquet(path, failure, provenance)
    elif path.suffix == ".csv":
        path.write_text(CSV_HEADER + "\n" + _csv_row(failure) + "\n")
    elif path.suffix == ".html":
        path.write_text(_html_page(failure))
    else:
        path.write_text(TEXT_MARKER + json.dumps(failure, indent=2, sort_keys=True) + "\n")
    return path


def _write_parquet(path: Path, failure: Mapping[str, Any], provenance: Mapping[str, Any]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    meta = {
        PARQUET_KEY: json.dumps(failure, sort_keys=True).encode(),
        b"sightline": json.dumps(dict(provenance), sort_keys=True).encode(),
    }
    table = pa.table({"failed_stage": pa.array([], pa.string())}).replace_schema_metadata(meta)
    pq.write_table(table, path, compression="zstd")


def _csv_row(failure: Mapping[str, Any]) -> str:
    import csv
    import io

    from sightline.report.safe import csv_safe_cell  # (polars: imported only when writing)

    cells = [failure.get("status", "failed"), failure.get("failed_stage", ""), failure["error"]]
    buf = io.StringIO()
    # RFC 4180 quoting; formula-like text gets a leading ' (docs/artifacts.md)
    csv.writer(buf, lineterminator="").writerow([csv_safe_cell(str(c)) for c in cells])
    return buf.getvalue()


def _html_page(failure: Mapping[str, Any]) -> str:
    stage = html.escape(str(failure.get("failed_stage", "")))
    error = html.escape(str(failure["error"]))
    session = html.escape(str(failure.get("session", "")))
    meta = html.escape(json.dumps(failure, sort_keys=True), quote=True)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="{HTML_META}" content="{meta}"><title>Failed: {session}</title></head>\n'
        f"<body><h1>Session {session}: failed at stage {stage}</h1>\n"
        f"<p>{error}</p>\n<p>This page stands in for the stage's report. The next run "
        "retries the stage when its inputs, parameters or code change.</p></body></html>\n"
    )


def read(path: str | Path) -> dict[str, Any] | None:
    """The failure record an artifact carries, or ``None`` for a normal artifact.

    Only a regular file is opened (``os.stat`` first): a FIFO or a device among a job's inputs
    (a hostile raw file) is never read, which would block or never end.
    """
    path = Path(path)
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None
        if path.suffix == ".json":
            return _read_json(path)
        if path.suffix == ".parquet":
            return _read_parquet(path)
        with open(path, "rb") as fh:
            head = fh.read(4096).decode("utf-8", errors="replace")
    except OSError:
        return None
    if path.suffix == ".csv":
        return _read_csv(path) if head.startswith(CSV_HEADER + "\n") else None
    if path.suffix == ".html":
        return _read_html(head)
    if head.startswith(TEXT_MARKER):
        return json.loads(path.read_text()[len(TEXT_MARKER) :])
    return None


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        body = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError):
        return None
    failure = body.get("failure") if isinstance(body, dict) else None
    return dict(failure) if isinstance(failure, dict) else None


def _read_parquet(path: Path) -> dict[str, Any] | None:
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception:  # not a Parquet file: not a failure record either
        return None
    raw = meta.get(PARQUET_KEY)
    return json.loads(raw) if raw else None


def _read_csv(path: Path) -> dict[str, Any]:
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        row = next(csv.DictReader(fh))
    from sightline.report.safe import csv_unguard_cell

    error = csv_unguard_cell(row.get("error", ""))
    return {
        "status": row.get("status", "failed"),
        "failed_stage": row["failed_stage"],
        "error": error,
    }


def _read_html(head: str) -> dict[str, Any] | None:
    marker = f'<meta name="{HTML_META}" content="'
    start = head.find(marker)
    if start < 0:
        return None
    end = head.find('"', start + len(marker))
    return json.loads(html.unescape(head[start + len(marker) : end]))


def first_failure(paths: Iterable[str | Path]) -> tuple[str, dict[str, Any]] | None:
    """The first of ``paths`` that is a failure record, with its record; else ``None``."""
    for p in paths:
        failure = read(p)
        if failure is not None:
            return str(p), failure
    return None


def failed_sessions(summary_csv: str | Path) -> list[dict[str, str]]:
    """The failed sessions listed in ``reports/field_tests/summary.csv`` (one per session).

    Returns ``[{"session", "failed_stage", "error"}]`` sorted by session; empty when the file
    does not exist.
    """
    import csv

    from sightline.report.safe import csv_unguard_cell

    path = Path(summary_csv)
    if not path.is_file():
        return []
    out: dict[str, dict[str, str]] = {}
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            if row.get("status") == "failed" and row.get("session") not in out:
                out[row["session"]] = {
                    "session": row["session"],
                    "failed_stage": row.get("failed_stage") or "",
                    "error": csv_unguard_cell(row.get("error") or ""),
                }
    return [out[s] for s in sorted(out)]


def failure_lines(summary_csv: str | Path) -> list[str]:
    """One line per failed session, for the end of a run."""
    return [
        f"FAILED session {f['session']} at stage {f['failed_stage']}: {f['error']}"
        for f in failed_sessions(summary_csv)
    ]


# Failures of the machine (a full disk, an I/O error) are not results: the job fails in
# Snakemake's terms and leaves a retry note here, which `sightline run` reads to finish the run
# without that session (its summary row says it is retried) and clears before the next run.
RETRY_DIR = Path(".snakemake") / "sightline-retry"
#: how the message of a session left out for a retry starts (then ``<stage>: <error>``)
RETRY_PREFIX = "not finished, retried by the next run: "


def retried_stage(error: str) -> tuple[str, str] | None:
    """``(stage, error)`` of a session's message that says it is retried, else None."""
    if not error.startswith(RETRY_PREFIX):
        return None
    stage, _, rest = error[len(RETRY_PREFIX) :].partition(": ")
    return stage, error


def write_retry(
    session: str, stage: str, error: str, outputs: Iterable[str], folder: str | Path = "."
) -> Path | None:
    """Note that ``stage`` of ``session`` failed for a reason of the machine (None when even
    the note cannot be written)."""
    import hashlib

    outputs = sorted(str(p) for p in outputs)
    key = hashlib.sha256("\n".join([session, stage, *outputs]).encode()).hexdigest()[:16]
    path = Path(folder) / RETRY_DIR / f"{session}.{stage}.{key}.json"
    note = {"session": session, "stage": stage, "error": error, "outputs": outputs}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(note, indent=2, sort_keys=True) + "\n")
    except OSError:
        return None
    return path


def retry_notes(folder: str | Path = ".") -> dict[str, str]:
    """``{session: message}`` of the retry notes left in ``folder`` (one message a session)."""
    out: dict[str, str] = {}
    base = Path(folder) / RETRY_DIR
    if not base.is_dir():
        return out
    for path in sorted(base.glob("*.json")):
        try:
            note = json.loads(path.read_text())
            out.setdefault(str(note["session"]), f"{note['stage']}: {note['error']}")
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return out


def clear_retry_notes(folder: str | Path = ".") -> None:
    """Remove the retry notes (at the start of a run: every noted job is tried again)."""
    base = Path(folder) / RETRY_DIR
    for path in base.glob("*.json") if base.is_dir() else []:
        path.unlink(missing_ok=True)
