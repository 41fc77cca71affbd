"""The outputs registered in Snakemake's report: every caption exists and holds no free text."""

from __future__ import annotations

import re

from support import REPO_ROOT

RULES = REPO_ROOT / "workflow" / "rules"
CAPTIONS = REPO_ROOT / "workflow" / "report"


def _sections() -> set[str]:
    text = (RULES / "common.smk").read_text()
    block = text.split("REPORT_SECTIONS = {", 1)[1].split("\n}", 1)[0]
    return set(re.findall(r'^\s+"(\w+)": \(', block, flags=re.M))


def _used() -> set[str]:
    names = set()
    for smk in RULES.glob("*.smk"):
        text = smk.read_text()
        names |= set(re.findall(r'reported\((?:[^()]|\([^()]*\))*?,\s*"(\w+)",?\s*\)', text, re.S))
    return names


def test_every_registered_output_has_a_section_and_a_caption():
    used, sections = _used(), _sections()
    assert len(used) >= 15
    assert used == sections, used ^ sections
    for name in used:
        assert (CAPTIONS / f"{name}.rst").is_file(), name
    files = {p.stem for p in CAPTIONS.glob("*.rst")} - {"workflow"}
    assert files == used, files ^ used
    assert 'report: "workflow/report/workflow.rst"' in (REPO_ROOT / "Snakefile").read_text()


def test_captions_insert_no_session_text():
    """Snakemake renders captions as HTML unescaped: only wildcards (ids) and config numbers."""
    for rst in CAPTIONS.glob("*.rst"):
        text = rst.read_text()
        for expr in re.findall(r"\{\{(.*?)\}\}", text):
            expr = expr.strip()
            assert expr.startswith(("snakemake.wildcards.", "snakemake.config[")), (rst, expr)
            if expr.startswith("snakemake.wildcards."):
                assert f"``{{{{ {expr} }}}}``" in text, (rst, "write ids as literals")
        assert "{%" not in text, rst
