"""The architecture's import rules (docs/ARCHITECTURE.md), checked in fresh interpreters."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "module",
    [
        "renderer",
        "renderer.ramp",
        "renderer.formats",
        "renderer.ramp.presets",
        "renderer.mesh",
        "renderer.render.scene",
    ],
)
def test_renderer_import_creates_no_gl(module):
    code = f"import sys, {module}; print('moderngl' in sys.modules, 'glcontext' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_renderer_knows_no_http_and_no_server():
    # pydantic is allowed: the render request's data model (renderer/render/params.py) is declared
    # in it, and nothing of HTTP comes with it.
    for path in (ROOT / "renderer").rglob("*.py"):
        banned = _imports(path) & {"fastapi", "starlette", "uvicorn", "httpx", "server"}
        assert not banned, f"{path.relative_to(ROOT)} imports {sorted(banned)}"


def test_server_makes_no_gl_calls():
    for path in (ROOT / "server").rglob("*.py"):
        banned = _imports(path) & {"moderngl", "glcontext", "OpenGL"}
        assert not banned, f"{path.relative_to(ROOT)} imports {sorted(banned)}"


def test_only_renderer_gl_imports_moderngl():
    for path in (ROOT / "renderer").rglob("*.py"):
        if "gl" in path.relative_to(ROOT / "renderer").parts[:1]:
            continue
        assert "moderngl" not in _imports(path), f"{path.relative_to(ROOT)} imports moderngl"
