"""Shared fixtures. Feature-specific fixtures live in the plugin modules named below."""

import os
import shutil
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


def needs_software_gl(gl_renderer: str | None, why: str) -> None:
    """Skip, with ``why``, where the GL renderer is a GPU and not llvmpipe (Mesa's software
    driver). For the tests of a failure only llvmpipe is sure to give: it refuses any texture
    over 1 GiB, where a GPU with the memory simply draws it. A skip under CI too: CI has no
    GPU, so there the renderer is llvmpipe and these run; this is for the machines that do."""
    if "llvmpipe" not in (gl_renderer or ""):
        pytest.skip(f"{why}; needs llvmpipe, and the renderer here is {gl_renderer!r}")


@pytest.fixture(scope="session")
def c_compiler() -> str:
    """The C compiler ``cc`` (for the generated C header). Skipped locally when missing; a
    failure in CI, which installs one."""
    cc = shutil.which("cc")
    if cc is None:
        skip_or_fail("no C compiler: cc is not on PATH (apt-get install gcc)")
    return cc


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
