"""The lineage of files, from their provenance records, with a verdict per node.

A node is a file (an artifact with a record, or a source without one: a raw log, a
``session.yaml``, a data file) or a config section a job read. Each file is read and hashed
once. The edges are the records: a file's inputs (with the SHA-256 the job recorded), the
job's ``session.yaml``, and its config sections. Verdicts, worst first:

``missing``
    the file does not exist (or a CSV's record, its sidecar, does not).
``altered``
    the file's content no longer matches the hash recorded for it: its own record's
    ``content`` digest, or, for a file without one (a raw log), the SHA-256 its consumers
    recorded. The audit rehashes the files, so an edit that kept the modification time is found.
``stale``
    what made the file differs from what it was made from: an input changed, or is itself not
    ``ok``; a parameter, as the session sees it today, differs from the recorded one (the key,
    old and new value); a module of the code the stage runs differs (the module, old and new
    hash).
``ok``
    none of these.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sightline import records as rc
from sightline.audit.today import ABSENT, Today, Unavailable, differences

VERDICTS = ("ok", "stale", "altered", "missing")
_RANK = {v: i for i, v in enumerate(VERDICTS)}


def short(digest: str | None, n: int = 12) -> str:
    return digest[:n] if digest else "-"


def _value(v: Any) -> str:
    return v if v == ABSENT else json.dumps(v, sort_keys=True)


#: How each kind of reason reads; the kinds in _HASHED show hashes, the others values.
_TEXT = {
    "content": "content {new} does not match {old} {note}",
    "record": "no provenance record: {what} {note}",
    "missing": "missing {note}",
    "input": "input {what} changed since: {old} -> {new}",
    "upstream": "input {what} is {new_word}",
    "param": "parameter {what}: {old} -> {new} {note}",
    "code": "code {what}: {old} -> {new} {note}",
    "session": "{what}: {old} -> {new}",
    "unrun": "{note}",
}
_HASHED = ("content", "input", "code")


@dataclass
class Reason:
    """Why a node is not ``ok``: ``kind`` is ``content``, ``record``, ``missing``, ``input``,
    ``upstream``, ``param``, ``code``, ``session`` or ``config``; ``what`` a path, key or module."""

    verdict: str
    kind: str
    what: str
    old: Any = None
    new: Any = None
    note: str = ""

    def text(self) -> str:
        """One line: what differs, old and new (hashes short, values as JSON)."""
        values = {
            "what": self.what,
            "note": self.note,
            "old": short(self.old) if self.kind in _HASHED else _value(self.old),
            "new": short(self.new) if self.kind in _HASHED else _value(self.new),
            "new_word": self.new,
        }
        return _TEXT.get(self.kind, "{what}: {note}").format(**values).rstrip()

    def as_dict(self) -> dict[str, Any]:
        out = {"verdict": self.verdict, "kind": self.kind, "what": self.what, "text": self.text()}
        if self.old is not None:
            out["old"] = self.old
        if self.new is not None:
            out["new"] = self.new
        return out


@dataclass
class Node:
    """One node of the lineage (see the module docstring)."""

    id: str
    kind: str  # artifact | source | config
    label: str
    path: str | None = None
    exists: bool = True
    sha256: str | None = None
    record: dict[str, Any] | None = None
    content_ok: bool | None = None  # the record's content digest matches (None: no digest)
    failure: dict[str, Any] | None = None
    children: list[str] = field(default_factory=list)
    #: {consumer id: the SHA-256 it recorded for this file}
    consumers: dict[str, str] = field(default_factory=dict)
    reasons: list[Reason] = field(default_factory=list)
    verdict: str | None = None
    #: config nodes: the recorded value, today's value
    value: Any = None

    @property
    def stage(self) -> str | None:
        return None if self.record is None else self.record.get("stage")

    def as_dict(self, params: bool = False, code: bool = False) -> dict[str, Any]:
        out: dict[str, Any] = {
            "id": self.id,
            "kind": self.kind,
            "label": self.label,
            "path": self.path,
            "stage": self.stage,
            "sha256": self.sha256,
            "verdict": self.verdict,
            "reasons": [r.as_dict() for r in self.reasons],
            "children": list(self.children),
        }
        if self.failure is not None:
            out["failure"] = self.failure
        if self.kind == "config":
            out["value"] = self.value
        if self.record is not None and params:
            out["params"] = self.record.get("params", {})
        if self.record is not None and code:
            out["adapter"] = self.record.get("adapter")
            out["code"] = self.record.get("code", {})
        return out


def _failure_of(data: bytes, kind: str, record: dict[str, Any] | None, path: str) -> Any:
    """The failure record a file is (:mod:`sightline.failures`), from its bytes."""
    from sightline import failures

    if kind == "json":
        try:
            body = json.loads(data)
        except (ValueError, UnicodeDecodeError):
            return None
        return body.get("failure") if isinstance(body, dict) else None
    if kind == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq

            raw = (pq.read_metadata(pa.BufferReader(data)).metadata or {}).get(failures.PARQUET_KEY)
        except Exception:
            return None
        return json.loads(raw) if raw else None
    head = data[:4096].decode("utf-8", errors="replace")
    if head.startswith(failures.TEXT_MARKER):
        return {"failed_stage": "?", "error": head[len(failures.TEXT_MARKER) :][:200]}
    if path.endswith(".csv") and head.startswith(failures.CSV_HEADER + "\n"):
        return {"status": "failed"}
    if kind == "html" and f'name="{failures.HTML_META}"' in head:
        return {"status": "failed"}
    return None


class Lineage:
    """The lineage graph of some files, built from their records; see :meth:`add`, :meth:`check`.

    Parameters
    ----------
    today : Today
        What records are compared with.
    """

    def __init__(self, today: Today | None = None):
        self.today = today or Today()
        self.nodes: dict[str, Node] = {}
        self.roots: list[str] = []
        self.n_outputs = 0
        self._sessions: dict[str, list[Reason]] = {}
        dirs = [self.today.path_of(k, k.split("_")[0]) for k in ("intermediate_dir", "reports_dir")]
        #: the run's output folders: a file there should have a record
        self.output_dirs = tuple(rc.relative(d).rstrip("/") + "/" for d in dirs)

    def is_output_path(self, rel: str) -> bool:
        return rel.startswith(self.output_dirs)

    # -- building ------------------------------------------------------------------------------

    def file(self, path: str | os.PathLike[str]) -> Node:
        """The node of a file (read, hashed and its record parsed once)."""
        rel = rc.relative(path)
        node = self.nodes.get(rel)
        if node is not None:
            return node
        kind_ = "artifact" if self.is_output_path(rel) else "source"
        node = Node(rel, kind_, rel, path=rel)
        self.nodes[rel] = node
        p = Path(rel)
        if not p.is_file():
            node.exists = False
            return node
        data = p.read_bytes()
        node.sha256 = rc.sha256_bytes(data)
        kind = rc.kind_of(rel)
        record = rc.read_record(rel, data)
        node.failure = _failure_of(data, kind, record, rel)
        if record is None:
            return node
        node.kind = "artifact"
        node.record = record
        if "content" in record:
            node.content_ok = rc.content_digest(data, kind) == record["content"]
            if not node.content_ok:
                digest = rc.content_digest(data, kind)
                node.reasons.append(
                    Reason("altered", "content", rel, record["content"], digest, "(its record)")
                )
        return node

    def add(self, paths: Iterable[str | os.PathLike[str]]) -> list[Node]:
        """Add files and their whole lineage; they become roots."""
        added = []
        for p in paths:
            node = self.file(p)
            if node.id not in self.roots:
                self.roots.append(node.id)
            added.append(node)
        self._expand([n.id for n in added])
        return added

    def add_run(self) -> list[str]:
        """Add every output of the run: each file under the output folders that has a record,
        and each file a record names as an output of its job (found or not). Logs and sidecars
        are not outputs. Returns the files there that are neither (no record, named by no
        record: not made by the run)."""
        found = []
        for folder in self.output_dirs:
            root = Path(folder)
            if not root.is_dir():
                continue
            for dirpath, dirnames, filenames in os.walk(root):
                dirnames[:] = sorted(d for d in dirnames if d != "logs" and not d.startswith("."))
                for name in sorted(filenames):
                    if not name.startswith(".") and not rc.is_sidecar(name):
                        found.append(os.path.join(dirpath, name))
        nodes = [self.file(p) for p in found]
        outputs: set[str] = set()
        named: set[str] = set()
        for n in nodes:
            if n.record is not None:
                outputs.update(n.record.get("outputs") or [])
                named.update(n.record.get("inputs") or {})
        outputs = {o for o in outputs if not rc.is_sidecar(o)}
        roots = sorted({n.id for n in nodes if n.record is not None} | outputs)
        self.add(roots)
        self.n_outputs = len(roots)
        self._unrun_sessions()
        return sorted(
            n.id for n in nodes if n.id not in outputs and n.record is None and n.id not in named
        )

    def _unrun_sessions(self) -> None:
        """A ``session.yaml`` under ``raw/`` that no job of the run read: a session added
        since the run (the summary and the index do not have it yet)."""
        read = {
            (n.record.get("session") or {}).get("file")
            for n in self.nodes.values()
            if n.record is not None
        }
        raw = Path(self.today.path_of("raw_dir", "raw"))
        for path in sorted(raw.glob("*/session.yaml")) if raw.is_dir() else []:
            rel = rc.relative(path)
            if rel not in read:
                node = self.file(rel)
                node.kind = "source"
                note = "not read by any job of the run: a session added since? (sightline run)"
                node.reasons.append(Reason("stale", "unrun", rel, note=note))
                self.roots.append(rel)

    def _expand(self, todo: list[str]) -> None:
        seen: set[str] = set()
        while todo:
            nid = todo.pop()
            if nid in seen:
                continue
            seen.add(nid)
            node = self.nodes[nid]
            if node.record is None or node.children:
                continue
            rec = node.record
            for path, digest in sorted((rec.get("inputs") or {}).items()):
                child = self.file(path)
                child.consumers[nid] = digest
                node.children.append(child.id)
            sess = rec.get("session") or {}
            if sess.get("file"):
                child = self.file(sess["file"])
                if sess.get("sha256"):
                    child.consumers[nid] = sess["sha256"]
                child.kind = "source"
                node.children.append(child.id)
            for name, tag in sorted((rec.get("config") or {}).items()):
                node.children.append(self._config_node(node, name, tag).id)
            todo.extend(c for c in node.children if c not in seen)

    def _config_node(self, owner: Node, name: str, tag: dict[str, Any]) -> Node:
        section, session = tag.get("section", name), tag.get("session")
        value = (owner.record or {}).get("params", {}).get(name)
        digest = rc.digest_of_value(value)
        nid = f"config:{section}" + (f"@{session}" if session else "") + f"#{digest[:12]}"
        if nid not in self.nodes:
            seen_by = f" (as {session} sees it)" if session else ""
            label = f"{self.today.configfile.as_posix()}: {section}{seen_by}"
            node = Node(nid, "config", label, sha256=digest, value=value)
            node.record = None
            node.failure = None
            node.exists = True
            self.nodes[nid] = node
            self._check_config(node, section, session, (owner.record or {}).get("session"))
        return self.nodes[nid]

    def _check_config(self, node: Node, section: str, session: str | None, sess: Any) -> None:
        file = (sess or {}).get("file") if isinstance(sess, dict) else None
        try:
            now = self.today.section(section, session, file)
        except Unavailable as exc:
            node.reasons.append(Reason("stale", "config", section, note=f"cannot be had: {exc}"))
            return
        where = f"(as {session} sees it)" if session else ""
        for key, old, new in differences(node.value, now, section):
            node.reasons.append(Reason("stale", "param", key, old, new, where))

    # -- verdicts ------------------------------------------------------------------------------

    def check(self) -> None:
        """Give every node its verdict (children first)."""
        for nid in list(self.nodes):
            self._verdict(nid, set())

    def _verdict(self, nid: str, path: set[str]) -> str:
        node = self.nodes[nid]
        if node.verdict is not None:
            return node.verdict
        if nid in path:  # a cycle cannot come from Snakemake; do not recurse forever
            return "ok"
        path = path | {nid}
        reasons = list(node.reasons)
        if node.kind != "config":
            reasons += self._own(node)
        for cid in node.children:
            child = self.nodes[cid]
            verdict = self._verdict(cid, path)
            reasons += self._via(node, child, verdict)
        reasons += self._code(node)
        node.reasons = _unique(reasons)
        node.verdict = max((r.verdict for r in node.reasons), key=_RANK.get, default="ok")
        return node.verdict

    def _own(self, node: Node) -> list[Reason]:
        out: list[Reason] = []
        if not node.exists:
            by = sorted(node.consumers)
            note = f"(recorded by {by[0]}" + (f" and {len(by) - 1} more)" if len(by) > 1 else ")")
            return [Reason("missing", "missing", node.id, note=note if by else "")]
        if node.kind == "artifact" and node.record is None and node.failure is None:
            # an output of the run without its record: a sidecar deleted, or an embedded
            # record stripped (the file rewritten by another program)
            if rc.kind_of(node.id) == "sidecar":
                side = rc.relative(rc.sidecar_path(node.id))
                out.append(Reason("missing", "record", side, note="(the sidecar)"))
            else:
                out.append(Reason("altered", "record", node.id, note="(not embedded any more)"))
        # a file whose own record does not vouch for it is checked against its consumers
        if node.content_ok is None:
            wrong = sorted(c for c, h in node.consumers.items() if h != node.sha256)
            if wrong:
                more = f" and {len(wrong) - 1} more" if len(wrong) > 1 else ""
                recorded = node.consumers[wrong[0]]
                note = f"recorded by {wrong[0]}{more}"
                out.append(Reason("altered", "content", node.id, recorded, node.sha256, note))
        return out

    def _via(self, node: Node, child: Node, verdict: str) -> list[Reason]:
        """What a child does to its consumer ``node``."""
        if child.kind == "config":
            return list(child.reasons)
        if not child.exists:
            return [Reason("stale", "upstream", child.id, new="missing")]
        out = []
        recorded = child.consumers.get(node.id)
        changed = recorded is not None and recorded != child.sha256
        sess = (node.record or {}).get("session") or {}
        if changed and child.id == sess.get("file"):
            out += self._session_changes(sess)
        if verdict in ("altered", "missing"):
            out.append(Reason("stale", "upstream", child.id, new=verdict))
            return out
        if changed:  # the child vouches for its content: it was made again after this file
            out.append(Reason("stale", "input", child.id, recorded, child.sha256))
        if verdict == "stale":
            out.append(Reason("stale", "upstream", child.id, new="stale"))
        return out

    def _session_changes(self, sess: dict[str, Any]) -> list[Reason]:
        """The keys of a changed ``session.yaml`` that differ from what ``check_session``
        recorded (its ``spec`` param); none when that record is the new one."""
        sid = str(sess.get("id"))
        if sid not in self._sessions:
            out: list[Reason] = []
            inter = self.today.path_of("intermediate_dir", "intermediate")
            try:
                rec = rc.read_record(Path(inter) / sid / "session.json") or {}
                old = (rec.get("params") or {}).get("spec")
                today = self.today.session(sid, sess["file"])
                new = rc.jsonable(today.spec) if today.ok else None
                if old is not None and new is not None:
                    out = [
                        Reason("stale", "session", f"{k} in {sess['file']}", o, n)
                        for k, o, n in differences(old, new, "")
                    ]
            except Exception:  # an unreadable session.yaml: the hashes say enough
                out = []
            self._sessions[sid] = out
        return self._sessions[sid]

    def _code(self, node: Node) -> list[Reason]:
        rec = node.record
        if rec is None or not rec.get("adapter"):
            return []
        try:
            now = self.today.code(rec["adapter"])
        except Unavailable as exc:
            return [Reason("stale", "code", rec["adapter"], note=str(exc))]
        old = rec.get("code") or {}
        return [
            Reason("stale", "code", m, old.get(m), now.get(m))
            for m in sorted(set(old) | set(now))
            if old.get(m) != now.get(m)
        ]

    # -- results -------------------------------------------------------------------------------

    def reachable(self) -> list[Node]:
        """The nodes under the roots."""
        seen: dict[str, Node] = {}
        todo = list(self.roots)
        while todo:
            nid = todo.pop()
            if nid not in seen:
                seen[nid] = self.nodes[nid]
                todo.extend(self.nodes[nid].children)
        return sorted(seen.values(), key=lambda n: n.id)

    def counts(self, nodes: Iterable[Node] | None = None) -> dict[str, int]:
        counts = dict.fromkeys(VERDICTS, 0)
        for n in self.reachable() if nodes is None else nodes:
            counts[n.verdict or "ok"] += 1
        return counts

    def walk(self, root: str) -> Iterator[tuple[int, Node, bool]]:
        """(depth, node, first time shown) of the tree under ``root``, depth first."""
        shown: set[str] = set()

        def visit(nid: str, depth: int) -> Iterator[tuple[int, Node, bool]]:
            first = nid not in shown
            shown.add(nid)
            yield depth, self.nodes[nid], first
            if first:
                for c in self.nodes[nid].children:
                    yield from visit(c, depth + 1)

        yield from visit(root, 0)


def _unique(reasons: list[Reason]) -> list[Reason]:
    out, seen = [], set()
    for r in reasons:
        key = (r.verdict, r.kind, r.what, json.dumps(r.old, sort_keys=True, default=str))
        if key not in seen:
            seen.add(key)
            out.append(r)
    return out
