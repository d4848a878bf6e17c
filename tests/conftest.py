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
    """``../shared/corpus``: real meshes (ok/, bad/) and Lander's files (lander/). Skipped
    locally when absent; a failure in CI."""
    if not CORPUS.is_dir():
        skip_or_fail(f"test corpus not found at {CORPUS} (set SHADE_TABLE_CORPUS)")
    return CORPUS


def corpus_files(folder: Path, suffixes: set[str] | None = None) -> list[Path]:
    """The files in a corpus folder (with one of ``suffixes``, lower case, when given), sorted.
    An empty or missing folder fails: a loop over nothing would pass without testing."""
    found = sorted(p for p in folder.iterdir() if p.is_file()) if folder.is_dir() else []
    if suffixes is not None:
        found = [p for p in found if p.suffix.lower() in suffixes]
    which = f" ending {sorted(suffixes)}" if suffixes else ""
    assert found, f"no corpus files in {folder}{which}"
    return found
