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


# --- renderer's own import graph ------------------------------------------------------------

RENDERER = ROOT / "renderer"


# At most this many loose modules at renderer's top (issue 18: renderer/ by subsystem, the rest
# in ramp/, mesh/, render/, gl/ and formats/; today __init__, errors, proc and batch).
MAX_LOOSE_MODULES = 6


def _modules(package: Path) -> dict[str, Path]:
    """Every module of ``package`` (a folder) and its subpackages, by dotted name."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package.parent).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imports_of(name: str, modules: dict[str, Path]) -> set[str]:
    """The renderer modules ``path`` imports, anywhere in it (module level, inside functions,
    under ``if``), each as the deepest module named: ``from renderer.formats import matcap`` is
    renderer.formats.matcap, ``from renderer.mesh import Mesh`` is renderer.mesh. Imports under
    ``if TYPE_CHECKING:`` never run, so they make no cycle."""
    path = modules[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    type_only = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for stmt in node.body
        for n in ast.walk(stmt)
    }
    found = set()
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from .x import y, from .. import z
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [f"{module}.{alias.name}" for alias in node.names] + [module]
        else:
            continue
        if isinstance(node, ast.ImportFrom):
            # each name is a submodule (from renderer.render import pattern, tam) or, when none
            # is, a name of the module itself (from renderer.mesh import Mesh)
            targets = [t for t in targets[:-1] if t in modules] or targets[-1:]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while (w := stack.pop()) != v:
                on_stack.discard(w)
                component.append(w)
            on_stack.discard(v)
            component.append(v)
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_import_walk_sees_lazy_and_relative_imports(tmp_path):
    # The walk itself, on a made-up package: a lazy import inside a method, a relative one, a
    # package's own re-export, and a TYPE_CHECKING import (which does not count).
    pkg = tmp_path / "renderer"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a.py": "def f():\n    from renderer.sub import b\n",
        "sub/__init__.py": "from .b import thing\n",
        "sub/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    import renderer.c\nclass K:\n    def g(self):\n        from .. import a\n",
        "c.py": "import renderer.a as aa\n",
    }
    for rel, text in files.items():
        (pkg / rel).write_text(text)
    modules = _modules(pkg)
    graph = {m: _imports_of(m, modules) for m in modules}
    assert graph == {
        "renderer": set(),
        "renderer.a": {"renderer.sub.b"},
        "renderer.sub": {"renderer.sub.b"},
        "renderer.sub.b": {"renderer.a"},
        "renderer.c": {"renderer.a"},
    }
    assert _cycles(graph) == [["renderer.a", "renderer.sub.b"]]


def test_renderer_modules_import_each_other_in_no_cycle():
    modules = _modules(RENDERER)
    graph = {m: _imports_of(m, modules) for m in modules}
    assert graph["renderer.render.styles"] >= {"renderer.formats.matcap", "renderer.render.tam"}
    cycles = list(_cycles(graph))
    assert cycles == [], f"renderer modules that import each other: {cycles}"


def test_renderer_has_few_loose_modules_at_its_top():
    loose = sorted(p.name for p in RENDERER.glob("*.py"))
    assert len(loose) <= MAX_LOOSE_MODULES, f"loose modules at renderer's top: {loose}"
