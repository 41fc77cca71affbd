"""Provenance records of the running job, and where each file format keeps its record.

Every job the workflow runs (:func:`sightline.adapters.runner.run_stage`) opens a job context
(:func:`job_context`); every file it writes carries the job's record::

    {"stage": rule, "package": "sightline", "version": ..., "adapter": "module:function",
     "code": {module path: sha256}, "params": {rule param: value},
     "config": {rule param: {"section": "a.b", "session": id}},
     "inputs": {path: sha256}, "outputs": [paths], "session": {"id", "file", "sha256"},
     "details": {...}, "content": sha256}

``params`` are the rule's parameters (its ``code`` param apart, which is ``adapter`` and
``code``); ``config`` says which of them are a section of ``config/config.yaml`` (as the session
sees it, when ``session`` is given), so that an audit can compare them with today's config;
``session`` is the job's ``session.yaml`` with its SHA-256; ``details`` holds what the adapter
adds (derived values such as an origin or a clock shift); ``content`` is the digest of the
file's own content without the record (:func:`content_digest`), so that a file edited after it
was written is found even when nothing reads it. Paths are relative to the working directory
(the repository root), with ``/``. Nothing time-dependent is recorded: the same inputs,
parameters and code give byte-identical files.

Where the record lives, by format (:func:`stamp` embeds it in a written file):

* ``.parquet``: the file's key/value metadata, key ``sightline``;
* ``.json`` / ``.geojson``: a top-level member ``provenance``;
* ``.png``: a ``tEXt`` chunk with keyword ``sightline-provenance``;
* ``.html``: ``<meta name="sightline-provenance" content="...">`` at the end of ``<head>``;
* anything else (``.csv``, ...): a sidecar ``<file>.provenance.json`` written by the same job
  (declare it as an output of the rule: ``with_record`` in ``workflow/rules/common.smk``).

This module imports only the standard library (pyarrow when a Parquet file is read or
written), so that the rule files can use :func:`tag_config` and :func:`register_sessions` at
parse time and ``sightline audit`` starts fast.
"""

from __future__ import annotations

import hashlib
import html
import io
import json
import math
import os
import re
import struct
import zlib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any

from sightline import __version__

SIDECAR_SUFFIX = ".provenance.json"
PARQUET_KEY = b"sightline"
JSON_MEMBER = "provenance"
PNG_KEYWORD = b"sightline-provenance"
HTML_META = "sightline-provenance"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
JSON_SUFFIXES = (".json", ".geojson")
_HTML_RECORD = re.compile(r'<meta name="sightline-provenance" content="([^"]*)">')


# ---------------------------------------------------------------------------------------------
# paths, hashes, JSON values


def relative(path: str | os.PathLike[str]) -> str:
    """``path`` relative to the working directory (the repository root), with ``/``."""
    p = os.fspath(path)
    if os.path.isabs(p):
        p = os.path.relpath(p)
    return PurePath(os.path.normpath(p)).as_posix()


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | Path, chunk_bytes: int = 1 << 20) -> str:
    """Return the hex SHA-256 of a file, read in chunks (constant memory)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(chunk_bytes):
            h.update(chunk)
    return h.hexdigest()


def jsonable(value: Any) -> Any:
    """Plain JSON values: mappings with sorted string keys, lists, NaN/inf as ``None``."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, os.PathLike):
        return relative(value) if os.path.isabs(os.fspath(value)) else os.fspath(value)
    if hasattr(value, "tolist"):
        return jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def canonical(value: Any) -> str:
    """The canonical JSON text of a value (sorted keys, no spaces): what digests are of."""
    return json.dumps(jsonable(value), sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def digest_of_value(value: Any) -> str:
    """SHA-256 of :func:`canonical` (a config section's digest)."""
    return sha256_bytes(canonical(value).encode())


# ---------------------------------------------------------------------------------------------
# config sections and sessions, tagged at parse time


class ConfigSection(dict):
    """A mapping of the config that knows which section it is (``section``, dotted) and, when
    it is the config as one session sees it, that session (``session``).

    Rule params that are config sections carry the tag into the job's record (``config``), so
    that an audit can compare them with the same section of today's config. It is a plain
    ``dict`` otherwise (same ``repr``, so Snakemake's parameter checks are unchanged).
    """

    def __init__(self, data: Mapping[str, Any], section: str, session: str | None = None):
        super().__init__(data)
        self.section = section
        self.session = session

    def __reduce__(self):  # pickle / deepcopy keep the tag
        return (ConfigSection, (dict(self), self.section, self.session))

    def __deepcopy__(self, memo):
        import copy

        return ConfigSection(copy.deepcopy(dict(self), memo), self.section, self.session)


def _tag(value: Any, section: str, session: str | None) -> Any:
    if isinstance(value, Mapping):
        return ConfigSection(
            {k: _tag(v, f"{section}.{k}", session) for k, v in value.items()}, section, session
        )
    return value


def tag_config(config: dict[str, Any]) -> dict[str, Any]:
    """Tag every section of ``config`` in place (nested mappings too); returns ``config``."""
    for key in list(config):
        config[key] = _tag(config[key], str(key), None)
    return config


def tagged(value: Mapping[str, Any], section: str, session: str | None = None) -> ConfigSection:
    """``value`` (a config section, as ``session`` sees it when given) with its tag."""
    return _tag(dict(value), section, session)


#: {session id: its session.yaml, relative}; set when the rule files are parsed.
_SESSION_FILES: dict[str, str] = {}


def register_sessions(sessions: Mapping[str, Any]) -> None:
    """Remember each discovered session's ``session.yaml`` (``Session.folder``) for the records
    of the jobs of that session."""
    _SESSION_FILES.clear()
    for sid, session in sessions.items():
        _SESSION_FILES[str(sid)] = relative(Path(session.folder) / "session.yaml")


def session_file(session: str) -> str | None:
    return _SESSION_FILES.get(session)


# ---------------------------------------------------------------------------------------------
# the running job


def _named(obj: Any) -> dict[str, Any]:
    """The named items of a Snakemake Namedlist, a mapping or a namespace."""
    if obj is None:
        return {}
    if isinstance(obj, Mapping):
        return dict(obj)
    if hasattr(obj, "keys") and hasattr(obj, "items") and callable(obj.items):
        return dict(obj.items())
    return dict(vars(obj)) if hasattr(obj, "__dict__") else {}


def files_of(named: Any) -> list[str]:
    """Every file of a Snakemake input/output object (nested lists flattened), as strings."""
    out: list[str] = []
    for item in list(named or []):
        if isinstance(item, str | os.PathLike):
            out.append(os.fspath(item))
        else:
            out.extend(os.fspath(p) for p in item)
    return out


@dataclass
class Job:
    """What the record of every file of one job holds (see the module docstring)."""

    stage: str
    adapter: str | None = None
    code: dict[str, str] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)
    config: dict[str, dict[str, str]] = field(default_factory=dict)
    inputs: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)
    session: str | None = None
    _hashes: dict[str, str] = field(default_factory=dict, repr=False)

    def input_hashes(self) -> dict[str, str]:
        """``{input path: sha256}`` of the job's input files (hashed once per job)."""
        if not self._hashes:
            files = sorted({relative(p) for p in self.inputs if Path(p).is_file()})
            self._hashes.update({p: sha256_file(p) for p in files})
        return dict(self._hashes)

    def record(self, details: Mapping[str, Any] | None = None) -> dict[str, Any]:
        rec: dict[str, Any] = {
            "stage": self.stage,
            "package": "sightline",
            "version": __version__,
            "code": dict(self.code),
            "params": jsonable(self.params),
            "inputs": self.input_hashes(),
            "outputs": sorted({relative(p) for p in self.outputs}),
        }
        if self.adapter:
            rec["adapter"] = self.adapter
        if self.config:
            rec["config"] = jsonable(self.config)
        if self.session is not None:
            rec["session"] = {"id": self.session}
            path = session_file(self.session)
            if path is not None and Path(path).is_file():
                rec["session"] |= {"file": path, "sha256": sha256_file(path)}
        if details:
            rec["details"] = jsonable(details)
        return rec


CURRENT_JOB: ContextVar[Job | None] = ContextVar("sightline_job", default=None)


def make_job(stage: str, input: Any, output: Any, params: Any, wildcards: Any) -> Job:  # noqa: A002
    """The :class:`Job` of a rule's objects (``params.code`` is the runner's ``code_param``)."""
    named = _named(params)
    code = dict(named.pop("code", None) or {})
    tags = {}
    for name, value in named.items():
        if isinstance(value, ConfigSection):
            tags[name] = {"section": value.section}
            if value.session is not None:
                tags[name]["session"] = value.session
    session = getattr(wildcards, "session", None) if wildcards is not None else None
    return Job(
        stage=stage,
        adapter=code.get("adapter"),
        code=dict(code.get("modules") or {}),
        params=named,
        config=tags,
        inputs=files_of(input),
        outputs=files_of(output),
        session=None if session is None else str(session),
    )


@contextmanager
def job_context(job: Job) -> Iterator[Job]:
    """Run the block as ``job``: every file written in it carries ``job``'s record."""
    token = CURRENT_JOB.set(job)
    try:
        yield job
    finally:
        CURRENT_JOB.reset(token)


def in_job() -> bool:
    """Whether a job is running (its files carry records with content digests)."""
    return CURRENT_JOB.get() is not None


def current_record(details: Mapping[str, Any] | None = None) -> dict[str, Any] | None:
    """The record of the running job (``None`` outside a job)."""
    job = CURRENT_JOB.get()
    return None if job is None else job.record(details)


# ---------------------------------------------------------------------------------------------
# per format: the content digest, embedding, reading


def sidecar_path(path: str | Path) -> Path:
    """Where the record of a file that has no place for one is kept."""
    return Path(f"{os.fspath(path)}{SIDECAR_SUFFIX}")


def is_sidecar(path: str | Path) -> bool:
    return os.fspath(path).endswith(SIDECAR_SUFFIX)


def kind_of(path: str | Path) -> str:
    """``parquet``, ``json``, ``png``, ``html`` or ``sidecar`` (where the record lives)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".parquet":
        return "parquet"
    if suffix in JSON_SUFFIXES:
        return "json"
    if suffix == ".png":
        return "png"
    if suffix in (".html", ".htm"):
        return "html"
    return "sidecar"


def _png_chunks(data: bytes) -> Iterator[tuple[int, int, bytes, bytes]]:
    """(start, end, type, body) of each chunk of a PNG."""
    pos = len(PNG_SIGNATURE)
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        end = pos + 12 + length
        yield pos, end, kind, data[pos + 8 : pos + 8 + length]
        pos = end


def _png_split(data: bytes) -> tuple[bytes, bytes | None]:
    """The PNG without our text chunk, and that chunk's text (``None`` without one)."""
    text = None
    kept = [PNG_SIGNATURE]
    for start, end, kind, body in _png_chunks(data):
        if kind == b"tEXt" and body.startswith(PNG_KEYWORD + b"\0"):
            text = body[len(PNG_KEYWORD) + 1 :]
            continue
        kept.append(data[start:end])
    return b"".join(kept), text


def _png_chunk(kind: bytes, body: bytes) -> bytes:
    crc = zlib.crc32(kind + body) & 0xFFFFFFFF
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)


def _parquet_data(data: bytes) -> bytes:
    """The data pages of a Parquet file (everything before the footer, which holds the
    metadata): they do not depend on the key/value metadata."""
    if len(data) < 12 or data[-4:] != b"PAR1":
        return data
    (footer,) = struct.unpack("<I", data[-8:-4])
    return data[: max(len(data) - 8 - footer, 0)]


def _json_split(data: bytes) -> tuple[Any, Any]:
    """(document without its record, record) of a JSON file; (``None``, ``None`` unparsable)."""
    try:
        body = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        return None, None
    if not isinstance(body, dict):
        return body, None
    rest = {k: v for k, v in body.items() if k != JSON_MEMBER}
    return rest, body.get(JSON_MEMBER)


def content_digest(data: bytes, kind: str) -> str:
    """SHA-256 of a file's content without its embedded record (``kind``: :func:`kind_of`).

    Parquet: the data pages; JSON: the canonical text of the document without ``provenance``;
    PNG: the file without the record's chunk; HTML: the page without the record's ``<meta>``;
    a file with a sidecar: the whole file.
    """
    if kind == "parquet":
        return sha256_bytes(_parquet_data(data))
    if kind == "json":
        rest, _ = _json_split(data)
        return sha256_bytes(data if rest is None else canonical(rest).encode())
    if kind == "png" and data.startswith(PNG_SIGNATURE):
        return sha256_bytes(_png_split(data)[0])
    if kind == "html":
        text = data.decode("utf-8", errors="surrogateescape")
        return sha256_bytes(_HTML_RECORD.sub("", text).encode("utf-8", errors="surrogateescape"))
    return sha256_bytes(data)


def embedded_record(data: bytes, kind: str) -> dict[str, Any] | None:
    """The record embedded in a file's bytes (``None`` when there is none)."""
    try:
        if kind == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            meta = pq.read_metadata(pa.BufferReader(data)).metadata or {}
            raw = meta.get(PARQUET_KEY)
            return json.loads(raw) if raw else None
        if kind == "json":
            _, rec = _json_split(data)
            return rec if isinstance(rec, dict) else None
        if kind == "png" and data.startswith(PNG_SIGNATURE):
            _, text = _png_split(data)
            return None if text is None else json.loads(text.decode("latin-1"))
        if kind == "html":
            m = _HTML_RECORD.search(data.decode("utf-8", errors="replace"))
            return None if m is None else json.loads(html.unescape(m.group(1)))
    except Exception:  # an unreadable record is no record (the audit says so)
        return None
    return None


def read_record(path: str | Path, data: bytes | None = None) -> dict[str, Any] | None:
    """The provenance record of any file (embedded, or in its sidecar); ``None`` without one."""
    kind = kind_of(path)
    if kind == "sidecar":
        side = sidecar_path(path)
        if not side.is_file():
            return None
        try:
            rec = json.loads(side.read_text(encoding="utf-8")).get(JSON_MEMBER)
        except (ValueError, OSError, AttributeError):
            return None
        return rec if isinstance(rec, dict) else None
    if data is None and kind == "parquet":  # the footer only
        try:
            import pyarrow.parquet as pq

            raw = (pq.read_metadata(path).metadata or {}).get(PARQUET_KEY)
        except Exception:
            return None
        return json.loads(raw) if raw else None
    if data is None:
        data = Path(path).read_bytes()
    return embedded_record(data, kind)


def _record_json(record: Mapping[str, Any]) -> str:
    return json.dumps(jsonable(record), sort_keys=True, ensure_ascii=True, allow_nan=False)


def with_content(record: Mapping[str, Any], data: bytes, kind: str) -> dict[str, Any]:
    return {**record, "content": content_digest(data, kind)}


def png_with_record(data: bytes, record: Mapping[str, Any]) -> bytes:
    """PNG bytes with ``record`` (and the content digest) in a ``tEXt`` chunk before IEND."""
    bare, _ = _png_split(data)
    rec = with_content(record, bare, "png")
    chunk = _png_chunk(b"tEXt", PNG_KEYWORD + b"\0" + _record_json(rec).encode("latin-1"))
    iend = bare.rfind(b"IEND") - 4
    return bare[:iend] + chunk + bare[iend:]


def html_with_record(text: str, record: Mapping[str, Any]) -> str:
    """An HTML page with ``record`` in a ``<meta>`` element at the end of ``<head>``."""
    bare = _HTML_RECORD.sub("", text)
    rec = with_content(record, bare.encode("utf-8", errors="surrogateescape"), "html")
    meta = f'<meta name="{HTML_META}" content="{html.escape(_record_json(rec), quote=True)}">'
    at = bare.find("</head>")
    return meta + bare if at < 0 else bare[:at] + meta + bare[at:]


def json_with_record(
    body: Mapping[str, Any],
    record: Mapping[str, Any],
    indent: int | None = 2,
    sort_keys: bool = True,
    content: bool = True,
) -> str:
    """The JSON text of ``body`` with ``record`` as ``provenance`` (with the content digest
    unless ``content`` is false)."""
    rest = {k: v for k, v in body.items() if k != JSON_MEMBER}
    rec = dict(record)
    if content:
        rec["content"] = sha256_bytes(canonical(rest).encode())
    doc = {**rest, JSON_MEMBER: jsonable(rec)}
    return json.dumps(doc, indent=indent, sort_keys=sort_keys, allow_nan=False) + "\n"


def write_sidecar(path: str | Path, record: Mapping[str, Any]) -> Path:
    """Write the sidecar of ``path`` (the record with the digest of the whole file)."""
    data = Path(path).read_bytes()
    rec = with_content(record, data, "sidecar")
    side = sidecar_path(path)
    body = {"file": Path(path).name, JSON_MEMBER: jsonable(rec)}
    side.write_text(json.dumps(body, indent=1, sort_keys=True, allow_nan=False) + "\n")
    return side


def parquet_with_record(
    table: Any, path: str | Path, record: Mapping[str, Any], content: bool = True, **write_kw
) -> None:
    """Write an Arrow ``table`` to ``path`` with ``record`` in the key/value metadata, with the
    digest of its data pages unless ``content`` is false (the data pages do not depend on the
    metadata, so a first write to memory gives it)."""
    import pyarrow.parquet as pq

    meta = {k: v for k, v in (table.schema.metadata or {}).items() if k != PARQUET_KEY}
    rec = dict(record)
    if content:
        buf = io.BytesIO()
        pq.write_table(table.replace_schema_metadata(meta), buf, **write_kw)
        rec = with_content(record, buf.getvalue(), "parquet")
    meta[PARQUET_KEY] = _record_json(rec).encode()
    pq.write_table(table.replace_schema_metadata(meta), path, **write_kw)


def stamp(path: str | Path, record: Mapping[str, Any] | None = None) -> Path:
    """Put the record of the running job (or ``record``) into a file that was just written.

    PNG, HTML, JSON/GeoJSON and Parquet files get it embedded (a Parquet file is rewritten);
    any other file gets its sidecar. Outside a job, without ``record``, nothing is done.
    A file that is not what its suffix says (a figure that is a failure record, say) gets a
    sidecar only when the job declares one.
    """
    path = Path(path)
    rec = current_record() if record is None else dict(record)
    if rec is None or not path.is_file():
        return path
    kind = kind_of(path)
    data = path.read_bytes()
    if kind == "png" and data.startswith(PNG_SIGNATURE):
        path.write_bytes(png_with_record(data, rec))
    elif kind == "html":
        path.write_text(html_with_record(data.decode("utf-8"), rec), encoding="utf-8")
    elif kind == "json" and isinstance(_json_split(data)[0], dict):
        body = json.loads(data)
        lines = data.split(b"\n", 2)
        indent = len(lines[1]) - len(lines[1].lstrip(b" ")) if len(lines) > 1 else 0
        keys = list(body)
        path.write_text(json_with_record(body, rec, indent or None, keys == sorted(keys)))
    elif kind == "parquet" and data.endswith(b"PAR1"):
        import pyarrow.parquet as pq

        parquet_with_record(pq.read_table(path), path, rec, compression="zstd")
    elif kind == "sidecar" or relative(sidecar_path(path)) in rec.get("outputs", []):
        write_sidecar(path, rec)
    return path
