"""Shared test fixtures: where ../shared is, skipping with a clear reason where it is absent."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def shared_path() -> Path:
    """``$CORNERSHOT_SHARED`` if set, else ``../shared`` beside the repository."""
    env = os.environ.get("CORNERSHOT_SHARED")
    return Path(env) if env else REPO.parent / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The read-only shared data folder; tests using it skip where it is absent."""
    path = shared_path()
    if not path.is_dir():
        pytest.skip(f"../shared is not present at {path} (a user's own clone); "
                    "set CORNERSHOT_SHARED to where it is")
    return path


@pytest.fixture(scope="session")
def repo_dir() -> Path:
    return REPO
