"""Shared fixtures. Feature-specific fixtures live in the plugin modules named below."""

import os
from pathlib import Path

import pytest

pytest_plugins = ["tests.fixtures_gl", "tests.fixtures_server", "tests.fixtures_web"]

_DEFAULT_CORPUS = Path(__file__).resolve().parents[2] / "shared" / "corpus"
CORPUS = Path(os.environ.get("SHADE_TABLE_CORPUS", _DEFAULT_CORPUS))
IN_CI = bool(os.environ.get("CI"))


def skip_or_fail(reason: str) -> None:
    """Skip locally; in CI a missing prerequisite (EGL, Chromium, corpus) is a failure."""
    if IN_CI:
        pytest.fail(f"required in CI: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def corpus() -> Path:
    """``../shared/corpus``: real meshes (ok/, bad/) and Lander's files (lander/)."""
    if not CORPUS.is_dir():
        pytest.skip(f"test corpus not found at {CORPUS}")
    return CORPUS
