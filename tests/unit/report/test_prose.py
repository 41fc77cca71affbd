"""Page prose is data: keys resolve in the family's prose.yaml and placeholders are filled."""

from __future__ import annotations

import pytest

from sightline.report import prose as prose_mod


def test_prose_fills_placeholders_and_names_missing_keys(tmp_path, monkeypatch):
    (tmp_path / "demo").mkdir()
    (tmp_path / "demo" / "prose.yaml").write_text(
        "page:\n  title: 'Run {name}'\n  notes:\n    - 'First {n} draws.'\n    - Second.\n"
    )
    monkeypatch.setattr(prose_mod, "PACKAGE_ROOT", tmp_path)
    prose_mod._load.cache_clear()
    try:
        assert prose_mod.prose("demo", "page.title", name="A") == "Run A"
        assert prose_mod.prose("demo", "page.notes", n=3) == ["First 3 draws.", "Second."]
        with pytest.raises(KeyError, match="prose.yaml.*page.nothing"):
            prose_mod.prose("demo", "page.nothing")
    finally:
        prose_mod._load.cache_clear()
