"""The audit as text (a tree per path, or the list of what is not ``ok``) and as JSON."""

from __future__ import annotations

import json
import os
from pathlib import PurePosixPath
from typing import Any

from sightline.audit.lineage import VERDICTS, Lineage, Node, short


def _tag(node: Node) -> str:
    if node.kind == "config":
        return "config"
    return node.stage or ("source" if node.kind == "source" else "no record")


def node_line(node: Node) -> str:
    digest = short(node.sha256, 8) if node.exists else "--------"
    line = f"{node.label}  [{_tag(node)}]  {digest}  {node.verdict}"
    if node.failure is not None:
        line += "  (a failure record)"
    return line


def reason_lines(node: Node) -> list[str]:
    """The reasons of a node, one per line; inputs that are not ``ok`` for the same reason
    share a line (``inputs dir/{a,b} are stale``)."""
    out: list[str] = []
    upstream: dict[str, list[str]] = {}
    for r in node.reasons:
        if r.kind == "upstream":
            upstream.setdefault(str(r.new), []).append(r.what)
    done: set[str] = set()
    for r in node.reasons:
        if r.kind != "upstream" or len(upstream[str(r.new)]) == 1:
            out.append(f"{r.verdict}: {r.text()}")
        elif str(r.new) not in done:
            done.add(str(r.new))
            paths = upstream[str(r.new)]
            out.append(f"{r.verdict}: inputs {_paths_label(paths)} are {r.new}")
    return out


def _paths_label(paths: list[str]) -> str:
    if len(paths) == 1:
        return paths[0]
    base = os.path.commonpath([str(PurePosixPath(p).parent) for p in paths])
    names = ",".join(str(PurePosixPath(p).relative_to(base)) if base else p for p in paths)
    return f"{base}/{{{names}}}" if base else "{" + names + "}"


def _details(node: Node, params: bool, code: bool) -> list[str]:
    out: list[str] = []
    rec = node.record
    if rec is None:
        if node.kind == "config" and params:
            out.append(f"value: {json.dumps(node.value, sort_keys=True)}")
        return out
    if params:
        out.append("params:")
        text = json.dumps(rec.get("params", {}), indent=2, sort_keys=True)
        out += [f"  {ln}" for ln in text.splitlines()]
        if rec.get("config"):
            tags = ", ".join(
                f"{k} = {v.get('section')}"
                + (f" as {v['session']} sees it" if "session" in v else "")
                for k, v in sorted(rec["config"].items())
            )
            out.append(f"  (config sections: {tags})")
        if rec.get("details"):
            out.append("details:")
            text = json.dumps(rec["details"], indent=2, sort_keys=True)
            out += [f"  {ln}" for ln in text.splitlines()]
    if code:
        out.append(
            f"code: {rec.get('adapter') or '(no adapter recorded)'}, "
            f"sightline {rec.get('version', '?')}"
        )
        out += [f"  {m}  {h}" for m, h in sorted((rec.get("code") or {}).items())]
    return out


def job_key(node: Node) -> str | None:
    """Files written by one job share their record (but for ``content``)."""
    if node.record is None:
        return None
    rec = {k: v for k, v in node.record.items() if k != "content"}
    return json.dumps(rec, sort_keys=True)


def _group_label(nodes: list[Node]) -> str:
    return nodes[0].label if len(nodes) == 1 else _paths_label([n.id for n in nodes])


def _groups(lineage: Lineage, ids: list[str]) -> list[list[str]]:
    """Children grouped by the job that wrote them (same verdict, same record)."""
    groups: dict[Any, list[str]] = {}
    for nid in ids:
        node = lineage.nodes[nid]
        key = job_key(node)
        groups.setdefault(nid if key is None else (key, node.verdict), []).append(nid)
    return list(groups.values())


def tree(
    lineage: Lineage,
    root: str,
    params: bool = False,
    code: bool = False,
    max_depth: int | None = None,
) -> list[str]:
    """The lineage of ``root`` as lines: a node per line (label, stage, short hash, verdict),
    its reasons under it; the files one job wrote share a line; a node met again is shown once
    more without its subtree."""
    out: list[str] = []
    shown: set[str] = set()

    def visit(group: list[str], prefix: str, last: bool, depth: int) -> None:
        nodes = [lineage.nodes[nid] for nid in group]
        node = nodes[0]
        first = node.id not in shown
        shown.update(group)
        branch = "" if depth == 0 else ("└─ " if last else "├─ ")
        deeper = max_depth is None or depth < max_depth
        kids = _groups(lineage, node.children) if first and deeper else []
        if len(nodes) == 1:
            line = prefix + branch + node_line(node)
        else:
            line = f"{prefix}{branch}{_group_label(nodes)}  [{_tag(node)}]  "
            line += f"{len(nodes)} files  {node.verdict}"
        if not first and node.children:
            line += "  (shown above)"
        elif first and node.children and not kids:
            line += "  (...)"
        out.append(line)
        inner = prefix + ("" if depth == 0 else ("   " if last else "│  "))
        pad = inner + ("│  " if kids else "   ")
        if first:
            for n in nodes:
                who = "" if len(nodes) == 1 else f"{PurePosixPath(n.id).name}: "
                out.extend(f"{pad}{who}{line}" for line in reason_lines(n))
            out.extend(f"{pad}{ln}" for ln in _details(node, params, code))
        for i, g in enumerate(kids):
            visit(g, inner, i == len(kids) - 1, depth + 1)

    visit([root], "", True, 0)
    return out


def counts_line(counts: dict[str, int]) -> str:
    return "  ".join(f"{v} {counts.get(v, 0)}" for v in VERDICTS)


def summary(lineage: Lineage, strays: list[str], seconds: float) -> list[str]:
    """``--all``: every node that is not ``ok`` with its reasons, then the counts."""
    nodes = lineage.reachable()
    files = sum(1 for n in nodes if n.kind != "config")
    out = [
        f"sightline audit --all: {lineage.n_outputs} outputs of the run, {files} files and "
        f"{len(nodes) - files} config sections checked in {seconds:.1f} s"
    ]
    order = {v: i for i, v in enumerate(reversed(VERDICTS))}
    for node in sorted(nodes, key=lambda n: (order[n.verdict or "ok"], n.id)):
        if node.verdict == "ok":
            continue
        out.append(f"{node.verdict:8} {node.label}  [{_tag(node)}]")
        out.extend(f"           {line}" for line in reason_lines(node))
    if strays:
        out.append(
            f"not made by the run (no record, named by no record), not counted: {', '.join(strays)}"
        )
    out.append(counts_line(lineage.counts(nodes)))
    return out


def as_json(
    lineage: Lineage,
    params: bool = False,
    code: bool = False,
    strays: list[str] | None = None,
    seconds: float | None = None,
) -> dict[str, Any]:
    nodes = lineage.reachable()
    out: dict[str, Any] = {
        "roots": list(lineage.roots),
        "counts": lineage.counts(nodes),
        "nodes": [n.as_dict(params, code) for n in nodes],
    }
    if strays is not None:
        out["strays"] = strays
    if seconds is not None:
        out["seconds"] = round(seconds, 3)
    return out
