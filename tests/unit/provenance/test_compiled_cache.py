"""Numba caches are invalidated by any source they were compiled from (sightline.compiled)."""

from __future__ import annotations

import re
from pathlib import Path

from sightline.codehash import module_file
from sightline.compiled import KERNEL_MODULES, STAMP_SUFFIX, invalidate_stale, sources_digest

PACKAGE = Path(module_file("sightline")).parent


def _cache(tmp_path: Path) -> Path:
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    for name in ("kern.f-10.py311.nbi", "kern.f-10.py311.1.nbc", "other.g-3.py311.nbi"):
        (cache / name).write_bytes(b"x")
    return cache


def test_a_new_digest_removes_the_modules_cache_files_and_only_those(tmp_path):
    cache = _cache(tmp_path)
    assert invalidate_stale(cache, "kern", "d1") == 2
    assert sorted(p.name for p in cache.iterdir()) == [
        "kern" + STAMP_SUFFIX,
        "other.g-3.py311.nbi",
    ]
    assert (cache / f"kern{STAMP_SUFFIX}").read_text() == "d1"


def test_the_same_digest_keeps_the_cache(tmp_path):
    cache = _cache(tmp_path)
    invalidate_stale(cache, "kern", "d1")
    (cache / "kern.f-10.py311.nbi").write_bytes(b"new")  # numba wrote a fresh cache
    assert invalidate_stale(cache, "kern", "d1") == 0
    assert (cache / "kern.f-10.py311.nbi").exists()
    assert invalidate_stale(cache, "kern", "d2") == 1  # a source changed


def test_a_missing_cache_folder_is_left_alone(tmp_path):
    assert invalidate_stale(tmp_path / "absent", "kern", "d1") == 0
    assert not (tmp_path / "absent").exists()


def test_the_digest_follows_content_not_modification_times(tmp_path):
    a = tmp_path / "a.py"
    a.write_text("X = 1\n")
    before = sources_digest([a])
    a.write_text("X = 2\n")
    assert sources_digest([a]) != before


def test_every_module_with_numba_kernels_is_listed_and_guards_its_cache():
    uses_njit = {
        ".".join(("sightline", *p.relative_to(PACKAGE).with_suffix("").parts))
        for p in PACKAGE.rglob("*.py")
        if re.search(r"^@(nb\.)?njit", p.read_text(), re.M)
    }
    assert uses_njit == set(KERNEL_MODULES)
    for name in KERNEL_MODULES:
        assert "guard_cache(__name__)" in Path(module_file(name)).read_text(), name
