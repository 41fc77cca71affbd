"""Shared pytest fixtures (keep generic: paths, the report's numbers, a seeded generator)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import settings
from support import REPO_ROOT

# Property-based tests: deterministic example generation (same examples on every run and
# machine) and no per-example deadline (first calls pay numpy / numba start-up costs).
settings.register_profile("sightline", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("sightline")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def paper_values(repo_root: Path) -> dict:
    """The reference report's numbers (``data/paper_values.yaml``)."""
    return yaml.safe_load((repo_root / "data" / "paper_values.yaml").read_text())


@pytest.fixture
def rng() -> np.random.Generator:
    """A numpy Generator with a fixed seed (fresh for each test)."""
    return np.random.default_rng(20180501)
