"""Rule adapters of the ingest family: ``check_session``, ``ingest``, ``validate``.

* ``check_session``: a session whose ``session.yaml`` is invalid fails here, alone, with the
  message naming the file, the key and what was expected; a valid one gets
  ``intermediate/<s>/session.json`` (the parsed spec).
* ``ingest``: raw log -> ``intermediate/<s>/<o>/streams/{acc,gyr,mag,gps,ori}.parquet``,
  ``streams/unread.parquet`` (lines the reader rejected) and ``streams/ingest.json``.
* ``validate``: streams -> ``validated/*.parquet``, ``rejected.parquet``, ``validation.json``
  and ``reports/sessions/<s>/validation_<o>.{html,csv}``; a log that cannot serve fails the
  job with ``LogError`` (after the report is logged).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import polars as pl

from sightline.adapters.common import stage_log
from sightline.errors import LogError, SessionError
from sightline.io import read_log
from sightline.io.canonical import REJECTED_SCHEMA, STREAMS
from sightline.io.csvlog import stream_files
from sightline.io.lines import fetch_lines
from sightline.provenance import write_json, write_parquet
from sightline.report.tables import gt_table, write_csv, write_html_page
from sightline.validate import merge_params, merge_rejected, summary_tables, validate_streams


def _get(obj: Any, name: str, default: Any = None) -> Any:
    """Named item of a Snakemake ``input``/``output``/``params`` object (or a mapping)."""
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


def log_files(path: str | Path) -> list[Path]:
    """The files a log consists of (a per-stream CSV folder: its stream files)."""
    path = Path(path)
    return sorted(stream_files(path).values()) if path.is_dir() else [path]


def log_inputs(path: str | Path) -> list[str]:
    """Extra inputs of ``ingest``: the stream files of a per-stream CSV folder, else none."""
    path = Path(path)
    return [str(p) for p in log_files(path)] if path.is_dir() else []


def session_info(session: Any) -> dict[str, Any]:
    """The ``session.yaml`` values validation reads: kind and window."""
    return {"kind": session.spec["kind"], "window_s": session.spec.get("window_s")}


def targets(sessions: Mapping[str, Any], inter: str) -> list[str]:
    """``session.json`` of every session; ``validation.json`` of every observer of valid ones."""
    out = [f"{inter}/{sid}/session.json" for sid in sorted(sessions)]
    for sid, session in sorted(sessions.items()):
        if session.ok:
            out += [f"{inter}/{sid}/{o}/validation.json" for o in session.observers()]
    return out


def run_check_session(input, output, params, wildcards, log) -> None:
    """Rule ``check_session``: fail with the session's error, or write its parsed spec."""
    with stage_log(log, "check_session") as logger:
        error = _get(params, "error")
        if error:
            raise SessionError(error)
        spec = dict(_get(params, "spec") or {})
        logger.info("session %s: session.yaml is valid (kind %s)", wildcards.session, spec["kind"])
        write_json(
            {"session": wildcards.session, "spec": spec},
            output[0],
            "check_session",
            {},
            [input[0]],
        )


def run_ingest(input, output, params, wildcards, log) -> None:
    """Rule ``ingest``: read the observer's raw log into canonical stream tables."""
    with stage_log(log, "ingest") as logger:
        raw = Path(_get(input, "log"))
        fmt = _get(params, "format")
        parsed = read_log(raw, fmt)
        inputs = log_files(raw)
        rec = {"format": fmt}
        for s in STREAMS:
            write_parquet(parsed.streams[s], _get(output, s), "ingest", rec, inputs)
            logger.info(
                "%s: %d rows (%s)",
                s,
                parsed.streams[s].height,
                parsed.info["sources"].get(s, "absent"),
            )
        write_parquet(parsed.unread, _get(output, "unread"), "ingest", rec, inputs)
        info = {**parsed.info, "path": str(raw)}
        write_json(info, _get(output, "info"), "ingest", rec, inputs)
        logger.info(
            "%s read as %s: %d lines, %d rejected %s",
            raw,
            parsed.format,
            parsed.info["lines"],
            parsed.unread.height,
            parsed.info["unread_by_reason"],
        )


def fill_text(rejected: pl.DataFrame, raw: str | Path, info: Mapping[str, Any]) -> pl.DataFrame:
    """Fill the empty ``text`` of rejected rows from the raw log (per-stream files for CSV)."""
    need = rejected.filter(pl.col("text") == "")
    if need.height == 0:
        return rejected
    files = info.get("stream_files") or {}
    parts = []
    for stream, group in need.group_by("stream"):
        stream = stream[0]
        source = files.get(stream, raw)
        texts = fetch_lines(source, group["line"].to_list())
        parts.append(
            group.with_columns(
                pl.col("line")
                .replace_strict(texts, default="", return_dtype=pl.String)
                .alias("text")
            )
        )
    filled = pl.concat(parts) if parts else need.clear()
    keep = rejected.filter(pl.col("text") != "")
    return pl.concat([keep, filled.cast(REJECTED_SCHEMA)]).sort("line", "stream", "reason")


def validate_observer(
    streams: Mapping[str, pl.DataFrame],
    unread: pl.DataFrame,
    info: Mapping[str, Any],
    raw: str | Path,
    limits: Mapping[str, Any],
    kind: str,
    window_s: Any,
    source: str,
):
    """Validate one observer's streams; return the result with ``rejected`` complete."""
    result = validate_streams(streams, info, limits, kind=kind, window_s=window_s, source=source)
    result.rejected = fill_text(merge_rejected(unread, result.rejected), raw, info)
    reader_counts = {f"dropped:{k}": v for k, v in info.get("unread_by_reason", {}).items()}
    merged = dict(result.report["rejected_by_reason"])
    for k, v in reader_counts.items():
        merged[k] = merged.get(k, 0) + v
    result.report["rejected_by_reason"] = dict(sorted(merged.items()))
    result.report["reader"] = {
        k: info.get(k)
        for k in (
            "format_given",
            "format_detected",
            "detection_evidence",
            "unread_by_reason",
            "other_time_bases",
            "sources",
            "header_types",
            "layout",
        )
        if k in info
    }
    return result


def write_report_html(
    report: Mapping[str, Any], html: str | Path, csv: str | Path, title: str
) -> None:
    """The readable twin of ``validation.json``: notes + great-tables tables + CSV."""
    tables = summary_tables(report)
    write_csv(tables["streams"], csv, float_precision=6)
    verdict = "usable" if report["usable"] else "NOT usable"
    notes = [f"<b>{report['source']}</b> ({report['format']}, {report['kind']}): {verdict}."]
    notes += [f"Problem: {p}" for p in report["problems"]]
    notes += [f"Warning: {w}" for w in report["warnings"]]
    t = report["time"]
    notes.append(
        f"Time base {t['base']} ({t['unit_s']} s per unit); t_s = 0 at raw stamp {t['t0_raw']}; "
        f"window_s {t['window_s'] or 'whole log'}; log spans {t['log_span_s'][0]:.3f} .. "
        f"{t['log_span_s'][1]:.3f} s. GPS fixes: {report['gps']['fixes']} "
        f"({report['gps']['by_provider']}). {report['nan_policy']}."
    )
    gts = [
        gt_table(tables["streams"], "Streams", "rows, rate, span, NaN, gaps", decimals=3),
        gt_table(tables["rejections"], "Dropped and repaired rows by reason", decimals=0),
        gt_table(tables["clock"], "Clock agreement between streams", decimals=3),
    ]
    write_html_page(html, title, gts, notes)


def run_validate(input, output, params, wildcards, log) -> None:
    """Rule ``validate``: canonical streams -> validated streams, rejected rows, reports."""
    with stage_log(log, "validate") as logger:
        limits = merge_params(_get(params, "validation"))
        sess = dict(_get(params, "session") or {})
        info = json.loads(Path(_get(input, "info")).read_text())
        raw = Path(_get(input, "log"))
        streams = {s: pl.read_parquet(_get(input, s)) for s in STREAMS}
        unread = pl.read_parquet(_get(input, "unread"))
        result = validate_observer(
            streams,
            unread,
            info,
            raw,
            limits,
            sess.get("kind", "field_test"),
            sess.get("window_s"),
            str(raw),
        )
        report = {**result.report, "session": wildcards.session, "observer": wildcards.observer}
        for row in summary_tables(report)["streams"].iter_rows(named=True):
            logger.info(
                "%s: %d read, %d validated, rate %s Hz, span %.3f s, NaN rows %.2f %%",
                row["stream"],
                row["rows_read"],
                row["rows_validated"],
                f"{row['rate_hz']:.4g}" if row["rate_hz"] is not None else "-",
                row["span_s"],
                row["nan_rows_pct"],
            )
        for w in report["warnings"]:
            logger.warning("%s", w)
        for key, n in report["rejected_by_reason"].items():
            logger.info("rejected %s: %d", key, n)
        if not result.usable:
            raise LogError("; ".join(result.problems))
        rec = {"validation": limits, "session": sess}
        inputs = [_get(input, s) for s in STREAMS] + [_get(input, "unread"), _get(input, "info")]
        for s in STREAMS:
            write_parquet(result.streams[s], _get(output, f"v_{s}"), "validate", rec, inputs)
        write_parquet(result.rejected, _get(output, "rejected"), "validate", rec, inputs)
        write_json(report, _get(output, "report"), "validate", rec, inputs)
        write_report_html(
            report,
            _get(output, "html"),
            _get(output, "csv"),
            f"Validation: session {wildcards.session}, observer {wildcards.observer}",
        )
